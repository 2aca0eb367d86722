"""IMX636 readout: finite event bandwidth with a FIFO (burst drops, late stamps) and an optional ERC.

When the pixels offer more events than the readout can carry, the sensor first stamps events late (they
wait in the FIFO and are stamped when read out) and then drops them in bursts (time slices with no
events), as the paper reports for flickering sources. The optional Event Rate Controller drops events to a
target rate in 200 us count periods. Every drop and every late stamp is counted for the ground truth.

Mis-stamped events (off by default, ``misstamp_prob``): the paper reports that the "timestamps are
sometimes incorrect when the event rate is too high". The model follows the EVT 3.0 format, which sends
time as a TIME_HIGH word (the upper 12 bits of the 24-bit time, steps of 4096 us) that the decoder keeps
until the next one, plus a 12-bit TIME_LOW per event group. After an overload burst (a FIFO dropping
burst), with probability ``misstamp_prob`` the data-formatting pipeline resumes with a wrong TIME_HIGH,
``misstamp_periods`` steps too low: every event from the first one kept after the burst up to the next
TIME_HIGH boundary (a multiple of 4096 us) is stamped ``misstamp_periods * 4096`` us early, so the stream
jumps back in time and forward again at the boundary (what Metavision's EVT3 validator reports as
NonMonotonicTimeHigh). Spans that would stamp before 0 are not corrupted. The decision is a
counter-based hash of the burst's end time, so it does not depend on the synthesis window. Events stay in
arrival order; the writer stores them as they come (``EventsWriter(allow_unsorted=True)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..events import EVENT_DTYPE
from ..kernels.readout import erc_kernel, fifo_kernel
from ..kernels.rng import mix64, uniform

#: EVT 3.0 TIME_HIGH step: the upper 12 of the 24 timestamp bits, in microseconds.
EVT3_TIME_HIGH_US = 4096


@dataclass(frozen=True)
class ReadoutConfig:
    """Readout parameters.

    Attributes:
        bandwidth_mev_s: events per second the readout can carry, in Mev/s (0 = unlimited).
        fifo_events: FIFO capacity in events.
        resume_frac: a dropping burst ends when the queue has drained to this fraction of the FIFO.
        late_tolerance_us: a stamp delayed by more than this counts as mis-stamped in the ground truth.
        erc_enabled: turn the Event Rate Controller on.
        erc_target_mev_s: ERC target rate in Mev/s.
        erc_period_us: ERC count period in microseconds.
        misstamp_prob: probability that an overload burst is followed by a span stamped with a wrong
            EVT3 time-high (0 = never; see the module docstring).
        misstamp_periods: how many 4096 us time-high steps such a span jumps back.
    """

    bandwidth_mev_s: float = 0.0
    fifo_events: int = 4096
    resume_frac: float = 0.5
    late_tolerance_us: float = 5.0
    erc_enabled: bool = False
    erc_target_mev_s: float = 20.0
    erc_period_us: int = 200
    misstamp_prob: float = 0.0
    misstamp_periods: int = 1

    def __post_init__(self) -> None:
        if self.bandwidth_mev_s < 0 or self.fifo_events < 1 or not 0 <= self.resume_frac < 1:
            raise ValueError("readout: need bandwidth_mev_s >= 0, fifo_events >= 1, 0 <= resume_frac < 1")
        if not 0 <= self.misstamp_prob <= 1 or self.misstamp_periods < 1:
            raise ValueError("readout: need 0 <= misstamp_prob <= 1 and misstamp_periods >= 1")

    @property
    def misstamps(self) -> bool:
        """True when the mis-stamp model can fire (a bandwidth limit and a non-zero probability)."""
        return self.bandwidth_mev_s > 0 and self.misstamp_prob > 0


@dataclass
class ReadoutStats:
    """Ground-truth counters of the readout."""

    offered: int = 0
    dropped_fifo: int = 0
    dropped_erc: int = 0
    late: int = 0
    beyond_end: int = 0
    max_delay_us: float = 0.0
    misstamped: int = 0
    drop_spans_us: list = field(default_factory=list)
    misstamp_spans_us: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"offered": self.offered, "dropped_fifo": self.dropped_fifo, "dropped_erc": self.dropped_erc,
                "late": self.late, "beyond_end": self.beyond_end, "max_delay_us": self.max_delay_us,
                "misstamped": self.misstamped,
                "drop_spans_us": [[int(a), int(b)] for a, b in self.drop_spans_us],
                "misstamp_spans_us": [[int(a), int(b), int(c)] for a, b, c in self.misstamp_spans_us]}


class Readout:
    """Stateful readout; feed it time-sorted windows, get time-sorted events (some late, some dropped)."""

    def __init__(self, cfg: ReadoutConfig, key: int) -> None:
        self.cfg = cfg
        self.key = np.uint64(key)
        self._ring = np.zeros(cfg.fifo_events)
        self._state = np.zeros(4)
        self._state[0] = -math.inf
        self._erc_state = np.array([-1, 0, 0], np.int64)
        self._pending = np.zeros(0, EVENT_DTYPE)
        self._pending_src = np.zeros(0, np.int32)
        self._ms_key = np.uint64(mix64(self.key ^ np.uint64(0x6D6973)))  # a separate stream family from the ERC's
        self._ms_spans: list[list[int]] = []  # [start, end, shift] of corrupted spans not yet passed
        self.stats = ReadoutStats()

    def process(self, ev: np.ndarray, src: np.ndarray, t1_us: float) -> tuple[np.ndarray, np.ndarray]:
        """Pass one window's events; returns those stamped before ``t1_us`` (the rest come later)."""
        cfg = self.cfg
        self.stats.offered += len(ev)
        if (not cfg.erc_enabled and cfg.bandwidth_mev_s <= 0 and len(self._pending) == 0
                and (len(ev) == 0 or ev["t"][-1] < t1_us)):
            # An ideal readout: events pass unchanged (their stamps are already below t1_us).
            return ev, src
        if cfg.erc_enabled and len(ev):
            keep = np.empty(len(ev), np.bool_)
            target = max(1, int(cfg.erc_target_mev_s * cfg.erc_period_us))
            erc_kernel(np.ascontiguousarray(ev["t"]), cfg.erc_period_us, target, self.key, self._erc_state, keep)
            self.stats.dropped_erc += int(np.sum(~keep))
            ev, src = ev[keep], src[keep]
        if cfg.bandwidth_mev_s > 0 and len(ev):
            out_t = np.empty(len(ev))
            keep = np.empty(len(ev), np.bool_)
            first_after = np.empty(len(ev), np.bool_)
            resume = int(cfg.fifo_events * cfg.resume_frac)
            fifo_kernel(ev["t"].astype(np.float64), 1.0 / cfg.bandwidth_mev_s, cfg.fifo_events, resume,
                        self._ring, self._state, out_t, keep, first_after)
            if not keep.all():
                self._record_spans(ev["t"], keep)
            self.stats.dropped_fifo += int(np.sum(~keep))
            delay = out_t[keep] - ev["t"][keep]
            if cfg.misstamps:
                self._start_misstamp_spans(ev["t"][first_after], np.floor(out_t[first_after]))
            ev, src = ev[keep].copy(), src[keep]
            ev["t"] = np.floor(out_t[keep]).astype(np.int64)
            if len(delay):
                self.stats.late += int(np.sum(delay > cfg.late_tolerance_us))
                self.stats.max_delay_us = max(self.stats.max_delay_us, float(delay.max()))
        ev = np.concatenate([self._pending, ev])
        src = np.concatenate([self._pending_src, src])
        cut = int(np.searchsorted(ev["t"], t1_us, side="left"))
        self._pending, self._pending_src = ev[cut:], src[cut:]
        out = ev[:cut]
        if self._ms_spans and cut:
            out = self._apply_misstamps(out.copy(), t1_us)
        return out, src[:cut]

    def _start_misstamp_spans(self, t_arrival: np.ndarray, t_stamp: np.ndarray) -> None:
        """Decide, per burst end, whether a wrong-time-high span starts at the first kept stamp."""
        cfg = self.cfg
        period = EVT3_TIME_HIGH_US
        shift = cfg.misstamp_periods * period
        for a, t0 in zip(t_arrival.tolist(), t_stamp.tolist()):
            if uniform(self._ms_key, np.uint64(int(a)), np.uint64(0)) >= cfg.misstamp_prob:
                continue
            start = int(t0)
            end = (start // period + 1) * period
            if start < shift:
                continue  # would stamp before the start of the recording
            if self._ms_spans and start < self._ms_spans[-1][1]:
                continue  # already inside a corrupted span (which ends at the same boundary)
            self._ms_spans.append([start, end, shift])
            self.stats.misstamp_spans_us.append([start, end, shift])

    def _apply_misstamps(self, ev: np.ndarray, t1_us: float) -> np.ndarray:
        """Shift the stamps of events inside corrupted spans (``ev`` is sorted by its true stamps)."""
        t = ev["t"]
        spans = np.array(self._ms_spans, np.int64)
        lo = np.searchsorted(t, spans[:, 0], side="left")
        hi = np.searchsorted(t, spans[:, 1], side="left")
        for a, b, shift in zip(lo.tolist(), hi.tolist(), spans[:, 2].tolist()):
            t[a:b] -= shift
            self.stats.misstamped += max(b - a, 0)
        self._ms_spans = [s for s in self._ms_spans if s[1] > t1_us]
        return ev

    def flush(self) -> tuple[np.ndarray, np.ndarray]:
        """Events still waiting after the last window (counted as ``beyond_end``)."""
        ev, src = self._pending, self._pending_src
        self.stats.beyond_end += len(ev)
        self._pending, self._pending_src = np.zeros(0, EVENT_DTYPE), np.zeros(0, np.int32)
        return ev, src

    def _record_spans(self, t: np.ndarray, keep: np.ndarray) -> None:
        """Merge runs of dropped arrivals into [start, end] spans for the ground truth."""
        d = ~keep
        edges = np.flatnonzero(np.diff(np.concatenate([[0], d.astype(np.int8), [0]])))
        for a, b in zip(edges[0::2], edges[1::2]):
            span = [int(t[a]), int(t[b - 1])]
            if self.stats.drop_spans_us and span[0] - self.stats.drop_spans_us[-1][1] <= 1:
                self.stats.drop_spans_us[-1][1] = span[1]
            else:
                self.stats.drop_spans_us.append(span)
