"""Motion compensation strategies of the localizer: the decoder's grid and the map back to the sensor.

A strategy turns one *motion window* of sensor events into the events the decoder reads, and maps
decoder-grid (canvas) positions back to sensor pixels at a time inside the window:

* :class:`IdentityCompensation` (the paper's "Baseline"): the decoder reads the sensor grid as is;
* :class:`CMaxCompensation` (the paper's "Ours"): Contrast Maximization estimates the window's motion
  from all its events (2-DOF flow or 3-DOF rotation, :mod:`evlc_sim.pipeline.cmax`), the events are
  warped onto a stabilised canvas continuous across windows, and the canvas is re-anchored (moving the
  decoder's live pixels with it) when it drifts by more than half its margin.

:func:`make_compensation` picks one from a method name; :class:`~evlc_sim.pipeline.localizer.Localizer`
drives it window by window (``open_window``, decode, ``close_window``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Protocol

import numpy as np

from ..calibration import CameraCalibration
from ..config import to_dict
from .cmax import BearingTable, CMaxConfig, CMaxResult, ContrastMaximizer, MotionCompensator
from .decoder import TimeMapDecoder
from .detection import LedObservation

#: Maps old float canvas coordinates ``(u, v)`` to new ones after a re-anchoring.
PointMap = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


class Compensation(Protocol):
    """What the localizer needs from a compensation strategy.

    Attributes:
        warp: "none", "flow" or "rotation".
        needs_whole_window: the strategy reads all of a window's events before any of them is decoded
            (so the window must have been fed to its end before a time inside it is asked for).
        width, height: the decoder's grid (pixels).
    """

    warp: str
    needs_whole_window: bool
    width: int
    height: int

    def open_window(self, ev: np.ndarray, t0_us: int, t1_us: int, dec: TimeMapDecoder,
                    ) -> tuple[np.ndarray, CMaxResult | None, PointMap | None]:
        """Start the window ``[t0_us, t1_us)`` holding the time-sorted events ``ev``.

        Returns:
            ``(events on the decoder grid, motion estimate or None, point map or None)``: the point map,
            when the canvas was re-anchored, moves stored decodes with it (the decoder's live pixels have
            been moved already).
        """
        ...

    def close_window(self) -> None:
        """End the current window."""
        ...

    def to_sensor(self, u: np.ndarray, v: np.ndarray, t_us: int) -> tuple[np.ndarray, np.ndarray]:
        """(N,) float decoder-grid positions to sensor pixels at ``t_us`` (inside the current window)."""
        ...

    def observations_to_sensor(self, obs: list[LedObservation], t_us: int) -> list[LedObservation]:
        """LED observations centred on the decoder grid, their centres moved to the sensor at ``t_us``."""
        ...


class IdentityCompensation:
    """No compensation: the decoder reads the sensor grid and positions are sensor pixels.

    Args:
        cam: the event camera.
    """

    warp = "none"
    needs_whole_window = False

    def __init__(self, cam: CameraCalibration) -> None:
        self.width, self.height = cam.width, cam.height

    def open_window(self, ev: np.ndarray, t0_us: int, t1_us: int, dec: TimeMapDecoder,
                    ) -> tuple[np.ndarray, None, None]:
        return ev, None, None

    def close_window(self) -> None:
        return None

    def to_sensor(self, u: np.ndarray, v: np.ndarray, t_us: int) -> tuple[np.ndarray, np.ndarray]:
        return u, v

    def observations_to_sensor(self, obs: list[LedObservation], t_us: int) -> list[LedObservation]:
        return obs


class CMaxCompensation:
    """Contrast Maximization motion compensation onto a stabilised canvas.

    Args:
        cam: the event camera.
        warp: "flow" (2-DOF) or "rotation" (3-DOF).
        cmax: CMax parameters (its ``warp`` is replaced by ``warp``).
        margin_px: margin of the canvas around the sensor (pixels).
    """

    needs_whole_window = True

    def __init__(self, cam: CameraCalibration, warp: str, cmax: CMaxConfig, margin_px: int) -> None:
        bearings = BearingTable(cam) if warp == "rotation" else None
        self.warp = warp
        self.maximizer = ContrastMaximizer(cam, CMaxConfig(**{**to_dict(cmax), "warp": warp}), bearings)
        self.canvas = MotionCompensator(cam, warp, margin_px, bearings)  # type: ignore[arg-type]
        self.width, self.height = self.canvas.width, self.canvas.height

    def open_window(self, ev: np.ndarray, t0_us: int, t1_us: int, dec: TimeMapDecoder,
                    ) -> tuple[np.ndarray, CMaxResult, PointMap | None]:
        res = self.maximizer.estimate(ev["x"], ev["y"], ev["t"], t0_us, t1_us)
        c = self.canvas
        c.begin_window(t0_us, t1_us, res.theta)
        move = c.reanchor_decoder(dec, t0_us) if c.drift_px() > c.margin / 2 else None
        return c.warp_events(ev, on_only=True), res, move  # the decoder reads ON events only

    def close_window(self) -> None:
        self.canvas.end_window()

    def to_sensor(self, u: np.ndarray, v: np.ndarray, t_us: int) -> tuple[np.ndarray, np.ndarray]:
        return self.canvas.to_sensor(u, v, t_us)

    def observations_to_sensor(self, obs: list[LedObservation], t_us: int) -> list[LedObservation]:
        if not obs:
            return obs
        su, sv = self.canvas.to_sensor(np.array([o.u for o in obs]), np.array([o.v for o in obs]), t_us)
        return [replace(o, u=float(a), v=float(b)) for o, a, b in zip(obs, su, sv)]


def make_compensation(method: str, cam: CameraCalibration, warp: str, *, cmax: CMaxConfig, margin_px: int,
                      ) -> IdentityCompensation | CMaxCompensation:
    """The strategy of a localization method: "baseline" (identity) or "cmax" (with ``warp``)."""
    if method == "cmax":
        return CMaxCompensation(cam, warp, cmax, margin_px)
    return IdentityCompensation(cam)
