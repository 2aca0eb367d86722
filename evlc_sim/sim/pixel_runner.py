"""The sensor's per-pixel state and the runs of the pixel kernel over lists of its pixels.

A run visits a list of pixels over one interval (a window's LED pixels, the changing and pending ones) or
over the samples of a keyframe interval (the scene pass), in one call that writes after the pending events
or in fixed parallel chunks. Pixels are independent and the chunks fixed, so the events never depend on
the number of threads; a run whose buffers fill goes on with larger ones, with the same events.
"""

from __future__ import annotations

import numba
import numpy as np

from ..kernels import pixel as kp
from ..kernels.emit import EventBuffers, empty_event_buffers
from .sensor_config import SensorConfig

#: Chunks of a parallel pixel pass (a keyframe interval's scene pass, a window's LED pixels): a constant,
#: so that the events do not depend on the number of threads.
PASS_CHUNKS = 16

#: A window runs its pixels in parallel chunks when it has at least this much work, counted as pixels x
#: (1 + LED edges per LED): a static window of 10 ms with four LEDs' footprints has about 40 000 and runs
#: 1.2-1.4x faster on 2 threads (static-high, ``python -m evaluate.bench``); the short sample intervals of a
#: moving scene (a few edges each) stay in one call, where waking the workers beside the renderer's and frame
#: camera's threads would cost more. With numba on one thread every window is one call (the chunks' buffer
#: slices, copies and overflow reruns cost about a tenth of a one-core LED step).
PARALLEL_MIN_WORK = 20_000


def no_leds(k: int) -> kp.LedCsr:
    """The kernel's LED input for ``k`` listed pixels no LED lights."""
    return kp.LedCsr(np.zeros(k + 1, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(1, np.int64),
                     np.zeros(0), np.zeros(0, np.uint8), np.zeros(0, np.uint8), np.zeros(0, np.int32))


class KernelBuffers:
    """Arrays the pixel kernel's calls reuse: the shared output buffers and constant per-pixel inputs.

    Attributes:
        capacity: events the shared output buffers hold; grown 4x when one pixel alone needs more (set it
            small to exercise the overflow paths: the events stay the same).
        use_all: (1, 2) bool, the one knot pattern of a single interval.
    """

    def __init__(self) -> None:
        self.capacity = 1 << 16
        self.use_all = np.ones((1, 2), np.bool_)
        self._out: EventBuffers | None = None
        self._arange = np.zeros(0, np.int64)
        self._zeros = np.zeros(0, np.int64)
        self._false = np.zeros(0, np.bool_)

    def events(self) -> EventBuffers:
        """The shared output buffers (kept between calls, reallocated only when ``capacity`` changes)."""
        if self._out is None or len(self._out.t) != self.capacity:
            self._out = empty_event_buffers(self.capacity)
        return self._out

    def arange(self, n: int) -> np.ndarray:
        """(n,) int64 0..n-1 (each pixel's own row of the knot matrix)."""
        if len(self._arange) < n:
            self._arange = np.arange(max(n, 2 * len(self._arange)), dtype=np.int64)
        return self._arange[:n]

    def zeros(self, n: int) -> np.ndarray:
        """(n,) int64 zeros (every pixel on the one knot pattern of a single interval)."""
        if len(self._zeros) < n:
            self._zeros = np.zeros(max(n, 2 * len(self._zeros)), np.int64)
        return self._zeros[:n]

    def no_pending(self, n: int) -> np.ndarray:
        """(n,) False: no crossing known to be pending (the kernel's ``pending0`` without band skipping)."""
        if len(self._false) < n:
            self._false = np.zeros(max(n, 2 * len(self._false)), np.bool_)
        return self._false[:n]


class PixelRunner:
    """The per-pixel state of one sensor and the pixel kernel's runs over it.

    Args:
        cfg: sensor configuration.
        rng: generator of the fixed-pattern threshold mismatch (ON, then OFF) and of the key of per-event
            draws.

    Attributes:
        model: the state, counters, parameters and key the kernels take (:class:`evlc_sim.kernels.pixel.PixelModel`).
        buffers: the reused arrays (:class:`KernelBuffers`).
        chunk_events: least events per parallel chunk's buffer slice (a chunk whose slice fills goes on alone
            with the shared buffers).
        parallel_min_work: least work (pixels x (1 + LED edges per LED)) of an interval run in parallel
            chunks when numba has more than one thread (:data:`PARALLEL_MIN_WORK`; ``math.inf``: never, 0:
            always; the events stay the same).
    """

    def __init__(self, cfg: SensorConfig, rng: np.random.Generator) -> None:
        n = cfg.width * cfg.height
        state = np.zeros((kp.N_STATE, n))
        for row, theta in ((kp.S_ON_PX, cfg.theta_on_log), (kp.S_OFF_PX, cfg.theta_off_log)):
            rng.standard_normal(out=state[row])
            _mismatch(state[row], cfg.threshold_mismatch_frac, theta)
        key = np.uint64(int(rng.integers(0, 2**63 - 1)))
        state[kp.S_T] = np.nan
        state[kp.S_LAST] = -1e300
        state[kp.S_LO] = np.inf  # the empty visit band: visit on any change
        state[kp.S_HI] = -np.inf
        self.model = kp.PixelModel(state, np.zeros(n, np.int64), cfg.params(), key)
        self.buffers = KernelBuffers()
        self.chunk_events = 4096
        self.parallel_min_work: float = PARALLEL_MIN_WORK

    def band(self, pix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K,) float64 low and high ends (lux) of the visit bands of ``pix``."""
        return self.model.state[kp.S_LO, pix], self.model.state[kp.S_HI, pix]

    def start_steady(self, scene_lux: np.ndarray, skip: np.ndarray, t0_us: float) -> None:
        """Untouched pixels (not ``skip``) start in steady state at ``scene_lux`` at ``t0_us``."""
        kp.init_steady_state(self.model, scene_lux, skip, t0_us)

    def select_changed(self, e0: np.ndarray, e1: np.ndarray, listed: np.ndarray, out: np.ndarray) -> int:
        """Pixels not ``listed`` whose scene leaves their visit band, into ``out`` (see
        :func:`evlc_sim.kernels.pixel.select_scene_pixels`); returns their number."""
        return kp.select_scene_pixels(e0, e1, self.model.state, listed, out)

    def run_interval(self, pix: np.ndarray, knot_e: np.ndarray, knot_t: np.ndarray, leds: kp.LedCsr,
                     pending: EventBuffers) -> tuple[list[EventBuffers], np.ndarray]:
        """Every interval of ``pix`` computed over one interval (no band skipping), after the pending events.

        Args:
            pix: (K,) int64 pixels; knot_e: (K, 2) float64 their scene at the interval ends; knot_t: (2,).
            leds: their LEDs (:class:`evlc_sim.kernels.pixel.LedCsr`).
            pending: events to come first (the last window's pending ones).

        Returns:
            ``(parts, settled)``: the events as parts in order (the pending ones, then pixel order) and (K,)
            bool, no crossing pending at the interval end.
        """
        k = len(pix)
        b = self.buffers
        settled = np.zeros(k, dtype=np.bool_)
        px = kp.PixelList(pix, b.arange(k), b.zeros(k), False, b.no_pending(k), settled)
        knots = kp.Knots(knot_t, knot_e, b.use_all)
        if (k * (1 + len(leds.et) / max(1, len(leds.source))) >= self.parallel_min_work
                and numba.get_num_threads() > 1):
            # Parallel chunks in pixel order after the pending events: the same sequence as one call.
            return [pending] + self.run_chunks(px, knots, leds), settled
        return self._run_after(px, knots, leds, pending), settled

    def run_chunks(self, px: kp.PixelList, knots: kp.Knots, leds: kp.LedCsr) -> list[EventBuffers]:
        """The pixel kernel over ``px`` in :data:`PASS_CHUNKS` fixed chunks, in parallel.

        Returns:
            The events as parts, in pixel order (the order of one call over ``px``).
        """
        bounds = np.linspace(0, len(px.pix), PASS_CHUNKS + 1).astype(np.int64)
        cap = max(self.chunk_events, 2 * int(np.diff(bounds).max(initial=0)))
        out = empty_event_buffers(PASS_CHUNKS * cap)
        n_out, nxt = kp.pixel_window_chunks(bounds, px, knots, leds, self.model, out)
        parts = []
        for c in range(PASS_CHUNKS):
            o = c * cap
            parts.append(EventBuffers(*(a[o:o + n_out[c]] for a in out)))
            # A chunk whose slice filled goes on alone with the shared buffers.
            parts += self.run_serial(px, knots, leds, int(nxt[c]), int(bounds[c + 1]))
        return parts

    def run_serial(self, px: kp.PixelList, knots: kp.Knots, leds: kp.LedCsr, start: int,
                   end: int) -> list[EventBuffers]:
        """The pixel kernel over the listed pixels ``start .. end`` in this thread.

        Returns:
            The events as parts (copies), in pixel order.
        """
        parts = []
        while start < end:
            out = self.buffers.events()
            n_out, nxt = kp.pixel_window_kernel(px, knots, leds, self.model, start, end, out, 0)
            parts.append(EventBuffers(*(a[:n_out].copy() for a in out)))
            if nxt == start and n_out == 0:  # one pixel alone needs more room than the buffer has
                self.buffers.capacity *= 4
            start = nxt
        return parts

    def _run_after(self, px: kp.PixelList, knots: kp.Knots, leds: kp.LedCsr,
                   pending: EventBuffers) -> list[EventBuffers]:
        """One kernel call over ``px`` writing after the pending events in the shared buffers.

        The pending events go first into the kernel's buffers, which are then sorted in place: no copies
        unless the window overflows them (then the filled parts are set aside and the buffers reused).

        Returns:
            The event parts, in order: those set aside, then views of the buffers holding the last ones.
        """
        b = self.buffers
        n0 = len(pending.t)
        while b.capacity < 2 * n0:
            b.capacity *= 4
        out = b.events()
        for dst, src in zip(out, pending):
            dst[:n0] = src
        start = 0
        parts = []
        k = len(px.pix)
        while True:
            n_out, start = kp.pixel_window_kernel(px, knots, leds, self.model, start, k, out, n0)
            if start >= k:
                return parts + [EventBuffers(*(a[:n_out] for a in out))]
            if n_out == n0:  # one pixel alone needs more room than the buffer has
                b.capacity *= 4
                old = out
                out = b.events()
                for dst, src in zip(out, old):
                    dst[:n0] = src[:n0]
            else:
                parts.append(EventBuffers(*(a[:n_out].copy() for a in out)))
                n0 = 0


def _mismatch(g: np.ndarray, mis: float, theta: float) -> None:
    """``theta * clip(1 + mis * g, 0.3, None)`` in the memory of ``g``."""
    g *= mis
    g += 1
    np.clip(g, 0.3, None, out=g)
    g *= theta
