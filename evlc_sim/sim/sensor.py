"""IMX636 event-sensor model: per-pixel state fed interval by interval, LED and scene events in one stream.

The configuration and its bias mapping are in :mod:`evlc_sim.sim.sensor_config` (re-exported here), the
per-pixel state and the kernel runs in :mod:`evlc_sim.sim.pixel_runner`, the events waiting for their window
in :mod:`evlc_sim.sim.event_release`, the pixel model itself in :mod:`evlc_sim.kernels.pixel`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import EvlcError
from ..kernels import pixel as kp
from .event_release import EventRelease
from .pixel_runner import PixelRunner, no_leds
from .sensor_config import Biases, BiasMapping, SensorConfig, check_sensor_config

__all__ = [
    "BiasMapping",
    "Biases",
    "LedInput",
    "ScenePairPass",
    "SensorConfig",
    "SensorModel",
    "check_sensor_config",
]


@dataclass
class LedInput:
    """What the LEDs do to the sensor during one interval ``[t0_us, t1_us)``.

    Attributes:
        pix: (K,) int64 flat pixel indices (row * width + col), unique.
        cptr, cled, cw: CSR of LED contributions per pixel ((K+1,), (nnz,) LED index, (nnz,) lux when on).
        eptr, et_us, elev: CSR of LED edges per LED ((J+1,), (M,) float64 times, (M,) uint8 levels).
        level0: (J,) uint8 LED levels at ``t0_us``.
        led_ids: (J,) int32 LED IDs (ground-truth source tags).
    """

    pix: np.ndarray
    cptr: np.ndarray
    cled: np.ndarray
    cw: np.ndarray
    eptr: np.ndarray
    et_us: np.ndarray
    elev: np.ndarray
    level0: np.ndarray
    led_ids: np.ndarray


class SensorModel:
    """Stateful per-pixel sensor: feed it intervals in time order, get time-sorted events.

    The state (photoreceptor, reference, last event, counters) persists across calls, so synthesising a
    sequence in windows gives the same events as one call over the whole sequence. LED events and scene
    events (rendered samples, ESIM-style) share this one per-pixel state and come out as one stream.

    Two ways to feed a rendered scene: full images at both ends of every :meth:`process` interval, or one
    keyframe interval at a time: :meth:`begin_scene_pair` computes the pixels no LED lights over the whole
    interval, pixel by pixel in parallel chunks, and returns a :class:`ScenePairPass` through which the
    interval's sample intervals are then processed (with the same events). A window with much work (many
    LED pixels over many edges) runs its pixels in parallel chunks too; pixels are independent and the
    chunks fixed, so the events never depend on the number of threads.

    Args:
        cfg: sensor configuration.
        rng: generator for the fixed-pattern threshold mismatch and the key of per-event draws.

    Attributes:
        cfg: the configuration.
        pixels: the per-pixel state and the kernel runs (:class:`evlc_sim.sim.pixel_runner.PixelRunner`; its
            buffer sizes and parallel threshold can be tuned, with the same events).
    """

    def __init__(self, cfg: SensorConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        n = cfg.width * cfg.height
        self.pixels = PixelRunner(cfg, rng)
        self._release = EventRelease(cfg.width)
        self._live = np.zeros(0, dtype=np.int64)  # pixels with a crossing still pending
        # The last scene pass's pixels with a crossing pending at its end (joining the live set then).
        self._pass_live: tuple[float, np.ndarray] | None = None
        self._pass: ScenePairPass | None = None  # the open keyframe interval
        self._first_scene: np.ndarray | None = None  # untouched pixels start there
        self._scene_ref: np.ndarray | None = None  # the scene array of the previous call (identity)
        self._scene_started = False
        self._mark = np.zeros(n, dtype=np.bool_)
        self._mark2 = np.zeros(n, dtype=np.bool_)
        self._sel = np.empty(n, dtype=np.int64)
        self._rows_of = np.full(n, -1, dtype=np.int64)  # row in the open pass's lux of its LED pixels

    def process(
        self, inp: LedInput, scene_lux: np.ndarray, t0_us: float, t1_us: float,
        scene_lux_end: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Synthesise the interval ``[t0_us, t1_us)`` from full scene images.

        Args:
            inp: the LEDs' contributions and edges in the interval.
            scene_lux: (H*W,) float64 scene-referred illuminance of every pixel (row-major) at ``t0_us``.
            t0_us, t1_us: the interval in microseconds; intervals must follow each other without gaps, and
                not fall inside a keyframe interval opened by :meth:`begin_scene_pair` (those go through its
                :class:`ScenePairPass`).
            scene_lux_end: (H*W,) float64 scene illuminance at ``t1_us``, or None for a scene constant over
                the interval. Between the two, ``ln(lux + E_dark)`` is linear in time (ESIM's rule between
                rendered samples); an interval with a ramp must be a whole interval between two scene
                samples, and the sample times must not depend on how the sequence is cut into windows.

        Returns:
            ``(events, source)``: events stamped in ``[t0_us, t1_us)`` (sorted by time, then pixel, then
            polarity; :data:`EVENT_DTYPE`) and (N,) int32 ground-truth sources (LED ID, or a negative code
            from :mod:`evlc_sim.events`: scene events are ``SOURCE_SCENE``). Events whose stamp (crossing
            time plus latency) falls later are returned by a later call.

        The pixels visited are those an LED lights, those with a crossing pending, and (when the scene
        array is a new object or a ramp is given) those whose scene illuminance leaves their visit band
        (``cfg.scene_band_frac``, ``cfg.scene_change_min_rel``); passing the same unchanged array object
        again skips that full-frame comparison.
        """
        if scene_lux is None:
            raise EvlcError("SensorModel.process needs the scene at t0_us: the sample intervals of a keyframe "
                            "interval go through the ScenePairPass that begin_scene_pair returns")
        t0, t1 = float(t0_us), float(t1_us)
        self._leave_pass(t0)
        scene_end = scene_lux if scene_lux_end is None else scene_lux_end
        pix, cptr = self._listed(inp, scene_lux, scene_end, t0)
        knot_e = np.empty((len(pix), 2), dtype=np.float64)
        knot_e[:, 0] = scene_lux[pix]
        knot_e[:, 1] = knot_e[:, 0] if scene_lux_end is None else scene_end[pix]
        return self._visit(inp, pix, cptr, knot_e, t0, t1)

    def begin_scene_pair(self, t_us: np.ndarray, pix: np.ndarray, lux: np.ndarray, led_pix: np.ndarray,
                         scene_lux0: np.ndarray, use: np.ndarray | None = None,
                         pat: np.ndarray | None = None) -> ScenePairPass:
        """Open one keyframe interval: compute its scene-only pixels at once, pixel by pixel over its samples.

        Call it at the interval's start, then process each of its sample intervals through the returned
        pass (``scene_lux0`` must stay unchanged until the next pair). The pass covers the changing pixels
        that no LED lights during the interval and the pixels with a crossing pending and no LED; its events
        are released, merged in time order, by the calls whose windows they fall in. The LED pixels
        (``led_pix``) stay with :meth:`ScenePairPass.process`, which visits only those of them that change.
        The events are those of calling :meth:`process` on every sample interval with the full images (the
        same crossings, in the same per-pixel state), without visiting the other pixels at every sample.
        Opening the next keyframe interval closes this one.

        Args:
            t_us: (n + 1,) sample times of the interval (the start, ..., the keyframe).
            pix: (K,) int64 pixels that may change in it (:class:`evlc_sim.scene.sampling.ScenePair`).
            lux: (K, n + 1) float64 their scene illuminance at the sample times.
            led_pix: (L,) int64 every pixel an LED lights in any of the interval's sample intervals.
            scene_lux0: (H*W,) float64 the scene at ``t_us[0]``.
            use, pat: the pixels' sample patterns (:class:`evlc_sim.scene.sampling.ScenePair`; default: every
                pixel uses every sample). The LED pixels take every column of ``lux``.

        Returns:
            The open keyframe interval.
        """
        if use is None or pat is None:
            use, pat = np.ones((1, len(t_us)), np.bool_), np.zeros(len(pix), np.int64)
        n = self.cfg.width * self.cfg.height
        if scene_lux0.shape != (n,):
            raise EvlcError(f"scene illuminance must have shape ({n},) (row-major H*W), got {scene_lux0.shape}")
        if self._pass is not None:
            self._pass.close()
        self._fold_pass_live()
        mark = self._mark
        mark[led_pix] = True
        if not self._scene_started:
            if self._first_scene is None:
                self._first_scene = np.array(scene_lux0, dtype=np.float64)
            mark[self._live] = True
            self._start_scene(mark, float(t_us[0]))
            mark[self._live] = False
            mark[led_pix] = True
        in_led = mark[pix]
        live = self._live
        live_led = mark[live]
        free = live[~live_led]  # pending pixels without LEDs: the pass takes them
        self._live = live[live_led]
        mark[led_pix] = False
        t_us = np.asarray(t_us, np.float64)
        self._pass = ScenePairPass(self, t_us, pix, lux, scene_lux0, in_led, self._rows_of, free)
        self._scene_pass(t_us, pix, lux, scene_lux0, use, pat, in_led, free)
        return self._pass

    def quiet_pixels(self, pix: np.ndarray, lo_lux: np.ndarray, hi_lux: np.ndarray) -> np.ndarray:
        """(K,) bool: pixels that cannot fire while their scene stays within ``[lo_lux, hi_lux]``.

        Those settled inside their visit band (no crossing pending, the range within the band): a scene
        pass skips them at every sample, so their samples need not be made.
        """
        lo, hi = self.pixels.band(pix)
        ok = (lo <= lo_lux) & (hi_lux <= hi)
        mark = self._mark2
        pending = [self._live] + ([self._pass_live[1]] if self._pass_live is not None else [])
        for p in pending:
            mark[p] = True
        ok &= ~mark[pix]
        for p in pending:
            mark[p] = False
        return ok

    def flush(self) -> tuple[np.ndarray, np.ndarray]:
        """Events stamped after the last window end (call once at the end of a sequence), time-sorted."""
        return self._release.flush()

    def run_single_led(self, pix: np.ndarray, lux_on: np.ndarray, edge_t_us: np.ndarray,
                       edge_level: np.ndarray, scene_lux: np.ndarray, bounds_us: np.ndarray,
                       led_id: int = 0, level0: int = 0) -> np.ndarray:
        """Drive the model with one LED over consecutive windows and flush (for studies and tests).

        Args:
            pix: (K,) flat pixel indices the LED lights.
            lux_on: (K,) illuminance the LED adds to each of them when on.
            edge_t_us: (M,) increasing LED edge times; edge_level: (M,) levels after each edge.
            scene_lux: (H*W,) scene illuminance.
            bounds_us: (W+1,) window boundaries, starting where the model's state starts.
            led_id: ground-truth tag of the LED.
            level0: LED level before the first edge.

        Returns:
            All events, time-sorted, including those stamped after the last boundary.
        """
        pix = np.asarray(pix, np.int64)
        k = len(pix)
        cptr = np.arange(k + 1, dtype=np.int64)
        cled = np.zeros(k, np.int64)
        level = np.array([level0], np.uint8)
        out = []
        for a, b in zip(bounds_us[:-1], bounds_us[1:]):
            sel = (edge_t_us >= a) & (edge_t_us < b)
            inp = LedInput(pix, cptr, cled, np.asarray(lux_on, np.float64), np.array([0, int(sel.sum())]),
                           np.asarray(edge_t_us[sel], np.float64), np.asarray(edge_level[sel], np.uint8),
                           level.copy(), np.array([led_id], np.int32))
            if sel.any():
                level[0] = edge_level[sel][-1]
            out.append(self.process(inp, scene_lux, float(a), float(b))[0])
        out.append(self.flush()[0])
        return np.concatenate(out)

    # -- the steps shared by both ways -----------------------------------------------------------------------
    def _visit(self, inp: LedInput, pix: np.ndarray, cptr: np.ndarray, knot_e: np.ndarray, t0: float,
               t1: float) -> tuple[np.ndarray, np.ndarray]:
        """The listed pixels (the LEDs' first, CSR ``cptr``) over ``[t0, t1)``, released with the due queue."""
        leds = kp.LedCsr(cptr, inp.cled, inp.cw, inp.eptr, inp.et_us, inp.elev, inp.level0, inp.led_ids)
        knot_t = np.array([t0, t1], dtype=np.float64)
        parts, settled = self.pixels.run_interval(pix, knot_e, knot_t, leds, self._release.pending)
        self._live = pix[~settled]
        parts += self._release.due(t1)
        return self._release.release(parts, t1)

    def _listed(self, inp: LedInput, scene_lux: np.ndarray, scene_end: np.ndarray,
                t0_us: float) -> tuple[np.ndarray, np.ndarray]:
        """The pixels to visit: the LEDs' (with their CSR), then pending ones, then changed scene pixels."""
        n = self.cfg.width * self.cfg.height
        for a in (scene_lux, scene_end):
            if a.shape != (n,):
                raise EvlcError(f"scene illuminance must have shape ({n},) (row-major H*W), got {a.shape}")
        if self._first_scene is None:
            self._first_scene = np.array(scene_lux, dtype=np.float64)
            self._scene_ref = scene_end
        self._fold_pass_live(t0_us)
        mark = self._mark
        mark[inp.pix] = True
        extra = [self._live[~mark[self._live]]]
        mark[extra[0]] = True
        if scene_end is not scene_lux or scene_lux is not self._scene_ref:
            self._start_scene(mark, t0_us)
            m = self.pixels.select_changed(np.asarray(scene_lux, np.float64), np.asarray(scene_end, np.float64),
                                           mark, self._sel)
            extra.append(self._sel[:m].copy())
        self._scene_ref = scene_end
        mark[inp.pix] = False
        mark[extra[0]] = False
        return _with_extra(inp, np.concatenate(extra))

    def _start_scene(self, skip: np.ndarray, t0_us: float) -> None:
        """Untouched pixels (not ``skip``) start in steady state at the scene they saw first (once)."""
        if not self._scene_started:
            self.pixels.start_steady(self._first_scene, skip, t0_us)
            self._scene_started = True

    def _fold_pass_live(self, t_us: float = math.inf) -> None:
        """The scene pass's pixels with a crossing pending at its end join the live set (once ``t_us`` is there)."""
        if self._pass_live is not None and t_us >= self._pass_live[0]:
            self._live = np.union1d(self._live, self._pass_live[1])
            self._pass_live = None

    # -- keyframe intervals ----------------------------------------------------------------------------------
    def _leave_pass(self, t0_us: float) -> None:
        """Close the open keyframe interval before a full-image interval at ``t0_us`` (which must not be in it)."""
        p = self._pass
        if p is None:
            return
        if t0_us < p.t_us[-1]:
            raise EvlcError(f"process() at {t0_us:g} us is inside the open keyframe interval {p.t_us[0]:g}.."
                            f"{p.t_us[-1]:g} us: its sample intervals go through the ScenePairPass that "
                            "begin_scene_pair returned")
        p.close()
        self._pass = None

    def _scene_pass(self, t_us: np.ndarray, pix: np.ndarray, lux: np.ndarray, scene_lux0: np.ndarray,
                    use: np.ndarray, pat: np.ndarray, in_led: np.ndarray, free: np.ndarray) -> None:
        """The pixel-major pass of :meth:`begin_scene_pair` over the pixels ``pix[~in_led]`` and ``free``.

        Its events join the release queue; its pixels with a crossing pending at its end join the live set
        there.
        """
        m2 = self._mark2
        m2[pix] = True
        extra = free[~m2[free]]  # pending pixels whose scene is constant here
        m2[pix] = False
        m2[free] = True
        rows = np.flatnonzero(~in_led)
        act = pix[rows]
        pending0 = m2[act]
        m2[free] = False
        px = np.concatenate([act, extra])
        settled = np.zeros(len(px), np.bool_)
        na = len(act)
        parts = self.pixels.run_chunks(kp.PixelList(act, rows, pat[rows], True, pending0, settled[:na]),
                                       kp.Knots(t_us, lux, use), no_leds(na))
        if len(extra):
            # The constant pending pixels after them (the same order as one pass over both), on their own
            # knots: the interval's two ends at their constant scene.
            e = len(extra)
            ends = np.repeat(scene_lux0[extra, None].astype(np.float64), 2, axis=1)
            extra_px = kp.PixelList(extra, np.arange(e, dtype=np.int64), np.zeros(e, np.int64), True,
                                    np.ones(e, np.bool_), settled[na:])
            parts += self.pixels.run_serial(extra_px, kp.Knots(t_us[[0, -1]], ends, self.pixels.buffers.use_all),
                                            no_leds(e), 0, e)
        self._release.enqueue(parts)
        self._pass_live = (float(t_us[-1]), px[~settled])

    def _process_sample(self, pass_: ScenePairPass, inp: LedInput, j: int, t0: float,
                        t1: float) -> tuple[np.ndarray, np.ndarray]:
        """Sample interval ``j`` of the open pass: the LEDs' pixels, the pending ones (all LED pixels of the
        pair: the scene pass took the others), and the pair's LED pixels whose scene leaves their band."""
        self._fold_pass_live(t0)
        mark = self._mark
        mark[inp.pix] = True
        extra = self._live[~mark[self._live]]
        mark[extra] = True
        c = pass_.led_pixels[~mark[pass_.led_pixels]]
        e0, e1 = pass_.scene_at(c, j), pass_.scene_at(c, j + 1)
        lo, hi = self.pixels.band(c)
        changing = c[(e0 < lo) | (e0 > hi) | (e1 < lo) | (e1 > hi)]
        mark[inp.pix] = False
        mark[extra] = False
        pix, cptr = _with_extra(inp, np.concatenate([extra, changing]))
        knot_e = np.empty((len(pix), 2), dtype=np.float64)
        knot_e[:, 0] = pass_.scene_at(pix, j)
        knot_e[:, 1] = pass_.scene_at(pix, j + 1)
        return self._visit(inp, pix, cptr, knot_e, t0, t1)


class ScenePairPass:
    """An open keyframe interval of a :class:`SensorModel` (:meth:`SensorModel.begin_scene_pair` makes it).

    The sensor computed the interval's scene-only pixels when it opened; :meth:`process` synthesises its
    sample intervals one by one, visiting the LED pixels. It closes when the sensor opens the next keyframe
    interval or processes a full-image interval after its end; a closed pass raises.

    Attributes:
        t_us: (n + 1,) float64 sample times of the interval.
        led_pixels: (C,) int64 the interval's changing pixels that an LED lights (visited by :meth:`process`
            when their scene leaves their visit band).
        carried: (P,) int64 pixels without LEDs that had a crossing pending at the start: the sensor's pass
            computed them too, whatever their scene.
    """

    def __init__(self, sensor: SensorModel, t_us: np.ndarray, pix: np.ndarray, lux: np.ndarray,
                 scene_lux0: np.ndarray, in_led: np.ndarray, rows_of: np.ndarray, carried: np.ndarray) -> None:
        self.t_us = t_us
        self.led_pixels = pix[in_led]
        self.carried = carried
        self._sensor = sensor
        self._lux = lux
        self._scene0 = scene_lux0
        self._rows_of = rows_of  # the sensor's (H*W,) map, -1 outside this pass's LED pixels
        self._open = True
        rows_of[self.led_pixels] = np.flatnonzero(in_led)

    def process(self, inp: LedInput, t0_us: float, t1_us: float) -> tuple[np.ndarray, np.ndarray]:
        """Synthesise the sample interval ``[t0_us, t1_us)`` of this keyframe interval.

        Args:
            inp: the LEDs' contributions and edges in the interval.
            t0_us, t1_us: two consecutive sample times of the interval (intervals in time order).

        Returns:
            ``(events, source)`` as :meth:`SensorModel.process`: the LED pixels' events and the scene pass's
            that fall in the window.
        """
        if not self._open:
            raise EvlcError(f"the keyframe interval {self.t_us[0]:g}..{self.t_us[-1]:g} us is closed (the sensor "
                            "went on past it): process its sample intervals before the next begin_scene_pair")
        t0, t1 = float(t0_us), float(t1_us)
        t = self.t_us
        j = int(np.searchsorted(t, t0))
        if j >= len(t) - 1 or t[j] != t0 or t[j + 1] != t1:
            raise EvlcError(f"[{t0:g}, {t1:g}) us is not a sample interval of the open keyframe interval "
                            f"{int(t[0])}..{int(t[-1])} us")
        return self._sensor._process_sample(self, inp, j, t0, t1)

    def scene_at(self, pix: np.ndarray, j: int) -> np.ndarray:
        """(K,) float64 scene illuminance of ``pix`` at sample ``j`` (the LED pixels' samples, else the start)."""
        out = self._scene0[pix].astype(np.float64)
        r = self._rows_of[pix]
        has = r >= 0
        out[has] = self._lux[r[has], j]
        return out

    def close(self) -> None:
        """End the interval (the sensor calls it): later :meth:`process` calls raise."""
        if self._open:
            self._rows_of[self.led_pixels] = -1
            self._open = False


def _with_extra(inp: LedInput, extra_pix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The LEDs' pixels and per-pixel CSR offsets followed by ``extra_pix`` (pixels without LEDs)."""
    if len(extra_pix) == 0:
        return inp.pix, inp.cptr
    pix = np.concatenate([inp.pix, extra_pix])
    cptr = np.concatenate([inp.cptr, np.full(len(extra_pix), inp.cptr[-1], dtype=inp.cptr.dtype)])
    return pix, cptr
