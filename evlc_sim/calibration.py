"""Camera calibration: pinhole intrinsics, OpenCV plumb-bob distortion, resolution, camera-to-body extrinsics.

The E-VLC release publishes no calibration; :func:`default_calibration` is a documented default built from
the lens and pixel pitch (8 mm or 16 mm lens on the IMX636's 4.86 um pixels; Basler acA1300-200um with
4.8 um pixels), with the cameras 5-10 cm from the motion-capture body as the paper states.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .errors import EvlcError
from .geometry import make_transform

EVENT_WIDTH, EVENT_HEIGHT = 1280, 720
FRAME_WIDTH, FRAME_HEIGHT = 1280, 1024
EVENT_PITCH_M = 4.86e-6
FRAME_PITCH_M = 4.8e-6
#: Largest image side accepted (event coordinates are stored as uint16).
MAX_IMAGE_SIDE = 65535


@dataclass(frozen=True)
class CameraCalibration:
    """One camera.

    Attributes:
        width: image width in pixels.
        height: image height in pixels.
        fx, fy: focal lengths in pixels.
        cx, cy: principal point in pixels (pixel centres at integer coordinates).
        dist: OpenCV distortion (k1, k2, p1, p2, k3).
        T_body_cam: (4, 4) body-from-camera transform (metres), as nested tuples.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    dist: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    T_body_cam: tuple[tuple[float, ...], ...] = field(
        default=((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    )

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v <= MAX_IMAGE_SIDE:
                raise ValueError(f"{name} must be an integer 1..{MAX_IMAGE_SIDE} pixels, got {v!r}")
        for name in ("fx", "fy"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive focal length in pixels, got {v!r}")
        for name, side in (("cx", self.width), ("cy", self.height)):
            v = getattr(self, name)
            if not (np.isfinite(v) and -side <= v <= 2 * side):
                raise ValueError(f"{name} = {v!r} is not a principal point of a {self.width}x{self.height} image")
        if len(self.dist) != 5 or not np.all(np.isfinite(np.asarray(self.dist, np.float64))):
            raise ValueError(f"dist must be five finite numbers (k1, k2, p1, p2, k3), got {list(self.dist)}")
        T = np.asarray(self.T_body_cam, np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError("T_body_cam must be a 4x4 matrix of finite numbers")
        R = T[:3, :3]
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-3 or np.linalg.det(R) <= 0 or np.abs(T[3] - [0, 0, 0, 1]).max() > 1e-9:
            raise ValueError("T_body_cam must be a rigid transform (a rotation, a translation, last row 0 0 0 1)")

    @property
    def K(self) -> np.ndarray:
        """(3, 3) intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def dist_array(self) -> np.ndarray:
        """(5,) distortion coefficients as a float64 array."""
        return np.asarray(self.dist, dtype=np.float64)

    @property
    def body_from_cam(self) -> np.ndarray:
        """(4, 4) ``T_body_cam`` as an array."""
        return np.asarray(self.T_body_cam, dtype=np.float64)

    def project(self, p_cam: np.ndarray) -> np.ndarray:
        """Project (N, 3) camera-frame points to (N, 2) distorted pixel coordinates (OpenCV model).

        Points with z <= 0 give NaN.
        """
        p = np.asarray(p_cam, dtype=np.float64)
        z = p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = np.where(z > 0, p[:, 0] / z, np.nan)
            yn = np.where(z > 0, p[:, 1] / z, np.nan)
        k1, k2, p1, p2, k3 = self.dist
        r2 = xn * xn + yn * yn
        radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
        xd = xn * radial + 2 * p1 * xn * yn + p2 * (r2 + 2 * xn * xn)
        yd = yn * radial + p1 * (r2 + 2 * yn * yn) + 2 * p2 * xn * yn
        return np.stack([self.fx * xd + self.cx, self.fy * yd + self.cy], axis=1)

    def undistort(self, uv: np.ndarray) -> np.ndarray:
        """(N, 2) distorted pixels to (N, 2) normalised, undistorted image coordinates (x/z, y/z)."""
        import cv2

        pts = np.asarray(uv, dtype=np.float64).reshape(-1, 1, 2)
        if len(pts) == 0:
            return np.zeros((0, 2))
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
        if hasattr(cv2, "undistortPointsIter"):  # OpenCV 4.x
            und = cv2.undistortPointsIter(pts, self.K, self.dist_array, None, None, crit)
        else:  # OpenCV 5 folds the iterative variant into undistortPoints
            und = cv2.undistortPoints(pts, self.K, self.dist_array, None, None, None, crit)
        return und.reshape(-1, 2)

    def to_dict(self) -> dict[str, Any]:
        """Plain mapping for YAML."""
        return {
            "width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy, "cx": self.cx,
            "cy": self.cy, "dist": list(self.dist), "T_body_cam": [list(r) for r in self.T_body_cam],
        }


@dataclass(frozen=True)
class Calibration:
    """Both cameras of the recorder: ``event`` (IMX636) and ``frame`` (Basler)."""

    event: CameraCalibration
    frame: CameraCalibration

    def to_dict(self) -> dict[str, Any]:
        """Plain mapping for ``calibration.yaml``."""
        return {"format": "evlc-sim calibration 1", "event": self.event.to_dict(), "frame": self.frame.to_dict()}

    @staticmethod
    def from_dict(data: dict[str, Any], *, where: str = "calibration") -> Calibration:
        """Parse the mapping written by :meth:`to_dict`.

        Raises:
            EvlcError: naming the missing or malformed entry.
        """
        from .config import from_dict

        try:
            cams = {k: dict(data[k]) for k in ("event", "frame")}
        except (KeyError, TypeError, ValueError):
            raise EvlcError(f"{where}: needs 'event' and 'frame' camera entries (mappings)") from None
        out = {}
        for k, c in cams.items():
            try:
                T = np.asarray(c.get("T_body_cam", np.eye(4)), dtype=float)
            except (TypeError, ValueError):
                raise EvlcError(f"{where}: {k}.T_body_cam must be a 4x4 matrix of numbers") from None
            if T.shape != (4, 4):
                raise EvlcError(f"{where}: {k}.T_body_cam must be 4x4, got shape {T.shape}")
            c["T_body_cam"] = tuple(tuple(float(v) for v in row) for row in T)
            out[k] = from_dict(CameraCalibration, c, _where=f"{where}.{k}")
        return Calibration(**out)


LensPreset = Literal["8mm", "16mm"]


@dataclass(frozen=True)
class CalibrationConfig:
    """How the default calibration is built.

    Attributes:
        event_lens: lens of the event camera ("8mm" or "16mm").
        frame_focal_mm: focal length of the frame camera's lens in millimetres.
        event_dist: distortion (k1, k2, p1, p2, k3) of the event camera.
        frame_dist: distortion of the frame camera.
        event_offset_m: position of the event camera centre in the body frame, metres.
        frame_offset_m: position of the frame camera centre in the body frame, metres (the stereo
            baseline is the difference with ``event_offset_m``).
    """

    event_lens: LensPreset = "8mm"
    frame_focal_mm: float = 8.0
    event_dist: tuple[float, float, float, float, float] = (-0.08, 0.05, 0.0, 0.0, 0.0)
    frame_dist: tuple[float, float, float, float, float] = (-0.06, 0.03, 0.0, 0.0, 0.0)
    event_offset_m: tuple[float, float, float] = (0.03, -0.06, -0.02)
    frame_offset_m: tuple[float, float, float] = (-0.03, -0.06, -0.02)


def default_calibration(cfg: CalibrationConfig = CalibrationConfig(),
                        event_size: tuple[int, int] = (EVENT_WIDTH, EVENT_HEIGHT)) -> Calibration:
    """The documented default: ideal pinholes from lens focal length and pixel pitch.

    The body frame is the camera frame translated by the offsets (no rotation), which matches a
    motion-capture marker tree mounted on top of the recorder.

    Args:
        cfg: lenses, distortion and offsets.
        event_size: (width, height) of the event camera in pixels. A size other than the IMX636's 1280x720
            is the same sensor read out binned (a reduced resolution for fast simulation): the same field
            of view, the focal length in pixels scaled by ``width / 1280`` (the pixel pitch by its
            inverse), the principal point at the new centre. The aspect ratio must stay 16:9.

    Raises:
        EvlcError: for a non-positive size or one whose aspect ratio is not the sensor's.
    """
    w, h = (int(v) for v in event_size)
    scale = w / EVENT_WIDTH
    if w <= 0 or h <= 0 or abs(h - EVENT_HEIGHT * scale) > 0.5:
        raise EvlcError(f"event camera size {w}x{h}: must be the {EVENT_WIDTH}x{EVENT_HEIGHT} sensor or a binned "
                        f"readout of it with the same 16:9 aspect ratio (e.g. 640x360, 320x180)")
    f_event_m = {"8mm": 8e-3, "16mm": 16e-3}[cfg.event_lens]
    fe = f_event_m / EVENT_PITCH_M * scale
    ff = cfg.frame_focal_mm * 1e-3 / FRAME_PITCH_M

    def T(offset: tuple[float, float, float]) -> tuple[tuple[float, ...], ...]:
        M = make_transform(np.eye(3), np.asarray(offset))
        return tuple(tuple(float(v) for v in row) for row in M)

    event = CameraCalibration(
        w, h, fe, fe, (w - 1) / 2, (h - 1) / 2,
        cfg.event_dist, T(cfg.event_offset_m),
    )
    frame = CameraCalibration(
        FRAME_WIDTH, FRAME_HEIGHT, ff, ff, (FRAME_WIDTH - 1) / 2, (FRAME_HEIGHT - 1) / 2,
        cfg.frame_dist, T(cfg.frame_offset_m),
    )
    return Calibration(event, frame)
