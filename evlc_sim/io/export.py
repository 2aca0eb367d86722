"""Exports to the tools the field uses, and calibration files in and out.

* TUM trajectories (``timestamp tx ty tz qx qy qz qw``, seconds and metres; what ``evo_ape`` / ``evo_traj tum``
  read): the ground-truth event-camera trajectory and an estimated one from ``evlc-sim localize --out``.
* Prophesee active-marker JSON (``{"active marker": [{"led": {"id": <u32>, "xyz": [x, y, z]}}]}``), for the
  Metavision active-marker samples; coordinates in the LED map's unit (metres; pass ``scale=1000`` for mm).
* CVAT-for-video 1.1 XML annotations, with ``frame`` renumbered to the 0-based ON-trigger index.
* Kalibr-like camchain YAML (``cam0`` = event camera, ``cam1`` = frame camera): ``camera_model: pinhole``,
  ``intrinsics: [fu, fv, pu, pv]``, ``distortion_model: radtan``, ``distortion_coeffs: [k1, k2, p1, p2]``,
  ``resolution: [w, h]``, ``T_cn_cnm1`` (cam1 from cam0), plus ``T_body_cam`` (body from camera) and, when
  non-zero, ``distortion_k3`` (Kalibr's radtan has no k3). :func:`read_calibration_file` reads this back as
  well as evlc-sim's own ``calibration.yaml``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..calibration import Calibration, CameraCalibration
from ..errors import EvlcError
from .atomic import atomic_write_text
from .cvat import Annotations, write_cvat
from .files import read_text, regular_file


def tum_lines(t_us: np.ndarray, T_world_cam: np.ndarray) -> str:
    """TUM text for (N,) int64 times and (N, 4, 4) world-from-camera poses."""
    from scipy.spatial.transform import Rotation

    T = np.asarray(T_world_cam, np.float64).reshape(-1, 4, 4)
    if len(T) == 0:
        return "# timestamp tx ty tz qx qy qz qw\n"
    q = Rotation.from_matrix(T[:, :3, :3]).as_quat()  # x, y, z, w
    rows = [f"{int(t) / 1e6:.6f} {p[0]:.9f} {p[1]:.9f} {p[2]:.9f} {r[0]:.9f} {r[1]:.9f} {r[2]:.9f} {r[3]:.9f}"
            for t, p, r in zip(np.asarray(t_us), T[:, :3, 3], q)]
    return "# timestamp tx ty tz qx qy qz qw\n" + "\n".join(rows) + "\n"


def read_tum(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a TUM file: (N,) float64 seconds and (N, 4, 4) poses.

    Raises:
        EvlcError: if a line does not have 8 numbers.
    """
    from scipy.spatial.transform import Rotation

    rows = []
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            vals = [float(v) for v in line.split()]
        except ValueError:
            vals = []
        if len(vals) != 8:
            raise EvlcError(f"{path}:{n}: a TUM line needs 8 numbers (timestamp tx ty tz qx qy qz qw)")
        rows.append(vals)
    a = np.asarray(rows, np.float64).reshape(-1, 8)
    T = np.tile(np.eye(4), (len(a), 1, 1))
    if len(a):
        T[:, :3, :3] = Rotation.from_quat(a[:, 4:8]).as_matrix()
        T[:, :3, 3] = a[:, 1:4]
    return a[:, 0], T


def export_gt_tum(seq, path: str | Path, camera: str = "event") -> int:
    """Write the GT trajectory of ``camera`` (world-from-camera) at the GT pose times as TUM.

    Returns:
        Number of poses written.

    Raises:
        EvlcError: if the sequence has no GT poses.
    """
    gt = seq.gt_poses
    if gt is None:
        raise EvlcError(f"{seq.path}: no ground-truth poses to export (no pose .npz)")
    t_us, _ = gt
    T = seq.gt_camera_pose(t_us, camera)
    atomic_write_text(path, tum_lines(t_us, T))
    return len(t_us)


def estimate_poses(results: dict[str, Any], where: str = "results") -> tuple[np.ndarray, np.ndarray, bool]:
    """Poses from ``evlc-sim localize --out`` JSON: (N,) t_us, (N, 4, 4) world-from-camera, has-orientation.

    A frame record gives ``T_world_cam`` (4x4) or ``position_m`` (then the orientation is identity and
    the third value is False: compare with ``evo_ape -r trans_part``). Frames without a pose are skipped.
    """
    try:
        frames = results["frames"]
        t, T, oriented = [], [], True
        for f in frames:
            if not f.get("ok"):
                continue
            M = np.eye(4)
            if "T_world_cam" in f:
                M = np.asarray(f["T_world_cam"], np.float64).reshape(4, 4)
            else:
                M[:3, 3] = np.asarray(f["position_m"], np.float64).reshape(3)
                oriented = False
            if not (np.all(np.isfinite(M)) and np.abs(M[:3, :3].T @ M[:3, :3] - np.eye(3)).max() < 1e-3):
                raise ValueError(f"the pose at t_us {f['t_us']} is not a finite rigid transform")
            t.append(int(f["t_us"]))
            T.append(M)
    except (KeyError, TypeError, ValueError, OverflowError, AttributeError) as exc:
        raise EvlcError(f"{where}: not an evlc-sim localize result (frames with t_us and a pose: {exc})") from None
    t_arr = np.asarray(t, np.int64)
    if len(t_arr) > 1 and np.any(np.diff(t_arr) <= 0):
        raise EvlcError(f"{where}: frame times are not strictly increasing; run evlc-sim localize --out again")
    return t_arr, np.asarray(T, np.float64).reshape(-1, 4, 4), oriented


def read_localize_results(path: str | Path) -> dict[str, Any]:
    """The JSON written by ``evlc-sim localize --out``.

    Raises:
        EvlcError: if the file is missing, not text, not JSON or not a mapping.
    """
    path = Path(path)
    if not regular_file(path, "localize results"):
        raise EvlcError(f"{path}: no such file (write it with evlc-sim localize --out)")
    try:
        res = json.loads(read_text(path, "localize results"))
    except ValueError as exc:
        raise EvlcError(f"{path}: cannot read localize results ({exc})") from None
    if not isinstance(res, dict):
        raise EvlcError(f"{path}: not an evlc-sim localize result (a JSON object with 'frames')")
    return res


def write_active_markers(path: str | Path, leds: dict[int, np.ndarray], scale: float = 1.0) -> None:
    """Write the LED map as Prophesee's active-marker JSON (``scale`` multiplies coordinates)."""
    if not (math.isfinite(scale) and scale > 0):
        raise EvlcError(f"marker scale must be a positive finite number, got {scale}")
    data = {"active marker": [{"led": {"id": int(k), "xyz": [float(c) * scale for c in v]}}
                              for k, v in sorted(leds.items())]}
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def read_active_markers(path: str | Path, scale: float = 1.0) -> dict[int, np.ndarray]:
    """Read an active-marker JSON back into ``{id: xyz / scale}``."""
    try:
        data = json.loads(Path(path).read_text())
        return {int(m["led"]["id"]): np.asarray(m["led"]["xyz"], np.float64) / scale for m in data["active marker"]}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise EvlcError(f"{path}: not an active-marker JSON ({exc})") from None


def export_cvat(seq, path: str | Path) -> int:
    """Write the sequence's boxes as CVAT XML with ``frame`` = 0-based ON-trigger index; returns boxes."""
    ann = seq.annotations  # already renumbered to trigger indices by the Sequence
    out = Annotations(ann.led_id, ann.frame, ann.box)
    cam = seq.calibration.event
    write_cvat(Path(path), out, n_frames=len(seq.on_triggers_us), width=cam.width, height=cam.height, name=seq.name)
    return len(out)


def _kalibr_cam(c: CameraCalibration) -> dict[str, Any]:
    d: dict[str, Any] = {
        "camera_model": "pinhole", "intrinsics": [c.fx, c.fy, c.cx, c.cy], "distortion_model": "radtan",
        "distortion_coeffs": [float(v) for v in c.dist[:4]], "resolution": [c.width, c.height],
        "T_body_cam": [list(map(float, r)) for r in c.T_body_cam],
    }
    if c.dist[4] != 0:
        d["distortion_k3"] = float(c.dist[4])
    return d


def write_kalibr(path: str | Path, calib: Calibration) -> None:
    """Write a Kalibr-like camchain YAML (see the module docstring)."""
    cam0, cam1 = _kalibr_cam(calib.event), _kalibr_cam(calib.frame)
    cam0["rostopic"] = "/prophesee/events"
    cam1["rostopic"] = "/basler/image_raw"
    T10 = np.linalg.inv(calib.frame.body_from_cam) @ calib.event.body_from_cam
    cam1["T_cn_cnm1"] = [list(map(float, r)) for r in T10]
    text = ("# Kalibr-like camchain written by evlc-sim. cam0: event camera (IMX636), cam1: frame camera (Basler).\n"
            "# T_cn_cnm1: cam1-from-cam0. T_body_cam: motion-capture-body-from-camera (evlc-sim extra).\n")
    atomic_write_text(path, text + yaml.safe_dump({"cam0": cam0, "cam1": cam1}, sort_keys=False))


def _from_kalibr(d: dict[str, Any], where: str) -> CameraCalibration:
    try:
        fx, fy, cx, cy = (float(v) for v in d["intrinsics"])
        w, h = (int(v) for v in d["resolution"])
        if d.get("camera_model", "pinhole") != "pinhole":
            raise ValueError(f"camera_model {d['camera_model']!r} (only pinhole)")
        model = d.get("distortion_model", "radtan")
        coeffs = [float(v) for v in d.get("distortion_coeffs", [0, 0, 0, 0])]
        if model not in ("radtan", "plumb_bob") or len(coeffs) not in (4, 5):
            raise ValueError(f"distortion {model!r} with {len(coeffs)} coefficients (only radtan / plumb_bob)")
        dist = tuple(coeffs[:4] + [coeffs[4] if len(coeffs) == 5 else float(d.get("distortion_k3", 0.0))])
        T = np.asarray(d.get("T_body_cam", np.eye(4)), np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"T_body_cam has shape {T.shape}")
        return CameraCalibration(w, h, fx, fy, cx, cy, dist, tuple(tuple(float(v) for v in r) for r in T))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise EvlcError(f"{where}: not a usable Kalibr camera entry ({exc})") from None


def read_calibration_file(path: str | Path) -> Calibration:
    """Read ``calibration.yaml`` (evlc-sim format) or a Kalibr-like camchain (``cam0`` event, ``cam1`` frame).

    A camchain with only ``cam0`` keeps the default frame camera; ``cam1`` without ``T_body_cam`` is placed
    with ``T_cn_cnm1``.

    Raises:
        EvlcError: if the file is missing, not YAML, or neither format.
    """
    from ..calibration import default_calibration

    path = Path(path)
    if not regular_file(path, "calibration file"):
        raise EvlcError(f"{path}: no such calibration file")
    try:
        data = yaml.safe_load(read_text(path, "calibration file"))
    except yaml.YAMLError as exc:
        raise EvlcError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise EvlcError(f"{path}: not a calibration file (expected a mapping with event/frame or cam0/cam1)")
    if "event" in data:
        return Calibration.from_dict(data, where=str(path))
    if "cam0" not in data:
        raise EvlcError(f"{path}: not a calibration file: needs 'event' and 'frame' (evlc-sim) or 'cam0' (Kalibr)")
    ev = _from_kalibr(data["cam0"], f"{path}: cam0")
    if "cam1" in data:
        fr = _from_kalibr(data["cam1"], f"{path}: cam1")
        if "T_body_cam" not in data["cam1"] and "T_cn_cnm1" in data["cam1"]:
            try:
                T10 = np.asarray(data["cam1"]["T_cn_cnm1"], np.float64).reshape(4, 4)
                T = ev.body_from_cam @ np.linalg.inv(T10)
                fr = CameraCalibration(fr.width, fr.height, fr.fx, fr.fy, fr.cx, fr.cy, fr.dist,
                                       tuple(tuple(float(v) for v in r) for r in T))
            except (TypeError, ValueError, np.linalg.LinAlgError) as exc:
                raise EvlcError(f"{path}: cam1.T_cn_cnm1 is not a usable rigid transform ({exc})") from None
    else:
        fr = default_calibration().frame
    return Calibration(ev, fr)
