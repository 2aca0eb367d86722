"""The localization pipeline on any sequence folder: decode, (compensate), detect, SQPnP, compare with GT.

The pipeline itself is :class:`~evlc_sim.pipeline.localizer.Localizer` (fed events, asked for poses);
this module drives one over a sequence's frame intervals and scores it against the annotations and GT.

Exactly the same code runs on real and synthetic sequences: it reads only through
:class:`~evlc_sim.io.sequence.Sequence` (events in windows, triggers, frame times, LED map, calibration,
annotations, GT poses when present).

Stream: events are read one **frame interval** at a time (between consecutive frame timestamps, 40 fps,
25 ms), and each interval is decoded in chunks ending at its ON triggers (120 Hz); the decoder's per-pixel
state persists across chunks, so the result does not depend on the chunking.

* ``method = "baseline"`` (the paper's "Baseline"): decodes on the sensor grid.
* ``method = "cmax"`` (the paper's "Ours", its Fig. "proposed motion compensation pipeline"): Contrast
  Maximization estimates the interval's motion from all its events (2-DOF flow or 3-DOF rotation, see
  :mod:`evlc_sim.pipeline.cmax`), the events are warped onto a stabilised canvas continuous across intervals, and
  the decoder and the detector work on the warped events; LED centres are mapped back to the sensor at the
  evaluation time.

At every ON trigger the decodes of the last ``lookback_us`` score the annotation boxes of that trigger
(DR: a box counts when at least one of its pixels decoded its ID). At every frame time the LED
observations of the look-back give the SQPnP pose, compared with the interpolated GT camera pose
(L1 and Euclidean location error).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..config import to_dict
from ..errors import EvlcError
from ..io.sequence import Sequence
from .localizer import (
    METHODS,
    REAL_ROTATION_SEQUENCES,
    WARP_CHOICES,
    LocalizationEstimate,
    LocalizeConfig,
    Localizer,
    choose_warp,
    decoder_config_for,
)
from .metrics import location_errors, summarize_frames

__all__ = [
    "METHODS",
    "REAL_ROTATION_SEQUENCES",
    "WARP_CHOICES",
    "LocalizeConfig",
    "Localizer",
    "SequenceScore",
    "choose_warp",
    "decoder_config_for",
    "frame_record",
    "localize_config",
    "localize_sequence",
]


class _BlockReader:
    """Reads the event file in blocks of about ``block`` events and hands out index ranges from them.

    One HDF5 read per block instead of one per 25 ms interval: a compressed chunk that straddles two
    intervals is decompressed once, not twice. Memory stays bounded by the block (plus one interval).
    """

    def __init__(self, ev_file, block: int) -> None:
        self.f, self.block = ev_file, max(int(block), 1)
        self.i0 = self.i1 = 0
        self.buf = ev_file.read(0, 0)

    def take(self, i0: int, i1: int) -> np.ndarray:
        if i0 < self.i0 or i1 > self.i1:
            self.i0, self.i1 = i0, max(i1, min(i0 + self.block, self.f.n_events))
            self.buf = self.f.read(self.i0, self.i1)
        return self.buf[i0 - self.i0:i1 - self.i0]


def _intervals(seq: Sequence, loc: Localizer, block: int) -> Iterator[tuple[int, np.ndarray]]:
    """``(t_end_us, events)`` of each of the localizer's motion windows, read from the sequence."""
    ev_file = seq.events
    w = loc.setup.windows
    reader = _BlockReader(ev_file, block)
    i_prev = ev_file.index_at(w.t_start_us)
    for t_b in w.ends_us:
        i_b = ev_file.index_at(t_b + 1)  # events with t <= t_b
        yield t_b, reader.take(i_prev, i_b)
        i_prev = i_b


def localize_config(seq: Sequence, *, method: str = "baseline", warp: str = "auto", gate: str = "paper",
                    tolerance: float = 0.1, num_bits: int | None = None, lookback_us: int = 25000,
                    ransac: bool = False, centres: str = "events") -> LocalizeConfig:
    """The pipeline parameters of ``evlc-sim localize``'s options on a sequence (the decoder's word length
    and base period from the sequence, see :func:`decoder_config_for`)."""
    dec = decoder_config_for(seq, tolerance, gate, num_bits)
    return LocalizeConfig(decoder=dec, method=method, warp=warp, lookback_us=lookback_us,  # type: ignore[arg-type]
                          ransac=ransac, centres=centres)  # type: ignore[arg-type]


def frame_record(est: LocalizationEstimate, gt_position_m: np.ndarray | None = None) -> dict[str, Any]:
    """The JSON record of one estimate (``evlc-sim localize --out``), with errors against a (3,) GT position.

    Keys: ``t_us``, ``leds``, ``ok``, ``centres_px`` and, with a pose, ``position_m``, ``reproj_error_px``
    (and ``error_l1_m`` / ``error_m`` with GT), else ``reason``; ``motion`` with CMax.
    """
    rec: dict[str, Any] = {"t_us": est.t_us, "leds": [o.led_id for o in est.leds], "ok": est.ok,
                           "centres_px": {str(o.led_id): [round(o.u, 3), round(o.v, 3)] for o in est.leds}}
    if est.position is not None:
        rec["position_m"] = [float(v) for v in est.position]
        rec["reproj_error_px"] = est.reproj_error_px
        if gt_position_m is not None:
            rec["error_l1_m"], rec["error_m"] = location_errors(est.position, gt_position_m)
    else:
        rec["reason"] = est.reason
    if est.motion is not None:
        rec["motion"] = est.motion.to_dict()
    return rec


class SequenceScore:
    """The scoring of ``evlc-sim localize``, fed by a :class:`Localizer` as its events come.

    At every ON trigger the decodes of the look-back score that trigger's annotation boxes (DR: a box
    counts when at least one of its pixels decoded its ID); at every ON trigger that is a frame time the
    pose is estimated and compared with the interpolated GT camera pose (:func:`frame_record`).

    Args:
        seq: the sequence the localizer reads (triggers, frame times, annotations, GT poses).

    Attributes:
        frames: the frame records so far.
        boxes_total, boxes_hit: annotation boxes scored so far, and those with a decode of their ID.
    """

    def __init__(self, seq: Sequence) -> None:
        self.seq = seq
        self.on = seq.on_triggers_us
        self.frame_set = {int(t) for t in seq.frame_times_us}
        self.ann = seq.annotations
        self.has_gt = seq.gt_poses is not None
        self.k_on = 0
        self.frames: list[dict[str, Any]] = []
        self.boxes_total = self.boxes_hit = 0

    def score_through(self, loc: Localizer, t_us: int) -> list[dict[str, Any]]:
        """Score every ON trigger up to ``t_us`` not scored yet, in order; returns the new frame records.

        ``loc`` must have been fed through ``t_us`` (with CMax: through the end of its motion window).
        """
        on, ann = self.on, self.ann
        n0 = len(self.frames)
        while self.k_on < len(on) and int(on[self.k_on]) <= t_us:
            t_k = int(on[self.k_on])
            decodes = loc.decodes_at(t_k)  # at every trigger: the look-back is trimmed there
            sel = np.flatnonzero(ann.frame == self.k_on) if len(ann) else ()
            if len(sel):
                self.boxes_total += len(sel)
                self.boxes_hit += int(decodes.box_hits(ann.box[sel], ann.led_id[sel]).sum())
            if t_k in self.frame_set:
                gt = self.seq.gt_camera_pose(np.array([t_k]))[0][:3, 3] if self.has_gt else None
                self.frames.append(frame_record(loc.estimate(t_k), gt))
            self.k_on += 1
        return self.frames[n0:]


def localize_sequence(seq: Sequence, cfg: LocalizeConfig | None = None, *, progress: bool = False,
                      ) -> dict[str, Any]:
    """Run the pipeline over a sequence.

    A :class:`Localizer` is fed the sequence one frame interval at a time and scored by a
    :class:`SequenceScore` at the ON triggers of each interval.

    Args:
        seq: an open sequence (real or synthetic).
        cfg: parameters; default: baseline, decoder from the sequence.
        progress: draw a progress bar on stderr.

    Returns:
        ``{"config", "frames": [...per frame...], "summary": {...}}`` (JSON-ready). Each frame record has
        ``t_us``, ``leds``, ``ok`` and, with a pose, ``position_m``, ``reproj_error_px`` and (with GT)
        ``error_l1_m`` / ``error_m``; with CMax also ``motion`` (the interval's estimate).
    """
    from ..progress import Progress

    if cfg is None:
        cfg = LocalizeConfig(decoder=decoder_config_for(seq))
    if len(seq.on_triggers_us) == 0:
        raise EvlcError(f"{seq.path}: no ON triggers in {seq.events.path.name}, so no evaluation times")
    loc = Localizer.for_sequence(seq, cfg)
    score = SequenceScore(seq)
    n_events = 0
    wall0 = time.perf_counter()
    t_start = loc.setup.windows.t_start_us
    total_us = max(loc.setup.windows.ends_us[-1] - t_start, 1)
    bar = Progress(total_us, enabled=progress)
    for t_b, ev in _intervals(seq, loc, cfg.read_block_events):
        loc.feed(ev, t_b, copy=False)  # the block reader never writes to what it handed out
        n_events += len(ev)
        score.score_through(loc, t_b)
        loc.advance(t_b)
        bar.update(t_b - t_start, n_events)
    bar.close()
    wall_s = time.perf_counter() - wall0
    summary = _summary(seq, loc, score, n_events=n_events, total_us=total_us, wall_s=wall_s)
    return {"config": to_dict(cfg), "frames": score.frames, "summary": summary}


def _summary(seq: Sequence, loc: Localizer, score: SequenceScore, *, n_events: int, total_us: int,
             wall_s: float) -> dict[str, Any]:
    st = loc.stats
    frames = score.frames
    summary = {
        "sequence": str(seq.path),
        "method": loc.method,
        "warp": loc.warp,
        "warp_reason": loc.setup.warp_reason,
        "events": n_events,
        "duration_s": total_us / 1e6,
        "leds_in_map": sorted(loc.setup.led_map),
        "leds_decoded": sorted({i for f in frames for i in f["leds"]}),
        **summarize_frames(frames, score.boxes_total, score.boxes_hit),
        "wall_time_s": wall_s,
        "x_real_time": (total_us / 1e6) / wall_s if wall_s > 0 else None,
        "cmax_ms_per_window": (st.compensation_ms / st.windows if loc.method == "cmax" and st.windows
                               else None),
        "notes": list(seq.notes),
    }
    # flat aliases kept for the demo report
    summary["position_error_median_m"] = summary["error_m"]["median"]
    summary["position_error_mean_m"] = summary["error_m"]["mean"]
    summary["position_error_l1_mean_m"] = summary["error_l1_m"]["mean"]
    return summary
