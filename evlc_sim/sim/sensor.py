"""IMX636 event-sensor model: biases to pixel parameters, per-pixel state, windowed event synthesis.

The mapping from the IMX636 bias offsets to model parameters is not public; :class:`BiasMapping` is one
documented, parameterised guess that a sim-to-real fit can replace:

* contrast thresholds (log units): ``theta = theta_at_zero * exp(bias / code_scale)`` separately for
  ``bias_diff_on`` and ``bias_diff_off`` (a larger offset is a less sensitive pixel);
* high-pass filter cut-off: ``f_hpf = hpf_hz_at_zero * exp(bias_hpf / hpf_code_scale)``, applied as a leak
  of the detector's reference towards the photoreceptor with ``tau_hpf = 1 / (2 pi f_hpf)``. The defaults
  (0.1 Hz, 15 codes) give 0.74 / 5.5 / 300 Hz for the High / Medium / Low presets (bias_hpf 30 / 60 / 120),
  chosen so that, as the paper describes its presets, Low fires on LED edges (rise times of tens of us)
  but hardly on scene edges (transitions of milliseconds at walking speed: about 1/100 of Medium's rate on
  the moving objects scene), while Medium and High fire on both;
* refractory period: ``refractory_us_at_zero * exp(-bias_refr / refr_code_scale)``;
* fastest photoreceptor time constant (bias_fo): ``tau_min_us_at_zero * exp(-bias_fo / fo_code_scale)``.

The photoreceptor time constant depends on the pixel's current scene-referred illuminance ``E`` (lux for
a white Lambertian surface): ``tau = tau_at_ref_us * (E_ref / (E + E_dark)) ** tau_exponent`` clipped to
``[tau_min, tau_max]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..calibration import EVENT_HEIGHT, EVENT_WIDTH
from ..errors import EvlcError
from ..events import EVENT_DTYPE
from ..kernels import pixel as kp


@dataclass(frozen=True)
class Biases:
    """IMX636 bias offsets from the factory default (Metavision ``.bias`` values)."""

    bias_diff_on: int = 0
    bias_diff_off: int = 0
    bias_hpf: int = 0
    bias_fo: int = 0
    bias_refr: int = 0

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("bias_diff_on", -150, 200), ("bias_diff_off", -150, 200), ("bias_hpf", 0, 255),
            ("bias_fo", -150, 200), ("bias_refr", -50, 255),
        ):
            v = getattr(self, name)
            if not lo <= v <= hi:
                raise ValueError(f"{name} = {v} is outside the IMX636's allowed range {lo}..{hi}")


@dataclass(frozen=True)
class BiasMapping:
    """Parameters of the bias-to-model mapping (see the module docstring)."""

    theta_on_at_zero_log: float = 0.13
    theta_off_at_zero_log: float = 0.13
    diff_code_scale: float = 90.0
    hpf_hz_at_zero: float = 0.1
    hpf_code_scale: float = 15.0
    refractory_us_at_zero: float = 40.0
    refr_code_scale: float = 80.0
    tau_min_us_at_zero: float = 3.0
    fo_code_scale: float = 60.0


@dataclass(frozen=True)
class SensorConfig:
    """The event sensor.

    Attributes:
        width, height: resolution in pixels.
        biases: bias offsets (the sensitivity presets set diff_on, diff_off and hpf).
        mapping: bias-to-model mapping.
        threshold_mismatch_frac: per-pixel fixed-pattern spread of thresholds (fraction, 1 sigma).
        threshold_noise_frac: per-crossing temporal threshold noise (fraction, 1 sigma).
        tau_at_ref_us: photoreceptor time constant at ``e_ref_lux``.
        e_ref_lux: reference illuminance of ``tau_at_ref_us``.
        tau_exponent: how fast the time constant falls with illuminance (1 = tau proportional to 1/E).
        tau_max_us: slowest photoreceptor time constant.
        e_dark_lux: dark-current equivalent illuminance added to every pixel.
        latency_us: fixed pixel and readout latency added to every timestamp.
        latency_jitter_us: timestamp jitter (1 sigma).
        refractory_mode: "reset" (the detector restarts from the photoreceptor level when the period
            ends, as in the real pixel) or "esim" (crossings inside the period move the reference).
        scene_change_min_rel: smallest relative change of a pixel's scene illuminance that makes a new
            scene sample visit it (rendered scenes; 1e-3 is about 0.001 in log units).
        scene_band_frac: a pixel without LEDs is left alone while its scene stays inside a band of this
            fraction of its smallest possible threshold around its state (no crossing can happen there;
            when it is visited again its photoreceptor is taken to have followed the input). 0 visits a
            pixel on every change above ``scene_change_min_rel`` (slowest, exact); 0.9 (the default)
            visits mostly the pixels near an edge.
    """

    width: int = EVENT_WIDTH
    height: int = EVENT_HEIGHT
    biases: Biases = field(default_factory=Biases)
    mapping: BiasMapping = field(default_factory=BiasMapping)
    threshold_mismatch_frac: float = 0.03
    threshold_noise_frac: float = 0.02
    tau_at_ref_us: float = 40.0
    e_ref_lux: float = 1000.0
    tau_exponent: float = 0.5
    tau_max_us: float = 20000.0
    e_dark_lux: float = 0.05
    latency_us: float = 50.0
    latency_jitter_us: float = 1.0
    refractory_mode: Literal["reset", "esim"] = "reset"
    scene_change_min_rel: float = 1e-3
    scene_band_frac: float = 0.9

    @property
    def theta_on_log(self) -> float:
        """Nominal ON threshold in log units."""
        m = self.mapping
        return m.theta_on_at_zero_log * math.exp(self.biases.bias_diff_on / m.diff_code_scale)

    @property
    def theta_off_log(self) -> float:
        """Nominal OFF threshold in log units."""
        m = self.mapping
        return m.theta_off_at_zero_log * math.exp(self.biases.bias_diff_off / m.diff_code_scale)

    @property
    def hpf_hz(self) -> float:
        """High-pass cut-off in Hz."""
        m = self.mapping
        return m.hpf_hz_at_zero * math.exp(self.biases.bias_hpf / m.hpf_code_scale)

    @property
    def refractory_us(self) -> float:
        """Refractory period in microseconds."""
        m = self.mapping
        return m.refractory_us_at_zero * math.exp(-self.biases.bias_refr / m.refr_code_scale)

    @property
    def tau_min_us(self) -> float:
        """Fastest photoreceptor time constant in microseconds."""
        m = self.mapping
        return m.tau_min_us_at_zero * math.exp(-self.biases.bias_fo / m.fo_code_scale)

    def params(self) -> np.ndarray:
        """The kernel's parameter vector (:mod:`evlc_sim.kernels.pixel` indices)."""
        p = np.zeros(kp.N_PARAMS)
        p[kp.P_E_DARK] = self.e_dark_lux
        p[kp.P_TAU_REF] = self.tau_at_ref_us
        p[kp.P_E_REF] = self.e_ref_lux
        p[kp.P_TAU_EXP] = self.tau_exponent
        p[kp.P_TAU_MIN] = self.tau_min_us
        p[kp.P_TAU_MAX] = self.tau_max_us
        p[kp.P_K2] = 2 * math.pi * self.hpf_hz * 1e-6 if self.hpf_hz > 0 else 0.0
        p[kp.P_REFRACTORY] = self.refractory_us
        p[kp.P_SIGMA_THETA] = self.threshold_noise_frac
        p[kp.P_LATENCY] = self.latency_us
        p[kp.P_LATENCY_JITTER] = self.latency_jitter_us
        p[kp.P_MIN_THETA_FRAC] = max(0.2, 1.0 - 6.0 * self.threshold_noise_frac)
        p[kp.P_REFR_MODE] = kp.REFR_RESET if self.refractory_mode == "reset" else kp.REFR_ESIM
        p[kp.P_BAND_FRAC] = self.scene_band_frac
        p[kp.P_REL_EPS] = self.scene_change_min_rel
        p[kp.P_LN_E_REF] = math.log(self.e_ref_lux)
        return p

    def summary(self) -> dict[str, float]:
        """Derived model parameters, for reports and ``sequence.yaml``."""
        return {
            "theta_on_log": self.theta_on_log, "theta_off_log": self.theta_off_log, "hpf_hz": self.hpf_hz,
            "refractory_us": self.refractory_us, "tau_min_us": self.tau_min_us,
        }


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


#: Chunks of a parallel pixel pass (a keyframe interval's scene pass, a window's LED pixels): a constant,
#: so that the events do not depend on the number of threads.
_PASS_CHUNKS = 16

#: A window runs its pixels in parallel chunks when it has at least this much work, counted as pixels x
#: (1 + LED edges per LED): a static window of 10 ms with four LEDs' footprints has about 40 000 and runs
#: 1.2-1.4x faster on 2 threads (static-high, ``python -m evaluate.bench``); the short sample intervals of a moving scene (a few edges each) stay in
#: one call, where waking the workers beside the renderer's and frame camera's threads would cost more.
_PARALLEL_MIN_WORK = 20_000


class SensorModel:
    """Stateful per-pixel sensor: feed it intervals in time order, get time-sorted events.

    The state (photoreceptor, reference, last event, counters) persists across calls, so synthesising a
    sequence in windows gives the same events as one call over the whole sequence. LED events and scene
    events (rendered samples, ESIM-style) share this one per-pixel state and come out as one stream.

    Two ways to feed a rendered scene: full images at both ends of every :meth:`process` interval, or one
    keyframe interval at a time (:meth:`begin_scene_pair` with the changing pixels at their samples, then
    :meth:`process` without images for each of its sample intervals): the pixels no LED lights are then
    computed pixel by pixel over the whole interval, in parallel chunks, with the same events. A window
    with much work (many LED pixels over many edges) runs them in parallel chunks too; pixels are
    independent and the chunks fixed, so the events never depend on the number of threads.

    Args:
        cfg: sensor configuration.
        rng: generator for the fixed-pattern threshold mismatch and the key of per-event draws.
    """

    def __init__(self, cfg: SensorConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        n = cfg.width * cfg.height
        mis = cfg.threshold_mismatch_frac
        # theta * clip(1 + mis * g, 0.3), computed in place (the same operations in the same order).
        self.th_on_px, self.th_off_px = (_mismatch(rng.standard_normal(n), mis, th)
                                         for th in (cfg.theta_on_log, cfg.theta_off_log))
        self.key = np.uint64(int(rng.integers(0, 2**63 - 1)))
        self.params = cfg.params()
        self.st_t = np.full(n, np.nan)
        self.st_v = np.zeros(n)
        self.st_r = np.zeros(n)
        self.st_L = np.zeros(n)
        self.st_k1 = np.zeros(n)
        self.st_last = np.full(n, -1e300)
        self.st_n = np.zeros(n, dtype=np.int64)
        self.st_thon = np.zeros(n)
        self.st_thoff = np.zeros(n)
        self.st_blo = np.full(n, np.inf)  # visit bands of the scene illuminance (lux)
        self.st_bhi = np.full(n, -np.inf)
        self._seen: np.ndarray | None = None  # the first scene (untouched pixels start there)
        self._scene_ref: np.ndarray | None = None  # the scene array of the previous call (identity)
        self._scene_started = False
        self._mark = np.zeros(n, dtype=np.bool_)
        self._sel = np.empty(n, dtype=np.int64)
        self._live = np.zeros(0, dtype=np.int64)  # pixels with a crossing still pending
        empty = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.uint8), np.zeros(0, np.int32))
        self._pending = empty  # (t, pix, p, src) stamped at or after the last window end
        self._cap = 1 << 16
        self._chunk_cap = 4096  # least events per parallel chunk before it goes on alone
        self._parallel_min_work = _PARALLEL_MIN_WORK
        self._false = np.zeros(0, np.bool_)
        self._zi = np.zeros(0, np.int64)
        self._ar = np.zeros(0, np.int64)
        self._use_all = np.ones((1, 2), np.bool_)
        # Keyframe-interval (pair) mode: events of the scene pass not yet released, the pass's pixels with
        # a crossing pending at its end (joining the live set then), and the changing LED pixels.
        self._queue = empty
        self._pass_live: tuple[float, np.ndarray] | None = None
        self._pair_cand = np.zeros(0, np.int64)
        self._pair: tuple | None = None  # (t_us, rows_of, lux, scene_lux0) of the open keyframe interval
        self._rows_of = np.full(n, -1, dtype=np.int64)  # row in the pair's lux of its LED pixels
        self._mark2 = np.zeros(n, dtype=np.bool_)
        self._buf: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._pend_bufs: list = [None, None]
        self._pend_flip = 0

    def process(
        self, inp: LedInput, scene_lux: np.ndarray | None, t0_us: float, t1_us: float,
        scene_lux_end: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Synthesise the interval ``[t0_us, t1_us)``.

        Args:
            inp: the LEDs' contributions and edges in the interval.
            scene_lux: (H*W,) float64 scene-referred illuminance of every pixel (row-major) at ``t0_us``; None
                inside a keyframe interval opened by :meth:`begin_scene_pair` whose sample interval this
                is (the scene then comes from the pair).
            t0_us, t1_us: the interval in microseconds; intervals must follow each other without gaps.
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
            pix, cptr, cled, cw, knot_e = self._listed_in_pair(inp, float(t0_us), float(t1_us))
        else:
            scene_end = scene_lux if scene_lux_end is None else scene_lux_end
            pix, cptr, cled, cw = self._listed(inp, scene_lux, scene_end, float(t0_us))
            knot_e = np.empty((len(pix), 2), dtype=np.float64)
            knot_e[:, 0] = scene_lux[pix]
            knot_e[:, 1] = knot_e[:, 0] if scene_lux_end is None else scene_end[pix]
        knot_t = np.array([t0_us, t1_us], dtype=np.float64)
        settled = np.zeros(len(pix), dtype=np.bool_)
        k = len(pix)
        leds = (cptr, cled, cw, inp.eptr, inp.et_us, inp.elev, inp.level0, inp.led_ids)
        if k * (1 + len(inp.et_us) / max(1, len(inp.led_ids))) >= self._parallel_min_work:
            # Parallel chunks in pixel order after the pending events: the same sequence as one call.
            parts = [self._pending] + self._run_chunks(
                pix, knot_e, self._arange(k), knot_t, self._use_all, self._zeros_i64(k), leds, False,
                self._no_pending(k), settled)
        else:
            parts = self._run_with_pending(pix, knot_e, knot_t, leds, settled)
        self._live = pix[~settled]
        if len(self._queue[0]):
            # The scene pass's events are kept sorted by stamp: those due are a prefix (views, no copy).
            q = self._queue
            n_due = int(np.searchsorted(q[0], int(math.ceil(t1_us)), side="left"))
            if n_due:
                parts.append(tuple(a[:n_due] for a in q))
                self._queue = tuple(a[n_due:] for a in q)
        if len(parts) == 1:  # the kernel's buffers alone (pending events first): sorted where they are
            t, pxl, pol, src = parts[0]
        else:
            t, pxl, pol, src = (np.concatenate([q[f] for q in parts]) for f in range(4))
        n = len(t)
        ev = np.empty(n, dtype=EVENT_DTYPE)
        src_out = np.empty(n, dtype=np.int32)
        pend = self._pending_buffers(n)
        cut = kp.emit_sorted(t, pxl, pol, src, int(math.ceil(t1_us)), self.cfg.width, ev, src_out, *pend)
        self._pending = tuple(a[: n - cut] for a in pend)
        return ev[:cut], src_out[:cut]

    def _run_with_pending(self, pix: np.ndarray, knot_e: np.ndarray, knot_t: np.ndarray, leds: tuple,
                          settled: np.ndarray) -> list:
        """One kernel call over ``pix`` (one interval) writing after the pending events in the shared buffers.

        The pending events go first into the kernel's buffers, which are then sorted in place: no copies
        unless the window overflows them (then the filled parts are set aside and the buffers reused).

        Returns:
            The event parts, in order: those set aside, then views of the buffers holding the last ones.
        """
        n0 = len(self._pending[0])
        while self._cap < 2 * n0:
            self._cap *= 4
        bufs = self._buffers()
        for b, q in zip(bufs, self._pending):
            b[:n0] = q
        start = 0
        parts = []
        k = len(pix)
        while True:
            n_out, start = kp.pixel_window_kernel(
                pix, knot_e, self._arange(k), knot_t, self._use_all, self._zeros_i64(k), *leds,
                *self._kernel_state(), start, False, self._no_pending(k), *bufs, n0, settled,
            )
            if start >= k:
                return parts + [tuple(b[:n_out] for b in bufs)]
            if n_out == n0:  # one pixel alone needs more room than the buffer has
                self._cap *= 4
                old = bufs
                bufs = self._buffers()
                for b, q in zip(bufs, old):
                    b[:n0] = q[:n0]
            else:
                parts.append(tuple(b[:n_out].copy() for b in bufs))
                n0 = 0

    def _run_chunks(self, px: np.ndarray, knots: np.ndarray, krow: np.ndarray, knot_t: np.ndarray,
                    use: np.ndarray, pats: np.ndarray, leds: tuple, band_skip: bool, pending0: np.ndarray,
                    settled: np.ndarray) -> list:
        """The pixel kernel over ``px`` in :data:`_PASS_CHUNKS` fixed chunks, in parallel.

        Args:
            px, knots, krow, knot_t, use, pats: the kernel's pixels and knots (see
                :func:`evlc_sim.kernels.pixel.pixel_window_kernel`).
            leds: ``(cptr, cled, cw, eptr, et, elev, level0, led_ids)``, the LEDs' CSR and edges.
            band_skip, pending0: the kernel's visit-band skipping and pending flags.
            settled: (K,) bool output, as the kernel's.

        Returns:
            The events as ``(t, pix, p, src)`` parts, in pixel order (the order of one call over ``px``).
        """
        n_chunks = _PASS_CHUNKS
        bounds = np.linspace(0, len(px), n_chunks + 1).astype(np.int64)
        cap_per = max(self._chunk_cap, 2 * int(np.diff(bounds).max(initial=0)))
        out = (np.empty(n_chunks * cap_per, np.int64), np.empty(n_chunks * cap_per, np.int64),
               np.empty(n_chunks * cap_per, np.uint8), np.empty(n_chunks * cap_per, np.int32))
        n_out_c = np.zeros(n_chunks, np.int64)
        next_c = np.zeros(n_chunks, np.int64)
        state = self._kernel_state()
        kp.pixel_window_chunks(bounds, px, knots, krow, knot_t, use, pats, *leds, *state, band_skip, pending0,
                               *out, cap_per, settled, n_out_c, next_c)
        parts = []
        for c in range(n_chunks):
            o = c * cap_per
            parts.append(tuple(a[o:o + n_out_c[c]] for a in out))
            # A chunk whose slice filled goes on alone with the shared buffers.
            parts += self._run_serial(px, knots, krow, knot_t, use, pats, leds, band_skip, pending0, settled,
                                      int(next_c[c]), int(bounds[c + 1]))
        return parts

    def _run_serial(self, px: np.ndarray, knots: np.ndarray, krow: np.ndarray, knot_t: np.ndarray,
                    use: np.ndarray, pats: np.ndarray, leds: tuple, band_skip: bool, pending0: np.ndarray,
                    settled: np.ndarray, start: int, end: int) -> list:
        """The pixel kernel over ``px[start:end]`` in this thread (arguments as :meth:`_run_chunks`).

        Returns:
            The events as ``(t, pix, p, src)`` parts (copies), in pixel order.
        """
        parts = []
        state = self._kernel_state()
        cptr = leds[0]
        while start < end:
            out_t, out_pix, out_p, out_src = self._buffers()
            sl = slice(start, end)
            n_out, nxt = kp.pixel_window_kernel(
                px[sl], knots, krow[sl], knot_t, use, pats[sl], cptr[start:end + 1], *leds[1:], *state,
                0, band_skip, pending0[sl], out_t, out_pix, out_p, out_src, 0, settled[sl])
            parts.append((out_t[:n_out].copy(), out_pix[:n_out].copy(), out_p[:n_out].copy(),
                          out_src[:n_out].copy()))
            if nxt == 0 and n_out == 0:  # one pixel alone needs more room than the buffer has
                self._cap *= 4
            start += nxt
        return parts

    def _pending_buffers(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Two alternating sets of pending-event arrays of at least ``n`` entries (the set written now must
        not be the one that holds the pending events read in this call)."""
        self._pend_flip ^= 1
        cur = self._pend_bufs[self._pend_flip]
        if cur is None or len(cur[0]) < n:
            m = max(n, 1024)
            cur = (np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m, np.uint8), np.empty(m, np.int32))
            self._pend_bufs[self._pend_flip] = cur
        return cur

    def _listed(self, inp: LedInput, scene_lux: np.ndarray, scene_end: np.ndarray, t0_us: float):
        """The pixels to visit: the LEDs' (with their CSR), then pending ones, then changed scene pixels."""
        n = self.cfg.width * self.cfg.height
        for a in (scene_lux, scene_end):
            if a.shape != (n,):
                raise EvlcError(f"scene illuminance must have shape ({n},) (row-major H*W), got {a.shape}")
        if self._seen is None:
            self._seen = np.array(scene_lux, dtype=np.float64)
            self._scene_ref = scene_end
        self._fold_pass_live(t0_us)
        mark = self._mark
        mark[inp.pix] = True
        extra = [self._live[~mark[self._live]]]
        mark[extra[0]] = True
        if scene_end is not scene_lux or scene_lux is not self._scene_ref:
            self._start_scene(mark, t0_us)
            m = kp.select_scene_pixels(np.asarray(scene_lux, np.float64), np.asarray(scene_end, np.float64),
                                       self.st_blo, self.st_bhi, mark, self._sel)
            extra.append(self._sel[:m].copy())
        self._scene_ref = scene_end
        mark[inp.pix] = False
        mark[extra[0]] = False
        return self._with_extra(inp, np.concatenate(extra))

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

    def _listed_in_pair(self, inp: LedInput, t0_us: float, t1_us: float):
        """Pixels to visit in a sample interval of the open pair and their scene at its ends.

        The LEDs' pixels, the pending ones (all LED pixels of the pair: the scene pass took the others), and
        the LED pixels of the pair whose scene leaves their visit band.
        """
        pr = self._pair
        if pr is None:
            raise EvlcError("process() without scene images needs an open keyframe interval (begin_scene_pair)")
        t_us, _, _, _ = pr
        j = int(np.searchsorted(t_us, t0_us))
        if j >= len(t_us) - 1 or t_us[j] != t0_us or t_us[j + 1] != t1_us:
            raise EvlcError(f"[{t0_us:g}, {t1_us:g}) us is not a sample interval of the open keyframe interval "
                            f"{int(t_us[0])}..{int(t_us[-1])} us")
        self._fold_pass_live(t0_us)
        mark = self._mark
        mark[inp.pix] = True
        extra = self._live[~mark[self._live]]
        mark[extra] = True
        c = self._pair_cand[~mark[self._pair_cand]]
        e0, e1 = self._pair_scene(c, j), self._pair_scene(c, j + 1)
        lo, hi = self.st_blo[c], self.st_bhi[c]
        changing = c[(e0 < lo) | (e0 > hi) | (e1 < lo) | (e1 > hi)]
        mark[inp.pix] = False
        mark[extra] = False
        pix, cptr, cled, cw = self._with_extra(inp, np.concatenate([extra, changing]))
        knot_e = np.empty((len(pix), 2), dtype=np.float64)
        knot_e[:, 0] = self._pair_scene(pix, j)
        knot_e[:, 1] = self._pair_scene(pix, j + 1)
        return pix, cptr, cled, cw, knot_e

    @staticmethod
    def _with_extra(inp: LedInput, extra_pix: np.ndarray):
        """The LEDs' pixels and CSR followed by ``extra_pix`` (pixels without LEDs)."""
        if len(extra_pix) == 0:
            return inp.pix, inp.cptr, inp.cled, inp.cw
        pix = np.concatenate([inp.pix, extra_pix])
        cptr = np.concatenate([inp.cptr, np.full(len(extra_pix), inp.cptr[-1], dtype=inp.cptr.dtype)])
        return pix, cptr, inp.cled, inp.cw

    def _start_scene(self, skip: np.ndarray, t0_us: float) -> None:
        """Untouched pixels (not ``skip``) start in steady state at the scene they saw first (once)."""
        if not self._scene_started:
            kp.init_steady_state(self._seen, skip, self.st_t, self.st_v, self.st_r, self.st_L, self.st_k1,
                                 self.st_thon, self.st_thoff, self.st_blo, self.st_bhi, self.th_on_px,
                                 self.th_off_px, self.params, self.key, t0_us)
            self._scene_started = True

    def _kernel_state(self) -> tuple:
        """The per-pixel state, thresholds, parameters and key, in the pixel kernel's argument order."""
        return (self.st_t, self.st_v, self.st_r, self.st_L, self.st_k1, self.st_last, self.st_n, self.st_thon,
                self.st_thoff, self.st_blo, self.st_bhi, self.th_on_px, self.th_off_px, self.params, self.key)

    def _pair_scene(self, pix: np.ndarray, j: int) -> np.ndarray:
        """Scene illuminance of LED pixels of the open pair at its sample ``j``."""
        _, rows_of, lux, scene0 = self._pair
        out = scene0[pix].astype(np.float64)
        r = rows_of[pix]
        has = r >= 0
        out[has] = lux[r[has], j]
        return out

    def begin_scene_pair(self, t_us: np.ndarray, pix: np.ndarray, lux: np.ndarray, led_pix: np.ndarray,
                         scene_lux0: np.ndarray, use: np.ndarray | None = None,
                         pat: np.ndarray | None = None) -> None:
        """Compute the scene-only pixels of one keyframe interval at once, pixel by pixel over its samples.

        Call it at the interval's start, before the :meth:`process` calls of its sample intervals, which
        pass ``None`` for the scene (it comes from the pair; ``scene_lux0`` must stay unchanged until the
        next pair). The pass covers the changing pixels that no LED
        lights during the interval and the pixels with a crossing pending and no LED; its events are
        released, merged in time order, by the :meth:`process` calls whose windows they fall in. The LED
        pixels (``led_pix``) stay with :meth:`process`, which visits only those of them that change. The
        events are those of calling :meth:`process` on every sample interval with the full images (the
        same crossings, in the same per-pixel state), without visiting the other pixels at every sample.

        Args:
            t_us: (n + 1,) sample times of the interval (the start, ..., the keyframe).
            pix: (K,) int64 pixels that may change in it (:class:`evlc_sim.scene.sampling.ScenePair`).
            lux: (K, n + 1) float64 their scene illuminance at the sample times.
            led_pix: (L,) int64 every pixel an LED lights in any of the interval's sample intervals.
            scene_lux0: (H*W,) float64 the scene at ``t_us[0]``.
            use, pat: the pixels' sample patterns (:class:`evlc_sim.scene.sampling.ScenePair`; default: every
                pixel uses every sample). The LED pixels take every column of ``lux``.
        """
        if use is None or pat is None:
            use, pat = np.ones((1, len(t_us)), np.bool_), np.zeros(len(pix), np.int64)
        n = self.cfg.width * self.cfg.height
        if scene_lux0.shape != (n,):
            raise EvlcError(f"scene illuminance must have shape ({n},) (row-major H*W), got {scene_lux0.shape}")
        self._fold_pass_live()
        mark, m2 = self._mark, self._mark2
        mark[led_pix] = True
        if not self._scene_started:
            if self._seen is None:
                self._seen = np.array(scene_lux0, dtype=np.float64)
            mark[self._live] = True
            self._start_scene(mark, float(t_us[0]))
            mark[self._live] = False
            mark[led_pix] = True
        in_led = mark[pix]
        if self._pair is not None:
            self._rows_of[self._pair_cand] = -1
        self._pair_cand = pix[in_led]
        self._rows_of[self._pair_cand] = np.flatnonzero(in_led)
        self._pair = (np.asarray(t_us, np.float64), self._rows_of, lux, scene_lux0)
        rows = np.flatnonzero(~in_led)
        live = self._live
        live_led = mark[live]
        free = live[~live_led]  # pending pixels without LEDs: the pass takes them
        self._live = live[live_led]
        mark[led_pix] = False
        m2[pix] = True
        extra = free[~m2[free]]  # ... and those of them whose scene is constant here
        m2[pix] = False
        m2[free] = True
        act = pix[rows]
        pending0 = m2[act]
        m2[free] = False
        px = np.concatenate([act, extra])
        settled = np.zeros(len(px), np.bool_)
        knot_t = np.asarray(t_us, np.float64)
        parts = [self._queue] + self._run_chunks(act, lux, rows, knot_t, use, pat[rows], _no_leds(len(act)), True,
                                                 pending0, settled[:len(act)])
        if len(extra):
            # The constant pending pixels after them (the same order as one pass over both), on their own
            # knots: the interval's two ends at their constant scene.
            e = len(extra)
            ends = np.repeat(scene_lux0[extra, None].astype(np.float64), 2, axis=1)
            parts += self._run_serial(extra, ends, np.arange(e, dtype=np.int64), knot_t[[0, -1]], self._use_all,
                                      np.zeros(e, np.int64), _no_leds(e), True, np.ones(e, np.bool_),
                                      settled[len(act):], 0, e)
        q = tuple(np.concatenate([q[f] for q in parts]) for f in range(4))
        order = np.argsort(q[0], kind="stable")  # by stamp (process() releases prefixes)
        self._queue = tuple(a[order] for a in q)
        self._pass_live = (float(t_us[-1]), px[~settled])

    def quiet_pixels(self, pix: np.ndarray, lo_lux: np.ndarray, hi_lux: np.ndarray) -> np.ndarray:
        """(K,) bool: pixels that cannot fire while their scene stays within ``[lo_lux, hi_lux]``.

        Those settled inside their visit band (no crossing pending, the range within the band): a scene
        pass skips them at every sample, so their samples need not be made.
        """
        ok = (self.st_blo[pix] <= lo_lux) & (hi_lux <= self.st_bhi[pix])
        mark = self._mark2
        pending = [self._live] + ([self._pass_live[1]] if self._pass_live is not None else [])
        for p in pending:
            mark[p] = True
        ok &= ~mark[pix]
        for p in pending:
            mark[p] = False
        return ok

    def _fold_pass_live(self, t_us: float = math.inf) -> None:
        """The scene pass's pixels with a crossing pending at its end join the live set (once ``t_us`` is there)."""
        if self._pass_live is not None and t_us >= self._pass_live[0]:
            self._live = np.union1d(self._live, self._pass_live[1])
            self._pass_live = None

    def _arange(self, n: int) -> np.ndarray:
        """(n,) int64 0..n-1 (each pixel's own row of the knot matrix)."""
        if len(self._ar) < n:
            self._ar = np.arange(max(n, 2 * len(self._ar)), dtype=np.int64)
        return self._ar[:n]

    def _zeros_i64(self, n: int) -> np.ndarray:
        """(n,) int64 zeros (every pixel on the one knot pattern of a single interval)."""
        if len(self._zi) < n:
            self._zi = np.zeros(max(n, 2 * len(self._zi)), np.int64)
        return self._zi[:n]

    def _no_pending(self, n: int) -> np.ndarray:
        """(n,) False: no crossing known to be pending (the kernel's ``pending0`` without band skipping)."""
        if len(self._false) < n:
            self._false = np.zeros(max(n, 2 * len(self._false)), np.bool_)
        return self._false[:n]

    def _buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The kernel's output buffers (kept between calls, reallocated only when ``_cap`` grows)."""
        if self._buf is None or len(self._buf[0]) != self._cap:
            self._buf = (np.empty(self._cap, np.int64), np.empty(self._cap, np.int64),
                         np.empty(self._cap, np.uint8), np.empty(self._cap, np.int32))
        return self._buf

    def flush(self) -> tuple[np.ndarray, np.ndarray]:
        """Events stamped after the last window end (call once at the end of a sequence), time-sorted."""
        t, pix, p, src = (np.concatenate([a, b]) for a, b in zip(self._pending, self._queue))
        self._pending = self._queue = (t[:0], pix[:0], p[:0], src[:0])
        ev = np.empty(len(t), dtype=EVENT_DTYPE)
        src_out = np.empty(len(t), dtype=np.int32)
        kp.emit_sorted(t, pix, p, src, int(t.max()) + 1 if len(t) else 0, self.cfg.width, ev, src_out,
                       *(a[:0] for a in (t, pix, p, src)))
        return ev, src_out


def _no_leds(k: int) -> tuple:
    """The kernel's LED arguments (CSR and edges) for ``k`` pixels no LED lights."""
    return (np.zeros(k + 1, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(1, np.int64), np.zeros(0),
            np.zeros(0, np.uint8), np.zeros(0, np.uint8), np.zeros(0, np.int32))


def _mismatch(g: np.ndarray, mis: float, theta: float) -> np.ndarray:
    """``theta * clip(1 + mis * g, 0.3, None)`` in the memory of ``g``."""
    g *= mis
    g += 1
    np.clip(g, 0.3, None, out=g)
    g *= theta
    return g


def check_sensor_config(cfg: SensorConfig) -> None:
    """Raise EvlcError for physically meaningless settings."""
    if cfg.width <= 0 or cfg.height <= 0:
        raise EvlcError(f"sensor resolution must be positive, got {cfg.width}x{cfg.height}")
    if cfg.latency_us < 0 or cfg.latency_jitter_us < 0:
        raise EvlcError("sensor.latency_us and sensor.latency_jitter_us must be >= 0")
    if not 0.0 <= cfg.scene_band_frac < 1.0:
        raise EvlcError(f"sensor.scene_band_frac must be in [0, 1), got {cfg.scene_band_frac}")
    if cfg.scene_change_min_rel < 0:
        raise EvlcError(f"sensor.scene_change_min_rel must be >= 0, got {cfg.scene_change_min_rel}")
