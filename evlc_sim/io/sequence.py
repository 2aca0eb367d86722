"""The :class:`Sequence`: streamed access to one recording, synthetic or real, in the E-VLC layout."""

from __future__ import annotations

import json
from collections.abc import Iterator
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..calibration import Calibration, default_calibration
from ..errors import EvlcError
from . import layout
from .atomic import atomic_path, atomic_write_text
from .cvat import Annotations, read_cvat
from .events_h5 import EventsFile


def write_led_map(path: Path, leds: dict[int, np.ndarray]) -> None:
    """Write ``references/leds.json``: ``{"LED": {"<id>": [x, y, z]}}`` in world metres."""
    data = {"LED": {str(int(k)): [float(c) for c in v] for k, v in sorted(leds.items())}}
    atomic_write_text(path, json.dumps(data, indent=1) + "\n")


def read_led_maps(folder: Path) -> dict[int, np.ndarray]:
    """Read every ``references/*.json`` LED map (E-VLC format) and merge them.

    Raises:
        EvlcError: if a file is not JSON of the form ``{"LED": {"<id>": [x, y, z]}}``.
    """
    out: dict[int, np.ndarray] = {}
    for path in sorted(folder.glob("*.json")):
        try:
            data = json.loads(path.read_text())
            for k, v in data["LED"].items():
                xyz = np.asarray(v, dtype=np.float64)
                if xyz.shape != (3,):
                    raise ValueError(f"LED {k} has {xyz.size} coordinates")
                out[int(k)] = xyz
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise EvlcError(f"{path}: not an LED map {{\"LED\": {{\"<id>\": [x, y, z]}}}} ({exc})") from None
    return out


def write_poses(path: Path, t_us: np.ndarray, T_world_body: np.ndarray, calib: Calibration) -> None:
    """Write ``gt_pose.npz`` (keys documented in docs/format.md)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, t_us=np.asarray(t_us, np.int64), T_world_body=np.asarray(T_world_body, np.float64),
                     T_body_event_cam=calib.event.body_from_cam, T_body_frame_cam=calib.frame.body_from_cam)


class Sequence:
    """One sequence folder. Opening reads only small files; events are read in windows on demand.

    Use :meth:`open`; close with :meth:`close` or a ``with`` block.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._events: EventsFile | None = None
        self.notes: list[str] = []  # decisions the loader took about this folder, for ``info``

    @classmethod
    def open(cls, path: str | Path) -> "Sequence":
        """Open a sequence folder.

        Raises:
            EvlcError: if the folder does not exist or holds no ``prophesee0/events.hdf5``.
        """
        path = Path(path)
        if not path.is_dir():
            raise EvlcError(f"{path}: no such sequence folder")
        if not (path / layout.EVENTS).is_file():
            hint = " (an unfinished evlc-sim output?)" if path.name.startswith(".tmp-") else ""
            raise EvlcError(f"{path}: not a sequence folder: {layout.EVENTS} is missing{hint}")
        seq = cls(path)
        seq.events  # open now, so a corrupt event file is reported at open time
        return seq

    def close(self) -> None:
        """Close the event file."""
        if self._events is not None:
            self._events.close()
            self._events = None

    def __enter__(self) -> "Sequence":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def name(self) -> str:
        return self.path.name

    @cached_property
    def meta(self) -> dict[str, Any] | None:
        """``sequence.yaml`` (synthetic sequences), or None."""
        p = self.path / layout.SEQUENCE
        if not p.is_file():
            return None
        try:
            return yaml.safe_load(p.read_text())
        except yaml.YAMLError as exc:
            raise EvlcError(f"{p}: not valid YAML ({str(exc).splitlines()[0]})") from None

    @property
    def is_synthetic(self) -> bool:
        return self.meta is not None

    @cached_property
    def calibration(self) -> Calibration:
        """``calibration.yaml``, or the documented default when the folder has none (real E-VLC)."""
        p = self.path / layout.CALIBRATION
        if not p.is_file():
            self.notes.append("no calibration.yaml: using the documented default calibration")
            return default_calibration()
        try:
            data = yaml.safe_load(p.read_text())
        except yaml.YAMLError as exc:
            raise EvlcError(f"{p}: not valid YAML ({str(exc).splitlines()[0]})") from None
        return Calibration.from_dict(data, where=str(p))

    @property
    def events(self) -> EventsFile:
        """The event file, opened on first use."""
        if self._events is None:
            cam = self.calibration.event
            self._events = EventsFile(self.path / layout.EVENTS, cam.width, cam.height)
        return self._events

    def iter_events(self, window_us: int, t0_us: int | None = None, t1_us: int | None = None,
                    ) -> Iterator[tuple[int, int, np.ndarray]]:
        """Yield ``(t0, t1, events)`` windows (see :meth:`EventsFile.iter_windows`)."""
        return self.events.iter_windows(window_us, t0_us, t1_us)

    @cached_property
    def triggers(self) -> tuple[np.ndarray, np.ndarray]:
        """Trigger edges ``(t_us, type)``."""
        return self.events.triggers()

    @property
    def on_triggers_us(self) -> np.ndarray:
        """(M,) int64 times of the ON trigger edges (120 Hz)."""
        t, kind = self.triggers
        return t[kind == 1]

    @cached_property
    def frame_times_us(self) -> np.ndarray:
        """(F,) int64 frame timestamps: the file if present, else every third ON trigger."""
        p = self.path / layout.FRAME_TIMES
        if p.is_file():
            text = p.read_text()
            if not text.strip():
                return np.zeros(0, np.int64)
            try:
                return np.array([int(v) for v in text.split()], dtype=np.int64)
            except ValueError as exc:
                raise EvlcError(f"{p}: expected one integer timestamp (us) per line ({exc})") from None
        return self.on_triggers_us[0::3]

    @cached_property
    def led_map(self) -> dict[int, np.ndarray]:
        """LED id -> (3,) world position in metres, from ``references/*.json``."""
        return read_led_maps(self.path / "references")

    @cached_property
    def gt_poses(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(t_us, T_world_body)``: (P,) int64 and (P, 4, 4) float64, or None without ``gt_pose.npz``."""
        p = self.path / layout.GT_POSE
        if not p.is_file():
            return None
        try:
            with np.load(p) as z:
                return np.asarray(z["t_us"], np.int64), np.asarray(z["T_world_body"], np.float64)
        except (KeyError, ValueError, OSError) as exc:
            raise EvlcError(f"{p}: not a gt_pose.npz with keys t_us and T_world_body ({exc})") from None

    def gt_camera_pose(self, t_us: np.ndarray, camera: str = "event") -> np.ndarray:
        """(N, 4, 4) world-from-camera GT poses at ``t_us``, interpolated (linear position, slerp rotation).

        Raises:
            EvlcError: if the sequence has no GT poses.
        """
        from scipy.spatial.transform import Rotation, Slerp

        gt = self.gt_poses
        if gt is None:
            raise EvlcError(f"{self.path}: no {layout.GT_POSE}, so no ground-truth pose")
        t, T = gt
        tq = np.clip(np.asarray(t_us, np.float64), t[0], t[-1])
        if len(t) == 1:
            Tb = np.repeat(T[:1], len(tq), axis=0)
        else:
            slerp = Slerp(t.astype(np.float64), Rotation.from_matrix(T[:, :3, :3]))
            Tb = np.zeros((len(tq), 4, 4))
            Tb[:, :3, :3] = slerp(tq).as_matrix()
            for k in range(3):
                Tb[:, k, 3] = np.interp(tq, t, T[:, k, 3])
            Tb[:, 3, 3] = 1
        cam = self.calibration.event if camera == "event" else self.calibration.frame
        return Tb @ cam.body_from_cam

    @cached_property
    def annotations(self) -> Annotations:
        """LED boxes from ``annotation.yaml`` (empty when absent)."""
        p = self.path / layout.ANNOTATION
        if not p.is_file():
            return Annotations.empty()
        return read_cvat(p)

    def summary(self) -> dict[str, Any]:
        """Duration, event count and rate, LEDs, triggers, frames, annotations (for ``evlc-sim info``)."""
        ev = self.events
        t0, t1 = ev.t_first_us, ev.t_last_us
        dur_s = (t1 - t0) / 1e6 if ev.n_events > 1 else 0.0
        trig_t, trig_k = self.triggers
        out: dict[str, Any] = {
            "path": str(self.path),
            "synthetic": self.is_synthetic,
            "events": int(ev.n_events),
            "t_first_us": t0,
            "t_last_us": t1,
            "duration_s": round(dur_s, 6),
            "event_rate_mev_s": round(ev.n_events / dur_s / 1e6, 4) if dur_s > 0 else None,
            "leds": sorted(self.led_map),
            "triggers_on": int(np.sum(trig_k == 1)),
            "triggers_total": int(len(trig_t)),
            "frames": int(len(self.frame_times_us)),
            "frames_video": (self.path / layout.FRAMES_MP4).is_file(),
            "annotation_boxes": len(self.annotations),
            "gt_poses": 0 if self.gt_poses is None else int(len(self.gt_poses[0])),
        }
        if self.meta:
            out["scenario"] = self.meta.get("config", {}).get("scenario")
            out["sensitivity"] = self.meta.get("config", {}).get("sensitivity")
            out["lux"] = self.meta.get("config", {}).get("lux")
            out["seed"] = self.meta.get("config", {}).get("seed")
        self.calibration  # records a note if the default is used
        out["notes"] = list(self.notes)
        return out
