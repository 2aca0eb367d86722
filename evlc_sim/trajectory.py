"""Camera trajectories: world-from-body poses as a function of time (microseconds).

Only the tripod trajectory exists so far; hand-held trajectories (translation, rotation, free walks with
gait bounce and tremor) implement the same :class:`Trajectory` interface.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class Trajectory(Protocol):
    """Anything that gives body poses at given times."""

    #: True when the pose never changes (lets the generator reuse LED footprints).
    is_static: bool

    def pose(self, t_us: np.ndarray) -> np.ndarray:
        """(N, 4, 4) world-from-body transforms at (N,) times in microseconds."""
        ...


class StaticTrajectory:
    """A recorder on a tripod: one constant pose."""

    is_static = True

    def __init__(self, T_world_body: np.ndarray) -> None:
        self.T_world_body = np.asarray(T_world_body, dtype=np.float64)

    def pose(self, t_us: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t_us))
        return np.repeat(self.T_world_body[None], len(t), axis=0)
