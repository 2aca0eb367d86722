"""The recorder: the motion-capture body's trajectory and the two cameras mounted on it."""

from __future__ import annotations

import numpy as np

from ..calibration import Calibration
from ..scene.trajectory import Trajectory, camera_pose, camera_twist

#: Camera poses kept by :meth:`CameraRig.camera_pose` (the generator asks for a few times again and again).
POSE_CACHE = 64


class CameraRig:
    """Poses and twists of the event and frame cameras on a trajectory of the motion-capture body.

    Args:
        trajectory: world-from-body poses and twists (:class:`evlc_sim.scene.trajectory.Trajectory`).
        calibration: the cameras' mounting (``T_body_cam``) and intrinsics.
    """

    def __init__(self, trajectory: Trajectory, calibration: Calibration) -> None:
        self.trajectory = trajectory
        self._event_bfc = calibration.event.body_from_cam
        self._frame_bfc = calibration.frame.body_from_cam
        self._cache: dict[float, np.ndarray] = {}

    @property
    def is_static(self) -> bool:
        return bool(self.trajectory.is_static)

    def camera_pose(self, t_us: float) -> np.ndarray:
        """(4, 4) world-from-event-camera pose at ``t_us`` (read-only; the last few are kept)."""
        key = float(t_us)
        T = self._cache.get(key)
        if T is None:
            self.cache_poses(np.array([key], dtype=np.float64))
            T = self._cache[key]
        return T

    def cache_poses(self, t_us: np.ndarray) -> None:
        """Evaluate the poses at (N,) times at once into the cache of :meth:`camera_pose`."""
        for key, T in zip(np.asarray(t_us, np.float64).tolist(), self.camera_poses(t_us)):
            T.flags.writeable = False
            if len(self._cache) >= POSE_CACHE:
                self._cache.pop(next(iter(self._cache)))
            self._cache[key] = T

    def camera_poses(self, t_us: np.ndarray) -> np.ndarray:
        """(N, 4, 4) world-from-event-camera poses at (N,) times (one trajectory evaluation)."""
        return camera_pose(self.trajectory, np.asarray(t_us, np.float64), self._event_bfc)

    def frame_camera_pose(self, t_us: float) -> np.ndarray:
        """(4, 4) world-from-frame-camera pose at ``t_us``."""
        return camera_pose(self.trajectory, np.array([t_us], dtype=np.float64), self._frame_bfc)[0]

    def event_twist(self, t_us: float) -> np.ndarray:
        """(6,) event-camera twist ``[w, v]`` in the camera's axes at ``t_us`` (rad/s, m/s)."""
        return camera_twist(self.trajectory, np.array([t_us], dtype=np.float64), self._event_bfc, "camera")[0]

    def frame_twist(self, t_us: float) -> np.ndarray:
        """(6,) frame-camera twist ``[w, v]`` in the camera's axes at ``t_us`` (rad/s, m/s)."""
        return camera_twist(self.trajectory, np.array([t_us], dtype=np.float64), self._frame_bfc, "camera")[0]

    def body_poses(self, t_us: np.ndarray) -> np.ndarray:
        """(N, 4, 4) world-from-body poses (what motion capture reports)."""
        return self.trajectory.pose(np.asarray(t_us, np.float64))
