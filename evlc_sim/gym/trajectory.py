"""A trajectory integrated from camera twists as they arrive (the motion of ``evlc_sim/Active-v0``).

:class:`TwistTrajectory` follows the :class:`~evlc_sim.scene.trajectory.Trajectory` protocol. The camera
moves along **segments** of constant twist: in segment ``s`` (from ``t_s``), with world angular velocity
``w_s`` and world camera-centre velocity ``v_s``,

    R_world_cam(t) = exp((t - t_s) w_s^) R_s,    c(t) = c_s + (t - t_s) v_s,

so the pose and its twist are analytic at every time (the scene sampler and the LED footprints need the
twist). :meth:`TwistTrajectory.set_twist` starts a new segment from a camera-frame twist (an action):
it is turned into the world frame with the orientation at the segment start and then held constant over
the segment (a segment lasts one environment step, 25 ms by default).

**Causality.** A time that has been asked for is *committed*: its pose never changes afterwards. Times
after the last segment's start extend that segment (its twist held constant), and a new segment starts
at the later of the action's time and the latest committed time. The analytic wall's generator asks only
for times before the end of the current step, so every action applies from the step it is given in;
a rendered (MuJoCo) scene renders its next keyframe up to ``scene_events.max_keyframe_interval_us``
ahead, and the motion up to that keyframe is the held twist: an action then takes effect up to one
keyframe interval late (:attr:`TwistTrajectory.latency_us` reports the delay of the latest action).

**Hand shake** (optional): the hand-held perturbations of
:func:`~evlc_sim.scene.trajectory.hand_perturbations` (slow sway of position and angle, hand tremor) on top
of the integrated motion: the position offset is added to the camera centre, the three angle perturbations
are applied as a rotation vector about the camera's own axes, ``R = R_integrated exp(a(t)^)``, with the
exact angular velocity ``w = w_integrated + R J_r(a) a_dot``.
"""

from __future__ import annotations

import threading

import numpy as np

from ..errors import EvlcError
from ..geometry import exp_so3_many, so3_right_jacobian
from ..scene.trajectory import CameraTrajectory, HandConfig, Signal, hand_perturbations


class TwistTrajectory(CameraTrajectory):
    """Camera motion integrated from piecewise-constant twists (see the module docstring).

    Args:
        T_world_cam0: (4, 4) world-from-camera pose at t = 0.
        body_from_cam: (4, 4) ``T_body_cam`` of the camera (the trajectory reports body poses).
        hand: hand-shake model, or None for none.
        rng: source of the hand-shake draws (required with ``hand``).

    Thread-safe: a renderer thread may ask for poses while the environment adds segments.
    """

    def __init__(self, T_world_cam0: np.ndarray, body_from_cam: np.ndarray, hand: HandConfig | None = None,
                 rng: np.random.Generator | None = None) -> None:
        T0 = np.asarray(T_world_cam0, np.float64)
        if T0.shape != (4, 4):
            raise EvlcError(f"TwistTrajectory: the start pose must be 4x4, got {T0.shape}")
        super().__init__(body_from_cam)
        # Segments (the first n of these arrays): start (us), rotation and centre there, world twist.
        self._n = 1
        self._t = np.zeros(64)
        self._R = np.zeros((64, 3, 3))
        self._c = np.zeros((64, 3))
        self._w = np.zeros((64, 3))
        self._v = np.zeros((64, 3))
        self._R[0], self._c[0] = T0[:3, :3], T0[:3, 3]
        self._committed_us = 0.0
        self.latency_us = 0.0
        self._lock = threading.Lock()
        self._hand: tuple[Signal, Signal] | None = None
        if hand is not None:
            if rng is None:
                raise EvlcError("TwistTrajectory: a hand-shake model needs a random generator")
            pos, ang = hand_perturbations(hand, rng, walking=False)
            self._hand = (pos[0], ang[0])

    @property
    def committed_us(self) -> float:
        """The latest time asked for (poses up to it are fixed)."""
        return self._committed_us

    @property
    def segments(self) -> int:
        return self._n

    def set_twist(self, t_us: float, angular_rad_s: np.ndarray, linear_m_s: np.ndarray) -> float:
        """Start a segment at ``t_us`` (or at the latest committed time, if later) with a camera-frame twist.

        Args:
            t_us: when the twist is to start, microseconds.
            angular_rad_s: (3,) angular velocity about the camera axes (x right, y down, z forward), rad/s.
            linear_m_s: (3,) camera-centre velocity along the camera axes, m/s.

        Returns:
            The time (us) from which the twist applies.
        """
        w_cam = np.asarray(angular_rad_s, np.float64).reshape(3)
        v_cam = np.asarray(linear_m_s, np.float64).reshape(3)
        if not (np.all(np.isfinite(w_cam)) and np.all(np.isfinite(v_cam))):
            raise EvlcError("TwistTrajectory: the twist must be finite")
        with self._lock:
            last = self._n - 1
            start = max(float(t_us), self._committed_us, float(self._t[last]))
            R, c = self._nominal(np.array([start]))
            self.latency_us = start - float(t_us)
            if start > self._t[last]:  # else: replaces a segment nobody has looked into yet
                if self._n == len(self._t):
                    self._grow()
                last = self._n
                self._n += 1
            self._t[last], self._R[last], self._c[last] = start, R[0], c[0]
            self._w[last] = R[0] @ w_cam
            self._v[last] = R[0] @ v_cam
            return start

    def _grow(self) -> None:
        for name in ("_t", "_R", "_c", "_w", "_v"):
            a = getattr(self, name)
            setattr(self, name, np.concatenate([a, np.zeros_like(a)]))

    def _nominal(self, t_us: np.ndarray, s: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Integrated (N, 3, 3) rotations and (N, 3) centres at (N,) times (in segments ``s``)."""
        s = self._segment(t_us) if s is None else s
        dt = (t_us - self._t[s]) * 1e-6
        R = exp_so3_many(self._w[s] * dt[:, None]) @ self._R[s]
        c = self._c[s] + self._v[s] * dt[:, None]
        return R, c

    def _segment(self, t_us: np.ndarray) -> np.ndarray:
        """(N,) index of the segment holding each time (the first for times before 0)."""
        return np.maximum(np.searchsorted(self._t[:self._n], t_us, side="right") - 1, 0)

    def camera_pose_twist(self, t_us: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 4, 4) ``T_world_cam`` and (N, 6) camera twist (world angular velocity, centre velocity).

        Times before 0 are held at the start pose's segment; every time asked for is committed.
        """
        t = np.atleast_1d(np.asarray(t_us, np.float64))
        with self._lock:
            if len(t):
                self._committed_us = max(self._committed_us, float(t.max()))
            s = self._segment(t)
            R, c = self._nominal(t, s)
            w, v = self._w[s], self._v[s]  # (fancy indexing copies)
        if self._hand is not None:
            ts = t * 1e-6
            p, p_dot = self._hand[0](ts)
            a, a_dot = self._hand[1](ts)
            R = R @ exp_so3_many(a)
            c = c + p
            v = v + p_dot
            w = w + np.einsum("nij,nj->ni", R, np.einsum("nij,nj->ni", so3_right_jacobian(a), a_dot))
        T = np.zeros((len(t), 4, 4))
        T[:, :3, :3] = R
        T[:, :3, 3] = c
        T[:, 3, 3] = 1.0
        return T, np.concatenate([w, v], axis=1)

    def camera_pose(self, t_us: np.ndarray) -> np.ndarray:
        """(N, 4, 4) world-from-camera poses."""
        return self.camera_pose_twist(t_us)[0]
