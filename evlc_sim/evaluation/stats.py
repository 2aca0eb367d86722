"""Statistics of one sequence folder (synthetic or real), streamed window by window.

Everything here reads through :class:`~evlc_sim.io.sequence.Sequence`, so it works the same on real E-VLC
folders. LED pixels are the pixels inside the annotation boxes (the boxes of the ON trigger nearest a
window's middle), so no ground truth is needed for them; the split into LED, scene and noise events uses
``gt/event_source.hdf5`` when the folder has it (synthetic only).

Per sequence: duration, events, event rate over time, ON/OFF balance, inter-event intervals at LED pixels
(histogram), ON bursts at each LED (events per LED edge), OFF bursts (OFF-tail length), the annotation box
size against the camera-LED distance (GT pose and LED map), and events by source.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..io import layout

#: ``gt/event_source.hdf5`` codes: LED id >= 0, -1 scene edge, -2 background noise, -3 hot pixel.
SOURCES: dict[str, tuple[int, int]] = {"led": (0, 1 << 30), "scene": (-1, 0), "noise": (-3, -1)}


@dataclass(frozen=True)
class StatsConfig:
    """Parameters of :func:`sequence_stats`.

    Attributes:
        window_us: read window and bin of the event rate over time.
        burst_gap_us: at one LED, a gap between same-polarity events longer than this starts a new burst
            (one ON burst per LED rising edge; the shortest LED off time of the protocol is 200 us).
        iei_min_us: lower edge of the log-spaced inter-event interval histogram.
        iei_max_us: upper edge of that histogram.
        iei_bins: number of histogram bins.
        distance_bin_m: bin width of the box size against distance.
    """

    window_us: int = 10_000
    burst_gap_us: int = 100
    iei_min_us: float = 1.0
    iei_max_us: float = 1e6
    iei_bins: int = 60
    distance_bin_m: float = 1.0

    @property
    def iei_edges_us(self) -> np.ndarray:
        return np.geomspace(self.iei_min_us, self.iei_max_us, self.iei_bins + 1)


class _Bursts:
    """Same-polarity bursts at one LED, carried across windows: start, last time and count of the open one."""

    def __init__(self, gap_us: int) -> None:
        self.gap = gap_us
        self.open: tuple[int, int, int] | None = None
        self.counts: list[np.ndarray] = []
        self.lengths: list[np.ndarray] = []

    def add(self, t: np.ndarray) -> None:
        """Add the (time-sorted, int64 us) event times of one window."""
        if len(t) == 0:
            return
        brk = np.flatnonzero(np.diff(t) > self.gap) + 1
        starts = np.concatenate([[0], brk])
        ends = np.concatenate([brk, [len(t)]])
        first_t, last_t, cnt = t[starts], t[ends - 1], ends - starts
        if self.open is not None:
            s0, l0, c0 = self.open
            if t[0] - l0 <= self.gap:  # the first burst continues the open one
                first_t[0], cnt[0] = s0, cnt[0] + c0
            else:
                self.counts.append(np.array([c0]))
                self.lengths.append(np.array([l0 - s0]))
        self.counts.append(cnt[:-1])
        self.lengths.append(last_t[:-1] - first_t[:-1])
        self.open = (int(first_t[-1]), int(last_t[-1]), int(cnt[-1]))

    def close(self) -> tuple[np.ndarray, np.ndarray]:
        """Completed bursts' event counts and lengths (us), the open one included."""
        if self.open is not None:
            s0, l0, c0 = self.open
            self.counts.append(np.array([c0]))
            self.lengths.append(np.array([l0 - s0]))
            self.open = None
        c = np.concatenate(self.counts) if self.counts else np.zeros(0, np.int64)
        n = np.concatenate(self.lengths) if self.lengths else np.zeros(0, np.int64)
        return c, n


def _boxes_by_trigger(seq) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
    """ON-trigger times and, per trigger index, its boxes ``(led_id (B,), box (B, 4) int pixel bounds)``."""
    on_t = np.asarray(seq.on_triggers_us, np.int64)
    ann = seq.annotations
    per: list[tuple[np.ndarray, np.ndarray]] = [(np.zeros(0, np.int64), np.zeros((0, 4), np.int64))] * len(on_t)
    if len(ann) and len(on_t):
        order = np.argsort(ann.frame, kind="stable")
        fr = ann.frame[order]
        bounds = np.column_stack([np.floor(ann.box[order, :2]), np.ceil(ann.box[order, 2:])]).astype(np.int64)
        cuts = np.searchsorted(fr, np.arange(len(on_t) + 1))
        per = [(ann.led_id[order][cuts[k]:cuts[k + 1]], bounds[cuts[k]:cuts[k + 1]]) for k in range(len(on_t))]
    return on_t, per


def _led_labels(ev: np.ndarray, ids: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(N,) int64 LED id of each event inside a box (the first box wins), -1 outside every box."""
    lab = np.full(len(ev), -1, np.int64)
    x, y = ev["x"].astype(np.int64), ev["y"].astype(np.int64)
    for i, (x0, y0, x1, y1) in zip(ids, boxes):
        m = (lab < 0) & (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
        lab[m] = i
    return lab


def _iei(t: np.ndarray, pix: np.ndarray, last: np.ndarray) -> np.ndarray:
    """Intervals between consecutive events of the same pixel (``last`` holds each pixel's previous time,
    -1 for none, and is updated)."""
    if len(t) == 0:
        return np.zeros(0, np.int64)
    o = np.argsort(pix, kind="stable")
    p, tt = pix[o], t[o]
    same = p[1:] == p[:-1]
    inner = (tt[1:] - tt[:-1])[same]
    first = np.concatenate([[True], ~same])
    prev = last[p[first]]
    cross = (tt[first] - prev)[prev >= 0]
    lastidx = np.concatenate([~same, [True]])
    last[p[lastidx]] = tt[lastidx]
    return np.concatenate([inner, cross])


def _source_reader(seq):
    import h5py

    p = seq.path / layout.GT_EVENT_SOURCE
    if not p.is_file():
        return None
    return h5py.File(p, "r")


def _blob_vs_distance(seq, on_t: np.ndarray, cfg: StatsConfig) -> list[dict[str, Any]]:
    """Median box side (sqrt of the box area, px) per camera-LED distance bin."""
    ann, leds = seq.annotations, seq.led_map
    if not len(ann) or seq.gt_poses is None or not leds or not len(on_t):
        return []
    known = np.array([i in leds for i in ann.led_id])
    if not known.any():
        return []
    fr = ann.frame[known]
    T = seq.gt_camera_pose(on_t[fr].astype(np.float64))
    pos = np.stack([leds[int(i)] for i in ann.led_id[known]])
    dist = np.linalg.norm(T[:, :3, 3] - pos, axis=1)
    b = ann.box[known]
    side = np.sqrt(np.clip(b[:, 2] - b[:, 0], 0, None) * np.clip(b[:, 3] - b[:, 1], 0, None))
    k = np.floor(dist / cfg.distance_bin_m).astype(np.int64)
    out = []
    for kb in np.unique(k):
        m = k == kb
        out.append({"distance_m": (kb + 0.5) * cfg.distance_bin_m, "box_px": float(np.median(side[m])),
                    "boxes": int(m.sum())})
    return out


def _summary(x: np.ndarray) -> dict[str, float | int | None]:
    if len(x) == 0:
        return {"n": 0, "mean": None, "median": None}
    return {"n": int(len(x)), "mean": float(np.mean(x)), "median": float(np.median(x))}


def _hist_median(edges: np.ndarray, counts: np.ndarray) -> float | None:
    """Median of a log-binned histogram (geometric centre of the bin holding it)."""
    tot = counts.sum()
    if tot == 0:
        return None
    k = int(np.searchsorted(np.cumsum(counts), tot / 2))
    return float(np.sqrt(edges[k] * edges[k + 1]))


def sequence_stats(seq, cfg: StatsConfig | None = None) -> dict[str, Any]:
    """The statistics of one open sequence (see the module docstring), JSON-ready.

    Args:
        seq: an open :class:`~evlc_sim.io.sequence.Sequence`.
        cfg: parameters.

    Returns:
        dict with ``duration_s``, ``events``, ``event_rate_mev_s``, ``on_fraction``, ``rate`` (``t_s`` and
        ``mev_s`` per window), ``by_source`` (events and Mev/s of LED, scene and noise, or None without
        ground truth), ``iei_at_led`` (histogram ``edges_us``/``counts``, median), ``events_per_edge``
        (ON-burst event counts: mean, median), ``on_burst_us``, ``off_tail_us`` (OFF-burst lengths) and
        ``blob_vs_distance``.
    """
    cfg = cfg or StatsConfig()
    ev_file = seq.events
    cam = seq.calibration.event
    on_t, per = _boxes_by_trigger(seq)
    last = np.full(cam.width * cam.height, -1, np.int64)
    edges = cfg.iei_edges_us
    iei_counts = np.zeros(cfg.iei_bins, np.int64)
    bursts: dict[tuple[int, int], _Bursts] = {}
    src_file = _source_reader(seq)
    src = src_file["source"] if src_file is not None else None
    by_source = {k: 0 for k in SOURCES}
    rate_t, rate_n, rate_src = [], [], {k: [] for k in SOURCES}
    n_on = n = 0
    i0 = 0
    try:
        for a, b, ev in seq.iter_events(cfg.window_us):
            t = ev["t"].astype(np.int64)
            n += len(ev)
            n_on += int(np.count_nonzero(ev["p"]))
            rate_t.append((a + b) / 2e6)
            rate_n.append(len(ev) / ((b - a) / 1e6) / 1e6)
            if src is not None:
                s = np.asarray(src[i0:i0 + len(ev)])
                for k, (lo, hi) in SOURCES.items():
                    c = int(np.count_nonzero((s >= lo) & (s < hi)))
                    by_source[k] += c
                    rate_src[k].append(c / ((b - a) / 1e6) / 1e6)
            i0 += len(ev)
            if not len(on_t) or not len(ev):
                continue
            k = int(np.clip(np.searchsorted(on_t, (a + b) // 2), 0, len(on_t) - 1))
            if k > 0 and abs(on_t[k - 1] - (a + b) // 2) < abs(on_t[k] - (a + b) // 2):
                k -= 1
            ids, boxes = per[k]
            if not len(ids):
                continue
            lab = _led_labels(ev, ids, boxes)
            at = lab >= 0
            pix = ev["y"][at].astype(np.int64) * cam.width + ev["x"][at].astype(np.int64)
            d = _iei(t[at], pix, last)
            iei_counts += np.histogram(d, edges)[0]
            pol = ev["p"].astype(bool)
            for i in np.unique(lab[at]):
                m = lab == i
                for p in (1, 0):
                    bursts.setdefault((int(i), p), _Bursts(cfg.burst_gap_us)).add(t[m & (pol == bool(p))])
    finally:
        if src_file is not None:
            src_file.close()
    dur_s = (ev_file.t_last_us - ev_file.t_first_us) / 1e6 if n > 1 else 0.0
    on_c = [bursts[key].close() for key in sorted(bursts) if key[1] == 1]
    off_c = [bursts[key].close() for key in sorted(bursts) if key[1] == 0]
    cat = (lambda parts, j: np.concatenate([p[j] for p in parts]) if parts else np.zeros(0))
    return {
        "sequence": str(seq.path),
        "duration_s": dur_s,
        "events": int(n),
        "event_rate_mev_s": n / dur_s / 1e6 if dur_s > 0 else None,
        "on_fraction": n_on / n if n else None,
        "frames": int(len(seq.frame_times_us)),
        "annotation_boxes": int(len(seq.annotations)),
        "rate": {"window_us": cfg.window_us, "t_s": rate_t, "mev_s": rate_n,
                 "by_source_mev_s": rate_src if src is not None else None},
        "by_source": ({k: {"events": v, "mev_s": v / dur_s / 1e6 if dur_s > 0 else None}
                       for k, v in by_source.items()} if src is not None else None),
        "iei_at_led": {"edges_us": edges.tolist(), "counts": iei_counts.tolist(), "n": int(iei_counts.sum()),
                       "median": _hist_median(edges, iei_counts)},
        "events_per_edge": _summary(cat(on_c, 0)),
        "on_burst_us": _summary(cat(on_c, 1)),
        "off_tail_us": _summary(cat(off_c, 1)),
        "off_events_per_edge": _summary(cat(off_c, 0)),
        "blob_vs_distance": _blob_vs_distance(seq, on_t, cfg),
    }
