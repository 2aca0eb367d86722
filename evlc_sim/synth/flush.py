"""The grid flush: pixel events of a grid step, merged with its background noise, through the readout."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..events import EVENT_DTYPE, merge_time_sorted
from ..sim.noise import NoiseModel
from ..sim.readout import Readout

#: Longest time (us) between two updates of the scene illuminance that the noise rates follow.
NOISE_MAP_US = 10_000


def joined(evs: list, srcs: list) -> tuple[np.ndarray, np.ndarray]:
    """The events and sources of consecutive parts as one pair of arrays (a single part is not copied)."""
    if len(evs) == 1:
        return evs[0], srcs[0]
    if not evs:
        return np.zeros(0, EVENT_DTYPE), np.zeros(0, np.int32)
    return np.concatenate(evs), np.concatenate(srcs)


class GridFlush:
    """Collects the pixels' events between grid points; at each one adds the noise and runs the readout.

    Args:
        noise: background activity and hot pixels.
        readout: the sensor's readout (bandwidth, FIFO, ERC, mis-stamps).
        scene_lux: (H*W,) float64 the scene illuminance the noise rates follow (an array updated in place by
            its owner, or constant).
        keyframe_lux: for a moving rendered camera, ``() -> (H*W,)`` the latest keyframe's illuminance:
            the noise rates then follow it, updated at most every :data:`NOISE_MAP_US` (the rates change
            slowly with lux, so the noise model's per-map tile bounds are reused in between).
    """

    def __init__(self, noise: NoiseModel, readout: Readout, scene_lux: np.ndarray,
                 keyframe_lux: Callable[[], np.ndarray] | None = None) -> None:
        self.noise = noise
        self.readout = readout
        self._scene_lux = scene_lux
        self._keyframe_lux = keyframe_lux
        self._pending_ev: list[np.ndarray] = []
        self._pending_src: list[np.ndarray] = []
        self._noise_t = 0
        self._noise_map_t = 0
        # (a keyframe's array is never changed in place)
        self._noise_lux = keyframe_lux() if keyframe_lux is not None else scene_lux

    def add(self, ev: np.ndarray, src: np.ndarray) -> None:
        """Pixel events (time-sorted, after the previous ones) and their (N,) int32 sources."""
        self._pending_ev.append(ev)
        self._pending_src.append(src)

    def flush(self, t_us: int) -> tuple[np.ndarray, np.ndarray]:
        """The events since the last grid point with the noise of ``[last, t_us)``, through the readout."""
        ev, src = joined(self._pending_ev, self._pending_src)
        self._pending_ev, self._pending_src = [], []
        ev, src = merge_time_sorted(ev, src, *self.noise.process(self._noise_lux, self._noise_t, t_us))
        lux = self._scene_lux
        if self._keyframe_lux is not None:
            lux = self._noise_lux
            if t_us >= self._noise_map_t + NOISE_MAP_US:
                lux, self._noise_map_t = self._keyframe_lux(), t_us
        self._noise_t, self._noise_lux = t_us, lux
        return self.readout.process(ev, src, t_us)
