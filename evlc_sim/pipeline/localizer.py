"""The localization pipeline as an incremental object: feed events, ask for the camera pose at a time.

:class:`Localizer` holds the time-map decoder, the look-back buffer of decodes, the LED map, the camera,
the pose tracker (candidate poses carried over frames, :mod:`evlc_sim.pipeline.pose_tracker`) and a
compensation strategy (:mod:`evlc_sim.pipeline.compensation`: identity for ``method = "baseline"``, CMax flow
or rotation for ``method = "cmax"``). It reads no file: :meth:`Localizer.feed` takes the events of a window of any length
(time-sorted), and :meth:`Localizer.estimate` returns the pose at a time ``t_us`` from the decodes of the
last ``lookback_us``. :func:`~evlc_sim.pipeline.localize.localize_sequence` (``evlc-sim localize``) drives
one over a sequence folder and scores it; a gymnasium policy can drive one over its observations.

Time model:

* Events are processed lazily, when a time is asked for (:meth:`~Localizer.decodes_at`,
  :meth:`~Localizer.estimate` or :meth:`~Localizer.advance`); times asked for never go back, and a time
  can be asked for once the events up to it have been fed.
* CMax estimates the motion of a whole **motion window** from all its events (:class:`MotionWindows`:
  the sequence's frame intervals for :meth:`Localizer.for_sequence`), so with ``method = "cmax"`` a time
  can be asked for only once its motion window has been fed to its end. The results do not depend on how
  the events are cut into :meth:`~Localizer.feed` calls.
* The baseline has no motion windows: any time up to the fed one can be asked for.
"""

from __future__ import annotations

import bisect
import itertools
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from ..calibration import CameraCalibration
from ..errors import EvlcError
from ..events import EVENT_DTYPE
from .cmax import WARPS, CMaxConfig, CMaxResult
from .compensation import make_compensation
from .decoder import DecoderConfig, TimeMapDecoder, detect_num_bits
from .detection import DetectionConfig, LedObservation, detect_leds, refine_centres
from .metrics import box_hits
from .pose_tracker import PoseTracker, PoseTrackerConfig

if TYPE_CHECKING:
    from ..io.sequence import Sequence

Method = Literal["baseline", "cmax"]
METHODS: tuple[str, ...] = ("baseline", "cmax")
WARP_CHOICES: tuple[str, ...] = ("auto", "flow", "rotation")

#: Real E-VLC rotation sequences (download page, sequence IDs without the ``250220_`` prefix), for
#: ``warp = "auto"`` on real data: the paper uses the rotation warp on them and feature flow elsewhere.
REAL_ROTATION_SEQUENCES = frozenset({
    "162949", "163133", "163411", "163539", "112109", "112247", "111141", "111300",
    "111743", "111855", "111009", "111525",
})


@dataclass(frozen=True)
class LocalizeConfig:
    """Pipeline parameters.

    Attributes:
        decoder: decoder parameters (``num_bits`` and ``base_period_us`` default to the sequence's).
        method: "baseline" (no motion compensation) or "cmax" (Contrast Maximization compensation).
        warp: CMax motion model: "auto" (the paper's choice: rotation for rotation sequences, feature flow
            otherwise), "flow" or "rotation".
        cmax: Contrast Maximization parameters (its ``warp`` is set from ``warp``).
        detection: LED detection parameters.
        lookback_us: decodes older than this before an evaluation time are not used.
        centres: where CMax's LED centres come from: "events" (the default: mean shift over the window's
            motion-compensated ON events, started at the decode centre, :func:`~evlc_sim.pipeline.detection.
            refine_centres`; the decodes of a moving blob trail it) or "decodes" (the decode centres). The
            baseline always uses its decodes (the paper's Baseline).
        tracking: the pose over frames (:class:`~evlc_sim.pipeline.pose_tracker.PoseTracker`): candidate
            poses are carried until they can be told apart, "ambiguous" (no pose) until then.
        ransac: RANSAC before SQPnP when at least ``ransac_min_leds`` LEDs are seen.
        ransac_min_leds: fewest LEDs for RANSAC.
        canvas_margin_px: margin of the stabilised canvas of the compensation.
        read_block_events: events read from the file at a time (memory bound of the reader).
    """

    decoder: DecoderConfig = field(default_factory=DecoderConfig)
    method: Method = "baseline"
    warp: Literal["auto", "flow", "rotation"] = "auto"
    cmax: CMaxConfig = field(default_factory=CMaxConfig)
    detection: DetectionConfig = field(default_factory=DetectionConfig)
    lookback_us: int = 25000
    centres: Literal["events", "decodes"] = "events"
    tracking: PoseTrackerConfig = field(default_factory=PoseTrackerConfig)
    ransac: bool = False
    ransac_min_leds: int = 6
    canvas_margin_px: int = 96
    read_block_events: int = 1 << 20

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise EvlcError(f"unknown method {self.method!r}; choose one of {', '.join(METHODS)}")
        if self.warp not in WARP_CHOICES:
            raise EvlcError(f"unknown warp {self.warp!r}; choose one of {', '.join(WARP_CHOICES)}")
        if self.lookback_us <= 0:
            raise EvlcError(f"lookback_us must be positive, got {self.lookback_us}")
        if self.centres not in ("events", "decodes"):
            raise EvlcError(f"unknown centres {self.centres!r}; choose events or decodes")


def choose_warp(seq: Sequence, requested: str = "auto") -> tuple[str, str]:
    """The CMax warp for a sequence: ``(warp, why)``.

    ``auto`` picks "rotation" for rotation sequences (the synthetic scenario in ``sequence.yaml``, or a
    real E-VLC rotation sequence ID) and "flow" otherwise, as the paper does.
    """
    if requested != "auto":
        return requested, "requested"
    scen = str(((seq.meta or {}).get("config") or {}).get("scenario") or "")
    if scen:
        return ("rotation" if scen.startswith("rotation") else "flow"), f"scenario {scen}"
    name = seq.name.split("_")[-1]
    if name in REAL_ROTATION_SEQUENCES:
        return "rotation", f"E-VLC rotation sequence {seq.name}"
    return "flow", "not a known rotation sequence"


def decoder_config_for(seq: Sequence, tolerance: float = 0.1, gate: str = "paper",
                       num_bits: int | None = None) -> DecoderConfig:
    """Decoder settings: the synthetic sequence's protocol, else the word length detected on the data."""
    proto = ((seq.meta or {}).get("config") or {}).get("protocol") or {}
    base = int(proto.get("base_period_us", 200))
    if num_bits is None:
        if "num_bits" in proto:
            num_bits = int(proto["num_bits"])
        else:
            cam = seq.calibration.event
            num_bits = detect_num_bits((w for _, _, w in seq.iter_events(25_000)), cam.width, cam.height,
                                       base, tolerance)
            seq.notes.append(f"word length detected on the data: {num_bits} bits")
    try:
        return DecoderConfig(base, tolerance, num_bits, gate)  # type: ignore[arg-type]
    except ValueError as exc:
        raise EvlcError(str(exc)) from None


@dataclass(frozen=True)
class MotionWindows:
    """The motion windows of the compensation (CMax estimates one motion per window).

    Window 0 holds the events with ``t_start_us <= t <= ends_us[0]``, window ``i`` those with
    ``ends_us[i-1] < t <= ends_us[i]``. After the last end the windows are ``period_us`` long, or, when
    ``period_us`` is None, end where the :meth:`Localizer.feed` calls end (one window per call).

    Attributes:
        t_start_us: start of the first window (no event may come before it).
        ends_us: last microsecond of each window, strictly increasing, from ``t_start_us`` on.
        period_us: window length after ``ends_us``; None: as fed.
    """

    t_start_us: int
    ends_us: tuple[int, ...] = ()
    period_us: int | None = None

    def __post_init__(self) -> None:
        e = self.ends_us
        if any(b <= a for a, b in itertools.pairwise(e)) or (e and e[0] < self.t_start_us):
            raise EvlcError(f"motion window ends must increase strictly from t_start_us = {self.t_start_us}")
        if self.period_us is not None and self.period_us <= 0:
            raise EvlcError(f"motion window period_us must be positive, got {self.period_us}")

    def end_after(self, t_us: int) -> int | None:
        """The end of the window that follows the one ending at ``t_us`` (None: as fed)."""
        i = bisect.bisect_right(self.ends_us, t_us)
        if i < len(self.ends_us):
            return self.ends_us[i]
        if self.period_us is None:
            return None
        last = self.ends_us[-1] if self.ends_us else self.t_start_us - 1
        return last + self.period_us * ((t_us - last) // self.period_us + 1)


@dataclass(frozen=True)
class LocalizerSetup:
    """What the localizer knows of the world: the camera, the LED map and the motion windows.

    Attributes:
        camera: the event camera's calibration.
        led_map: LED id -> (3,) float world position (metres).
        windows: motion windows (used by CMax only).
        warp: CMax warp, "flow" or "rotation"; None: ``LocalizeConfig.warp`` (which must then not be "auto").
        warp_reason: why this warp (reported in the summary).
    """

    camera: CameraCalibration
    led_map: Mapping[int, np.ndarray]
    windows: MotionWindows
    warp: str | None = None
    warp_reason: str = "requested"


@dataclass(frozen=True)
class SensorDecodes:
    """The decodes of the look-back at one time, on the sensor.

    Attributes:
        t_us: the time asked for.
        x_px, y_px: (D,) float64 sensor position of each decode at ``t_us`` (pixel centres at integers).
        t_decoded_us: (D,) int64 time of each decode.
        led_id: (D,) int64 decoded ID.
    """

    t_us: int
    x_px: np.ndarray
    y_px: np.ndarray
    t_decoded_us: np.ndarray
    led_id: np.ndarray

    def box_hits(self, boxes: np.ndarray, box_ids: np.ndarray) -> np.ndarray:
        """(B,) bool: which of the (B, 4) CVAT boxes hold a decode of their (B,) ID (the paper's DR)."""
        return box_hits(boxes, box_ids, np.floor(self.x_px + 0.5), np.floor(self.y_px + 0.5), self.led_id)


@dataclass(frozen=True)
class LocalizationEstimate:
    """The pipeline's answer at one time.

    Attributes:
        t_us: the time asked for.
        T_world_cam: (4, 4) float64 world-from-camera pose, or None when no pose was found.
        reason: why there is no pose ("" with a pose).
        reproj_error_px: RMS reprojection error of the pose (NaN without one).
        leds: the LEDs detected in the look-back (ID, sub-pixel sensor centre at ``t_us``, support).
        n_leds_used: LEDs the pose was computed from (fewer than ``leds`` after RANSAC or unknown IDs).
        motion: the CMax motion estimate of the window holding ``t_us`` (None for the baseline).
        wall_ms: wall time of this call (processing the pending events, detection and SQPnP).
        n_hypotheses: candidate poses the tracker carries after this estimate (1 with a pose; more, or a
            single unconfirmed one, while ambiguous).
    """

    t_us: int
    T_world_cam: np.ndarray | None
    reason: str
    reproj_error_px: float
    leds: tuple[LedObservation, ...]
    n_leds_used: int
    motion: CMaxResult | None
    wall_ms: float
    n_hypotheses: int = 0

    @property
    def ok(self) -> bool:
        return self.T_world_cam is not None

    @property
    def position(self) -> np.ndarray | None:
        """(3,) camera position in the world (metres), or None."""
        return None if self.T_world_cam is None else self.T_world_cam[:3, 3]


@dataclass(frozen=True)
class LocalizerStats:
    """Work done so far: motion windows opened, events processed, time spent estimating motion (ms)."""

    windows: int
    events: int
    compensation_ms: float


class _Decodes:
    """The look-back buffer of decodes: decoder-grid position (float), time, ID."""

    def __init__(self) -> None:
        self.u = np.zeros(0)
        self.v = np.zeros(0)
        self.t = np.zeros(0, np.int64)
        self.id = np.zeros(0, np.int64)

    def add(self, u, v, t, ids) -> None:
        if len(ids):
            self.u = np.concatenate([self.u, u])
            self.v = np.concatenate([self.v, v])
            self.t = np.concatenate([self.t, t])
            self.id = np.concatenate([self.id, ids])

    def keep_after(self, t_us: int) -> None:
        k = self.t > t_us
        if not np.all(k):
            self.u, self.v, self.t, self.id = self.u[k], self.v[k], self.t[k], self.id[k]


class _EventQueue:
    """Events fed but not yet processed, and how far the feed has come.

    Attributes:
        t_fed_us: every event with ``t <= t_fed_us`` has been fed.
        feed_ends: the ``t_fed_us`` of each feed call not yet used as a window end ("as fed" windows).
    """

    def __init__(self, t_start_us: int) -> None:
        self.parts: deque[np.ndarray] = deque()
        self.t_fed_us = t_start_us - 1
        self.feed_ends: deque[int] = deque()

    def put(self, ev: np.ndarray, t_end_us: int | None, copy: bool) -> None:
        if ev.dtype != EVENT_DTYPE:
            raise EvlcError(f"localizer input has dtype {ev.dtype}, expected the event dtype {EVENT_DTYPE}")
        t = ev["t"]
        if len(ev):
            if int(t[0]) <= self.t_fed_us:
                raise EvlcError(f"events at t = {int(t[0])} us come after events through t = "
                                f"{self.t_fed_us} us were fed; feed windows in time order")
            if np.any(t[1:] < t[:-1]):
                raise EvlcError("events of a window are not sorted by time; sort them before feeding")
        end = (int(t[-1]) - 1 if len(ev) else self.t_fed_us) if t_end_us is None else int(t_end_us)
        if t_end_us is not None and len(ev) and int(t[-1]) > end:
            raise EvlcError(f"an event at t = {int(t[-1])} us is after the window's end t_end_us = {end}")
        if end < self.t_fed_us:
            raise EvlcError(f"t_end_us = {end} goes back before {self.t_fed_us} us, the end of the "
                            "previous feed")
        if len(ev):
            self.parts.append(ev.copy() if copy else ev)
        if end > self.t_fed_us:
            self.feed_ends.append(end)
        self.t_fed_us = end

    def take_through(self, t_us: int) -> np.ndarray:
        """Remove and return the queued events with ``t <= t_us`` (time-sorted)."""
        out = []
        while self.parts:
            p = self.parts[0]
            if p["t"][-1] <= t_us:
                out.append(self.parts.popleft())
                continue
            k = int(np.searchsorted(p["t"], t_us, side="right"))
            if k:
                out.append(p[:k])
                self.parts[0] = p[k:]
            break
        while self.feed_ends and self.feed_ends[0] <= t_us:
            self.feed_ends.popleft()
        if not out:
            return np.zeros(0, EVENT_DTYPE)
        return out[0] if len(out) == 1 else np.concatenate(out)


@dataclass
class _Window:
    """The current motion window: last microsecond, events on the decoder grid, how many are decoded."""

    t_end_us: int
    events: np.ndarray
    n_decoded: int = 0
    motion: CMaxResult | None = None
    opened: bool = False


class Localizer:
    """Decoder, compensation, detection and SQPnP, driven window by window (see the module docstring).

    Args:
        setup: camera, LED map and motion windows.
        cfg: pipeline parameters (``decoder.num_bits`` and ``decoder.base_period_us`` must be the
            transmitters'; :func:`decoder_config_for` reads them from a sequence).

    Example (one feed and one estimate per frame interval, as ``evlc-sim localize`` does)::

        loc = Localizer.for_sequence(seq, cfg)
        i0 = seq.events.index_at(loc.setup.windows.t_start_us)
        for t_end in loc.setup.windows.ends_us:
            i1 = seq.events.index_at(t_end + 1)
            loc.feed(seq.events.read(i0, i1), t_end)
            est = loc.estimate(t_end)  # est.T_world_cam, est.leds, est.motion
            i0 = i1
    """

    def __init__(self, setup: LocalizerSetup, cfg: LocalizeConfig) -> None:
        warp = setup.warp or cfg.warp
        if cfg.method == "cmax" and warp not in WARPS:
            raise EvlcError(f"CMax warp {warp!r}: give LocalizerSetup(warp='flow' or 'rotation') or a "
                            "LocalizeConfig warp other than 'auto' (or use Localizer.for_sequence)")
        self.cfg, self.setup = cfg, setup
        self._known = set(setup.led_map)
        cam = setup.camera
        self._comp = make_compensation(cfg.method, cam, warp, cmax=cfg.cmax, margin_px=cfg.canvas_margin_px)
        self._dec = TimeMapDecoder(self._comp.width, self._comp.height, cfg.decoder)
        self._buf = _Decodes()
        self._queue = _EventQueue(setup.windows.t_start_us)
        self._win = _Window(setup.windows.t_start_us - 1, np.zeros(0, EVENT_DTYPE))
        self._t_now_us: int | None = None
        self._tracker = PoseTracker(cam, setup.led_map, cfg.tracking, ransac=cfg.ransac,
                                    ransac_min_leds=cfg.ransac_min_leds)
        self._stats = LocalizerStats(0, 0, 0.0)

    @classmethod
    def for_sequence(cls, seq: Sequence, cfg: LocalizeConfig | None = None) -> Localizer:
        """A localizer for a sequence folder: its camera and LED map, its frame intervals as motion windows.

        Motion windows end at the frame times and at the last ON trigger (the evaluation times of
        ``evlc-sim localize``), from the first ON trigger or event on; ``cfg`` defaults to the baseline
        with :func:`decoder_config_for`; ``warp = "auto"`` is resolved by :func:`choose_warp`.
        """
        if cfg is None:
            cfg = LocalizeConfig(decoder=decoder_config_for(seq))
        cam = seq.calibration.event
        windows = _frame_windows(seq)
        if not seq.led_map:
            raise EvlcError(f"{seq.path}: no LED map in references/*.json, so no pose can be estimated")
        warp, why = choose_warp(seq, cfg.warp) if cfg.method == "cmax" else ("none", "baseline")
        setup = LocalizerSetup(cam, seq.led_map, windows, warp if cfg.method == "cmax" else None, why)
        return cls(setup, cfg)

    # -- state ---------------------------------------------------------------------------------------
    @property
    def method(self) -> str:
        return self.cfg.method

    @property
    def warp(self) -> str:
        """The compensation's warp: "none" (baseline), "flow" or "rotation"."""
        return self._comp.warp

    @property
    def t_fed_us(self) -> int:
        """Every event up to this time has been fed."""
        return self._queue.t_fed_us

    @property
    def stats(self) -> LocalizerStats:
        return self._stats

    # -- input ---------------------------------------------------------------------------------------
    def feed(self, events: np.ndarray, t_end_us: int | None = None, *, copy: bool = True) -> None:
        """Queue the events of the next window (processed when a time is asked for).

        Args:
            events: (N,) :data:`~evlc_sim.events.EVENT_DTYPE`, time-sorted, all later than the previous
                window's end and not before ``setup.windows.t_start_us``.
            t_end_us: the window's last microsecond (all events up to it are in this or earlier windows);
                default: one before the last event's time (more events at that time may follow).
            copy: copy ``events``; False when the caller never writes to the array afterwards (it is
                kept until processed).
        """
        self._queue.put(events, t_end_us, copy)

    # -- queries -------------------------------------------------------------------------------------
    def advance(self, t_us: int) -> None:
        """Decode every event up to ``t_us`` (inclusive), opening motion windows as needed."""
        t_us = int(t_us)
        if self._t_now_us is not None and t_us < self._t_now_us:
            raise EvlcError(f"asked for t = {t_us} us after t = {self._t_now_us} us; times must not go back")
        if t_us > self._queue.t_fed_us:
            raise EvlcError(f"asked for t = {t_us} us but events are fed only through "
                            f"{self._queue.t_fed_us} us; feed the window holding it first")
        while t_us > self._win.t_end_us:
            self._next_window(t_us)
        self._decode_to(t_us)
        self._t_now_us = t_us

    def decodes_at(self, t_us: int) -> SensorDecodes:
        """The decodes of the look-back ``(t_us - lookback_us, t_us]`` on the sensor at ``t_us``."""
        self._look_back(t_us)
        b = self._buf
        x, y = self._comp.to_sensor(b.u, b.v, int(t_us))
        return SensorDecodes(int(t_us), *(_frozen(a) for a in (x, y, b.t, b.id)))

    def estimate(self, t_us: int) -> LocalizationEstimate:
        """Detect the LEDs of the look-back and estimate the camera pose at ``t_us`` (SQPnP)."""
        tic = time.perf_counter()
        t_us = int(t_us)
        self._look_back(t_us)
        b, cfg = self._buf, self.cfg
        obs = detect_leds(np.floor(b.u + 0.5).astype(np.int64), np.floor(b.v + 0.5).astype(np.int64), b.id,
                          known_ids=self._known, cfg=cfg.detection)
        if obs and cfg.method == "cmax" and cfg.centres == "events":
            obs = refine_centres(obs, self._event_counts(), cfg.detection)
        obs = self._comp.observations_to_sensor(obs, t_us)
        up = self._tracker.update(t_us, obs)
        res = up.result
        T = _frozen(res.T_world_cam) if res.ok and res.T_world_cam is not None else None
        return LocalizationEstimate(t_us, T, res.reason,
                                    res.reproj_error_px, tuple(obs), res.n_leds, self._win.motion,
                                    (time.perf_counter() - tic) * 1e3, up.n_hypotheses)

    # -- internals -----------------------------------------------------------------------------------
    def _event_counts(self) -> np.ndarray:
        """(H, W) ON-event counts of the current window's events decoded so far (the decoder's grid)."""
        w = self._win
        ev = w.events[: w.n_decoded]
        ev = ev[ev["p"] == 1]
        W, H = self._comp.width, self._comp.height
        flat = np.bincount(ev["y"].astype(np.int64) * W + ev["x"].astype(np.int64), minlength=W * H)
        return flat.reshape(H, W)

    def _look_back(self, t_us: int) -> None:
        self.advance(t_us)
        self._buf.keep_after(int(t_us) - self.cfg.lookback_us)

    def _next_window(self, t_us: int) -> None:
        """Finish the current window and open the next.

        CMax: the motion window after the current one; baseline: the events up to ``t_us``.
        """
        w, comp, q = self._win, self._comp, self._queue
        end = self.setup.windows.end_after(w.t_end_us) if comp.needs_whole_window else t_us
        if end is None:
            end = q.feed_ends[0] if q.feed_ends else q.t_fed_us + 1
        if end > q.t_fed_us:
            raise EvlcError(f"t = {t_us} us is in the motion window ending at {end} us, but events are fed "
                            f"only through {q.t_fed_us} us; CMax needs the whole window: feed it first")
        self._decode_to(w.t_end_us)
        if w.opened:
            comp.close_window()
        ev = q.take_through(end)
        wev, motion, move = comp.open_window(ev, w.t_end_us + 1, end + 1, self._dec)
        if move is not None and len(self._buf.id):
            self._buf.u, self._buf.v = move(self._buf.u, self._buf.v)
        s = self._stats
        self._stats = LocalizerStats(s.windows + 1, s.events + len(ev),
                                     s.compensation_ms + (motion.wall_ms if motion is not None else 0.0))
        self._win = _Window(end, wev, 0, motion, True)

    def _decode_to(self, t_us: int) -> None:
        """Decode the current window's events up to ``t_us`` into the look-back buffer."""
        w = self._win
        n = len(w.events)
        if w.n_decoded == n:
            return
        j1 = n if w.events["t"][-1] <= t_us else int(np.searchsorted(w.events["t"], t_us, side="right"))
        ev = w.events[w.n_decoded:j1]
        w.n_decoded = j1
        if len(ev) == 0:
            return
        idx, ids = self._dec.decode_sparse(ev)
        if len(idx):
            e = ev[idx]
            self._buf.add(e["x"].astype(np.float64), e["y"].astype(np.float64), e["t"], ids.copy())


def _frame_windows(seq: Sequence) -> MotionWindows:
    """A sequence's frame intervals, closed by its last ON trigger, from its first ON trigger or event on."""
    on = seq.on_triggers_us
    frames_t = np.asarray(seq.frame_times_us, np.int64)
    ev_file = seq.events
    t_first = int(ev_file.t_first_us) if ev_file.n_events else None
    if len(on):
        t_start = min(int(on[0]), t_first if t_first is not None else int(on[0]))
    else:
        t_start = t_first or 0
    ends = {int(t) for t in frames_t if t >= t_start} | ({int(on[-1])} if len(on) else set())
    return MotionWindows(t_start, tuple(sorted(ends)))


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only view (results must not alias the localizer's buffers writably)."""
    v = a.view()
    v.flags.writeable = False
    return v
