"""The localization pipeline on any sequence folder: decode, (compensate), detect, SQPnP, compare with GT.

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
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .cmax import BearingTable, CMaxConfig, ContrastMaximizer, MotionCompensator
from ..config import to_dict
from .decoder import DecoderConfig, TimeMapDecoder, detect_num_bits
from .detection import DetectionConfig, detect_leds
from ..errors import EvlcError
from ..io.sequence import Sequence
from .metrics import box_hits, location_errors, summarize_frames
from .pose import estimate_pose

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
        continuity_weight_px_per_m: SQPnP candidate choice: reprojection error plus this times the jump
            from the previous pose.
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
    continuity_weight_px_per_m: float = 1.0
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


class _Decodes:
    """The look-back buffer of decodes: canvas position (float), time, ID."""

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


def localize_sequence(seq: Sequence, cfg: LocalizeConfig | None = None, *, progress: bool = False,
                      ) -> dict[str, Any]:
    """Run the pipeline over a sequence.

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
    cam = seq.calibration.event
    on = seq.on_triggers_us
    if len(on) == 0:
        raise EvlcError(f"{seq.path}: no ON triggers in {seq.events.path.name}, so no evaluation times")
    frames_t = np.asarray(seq.frame_times_us, np.int64)
    frame_set = set(int(t) for t in frames_t)
    led_map = seq.led_map
    if not led_map:
        raise EvlcError(f"{seq.path}: no LED map in references/*.json, so no pose can be estimated")
    known = set(led_map)
    ann = seq.annotations
    has_gt = seq.gt_poses is not None
    ev_file = seq.events
    compensate = cfg.method == "cmax"
    warp, warp_why = choose_warp(seq, cfg.warp) if compensate else ("none", "baseline")
    if compensate:
        bearings = BearingTable(cam) if warp == "rotation" else None
        cmcfg = CMaxConfig(**{**to_dict(cfg.cmax), "warp": warp})
        cm = ContrastMaximizer(cam, cmcfg, bearings)
        comp = MotionCompensator(cam, warp, cfg.canvas_margin_px, bearings)  # type: ignore[arg-type]
        dec = TimeMapDecoder(comp.width, comp.height, cfg.decoder)
    else:
        dec = TimeMapDecoder(cam.width, cam.height, cfg.decoder)
    buf = _Decodes()
    frames: list[dict[str, Any]] = []
    boxes_total = boxes_hit = 0
    decoded_ids: set[int] = set()
    prev_T = None
    n_events = 0
    cmax_ms: list[float] = []
    wall0 = time.perf_counter()
    # Interval boundaries: every frame time; ON triggers after the last frame close a final interval.
    t_start = min(int(on[0]), ev_file.t_first_us if ev_file.n_events else int(on[0]))
    bounds = sorted(set(int(t) for t in frames_t if t >= t_start) | {int(on[-1])})
    total_us = max(bounds[-1] - t_start, 1)
    bar = Progress(total_us, enabled=progress)
    i_prev = ev_file.index_at(t_start)
    block = _BlockReader(ev_file, cfg.read_block_events)
    t_prev = t_start - 1  # events with t > t_prev are not yet read
    k_on = 0
    motion_rec: dict[str, Any] | None = None
    for t_b in bounds:
        i_b = ev_file.index_at(t_b + 1)  # events with t <= t_b
        ev = block.take(i_prev, i_b)
        i_prev = i_b
        n_events += len(ev)
        if compensate:
            res = cm.estimate(ev["x"], ev["y"], ev["t"], t_prev + 1, t_b + 1)
            cmax_ms.append(res.wall_ms)
            motion_rec = res.to_dict()
            comp.begin_window(t_prev + 1, t_b + 1, res.theta)
            if comp.drift_px() > comp.margin / 2:
                move = comp.reanchor_decoder(dec, t_prev + 1)
                if len(buf.id):
                    buf.u, buf.v = move(buf.u, buf.v)
            wev = comp.warp_events(ev, on_only=True)  # the decoder reads ON events only
        else:
            wev = ev
        # decode in chunks ending at the ON triggers inside the interval
        j0 = 0
        while k_on < len(on) and int(on[k_on]) <= t_b:
            t_k = int(on[k_on])
            j1 = int(np.searchsorted(wev["t"], t_k, side="right"))
            _decode_into(dec, wev[j0:j1], buf)
            j0 = j1
            buf.keep_after(t_k - cfg.lookback_us)
            if compensate:
                sx, sy = comp.to_sensor(buf.u, buf.v, t_k)
            else:
                sx, sy = buf.u, buf.v
            if len(ann):
                sel = np.flatnonzero(ann.frame == k_on)
                if len(sel):
                    hits = box_hits(ann.box[sel], ann.led_id[sel], np.floor(sx + 0.5), np.floor(sy + 0.5), buf.id)
                    boxes_total += len(sel)
                    boxes_hit += int(hits.sum())
            if t_k in frame_set:
                rec = _pose_at(t_k, buf, sx, sy, comp if compensate else None, led_map, known, cam, cfg, prev_T,
                               seq if has_gt else None)
                if rec["ok"]:
                    prev_T = rec.pop("_T")
                decoded_ids.update(rec["leds"])
                if motion_rec is not None:
                    rec["motion"] = motion_rec
                frames.append(rec)
            k_on += 1
        _decode_into(dec, wev[j0:], buf)
        if compensate:
            comp.end_window()
        t_prev = t_b
        bar.update(t_b - t_start, n_events)
    bar.close()
    wall = time.perf_counter() - wall0
    summary = {
        "sequence": str(seq.path),
        "method": cfg.method,
        "warp": warp,
        "warp_reason": warp_why,
        "events": n_events,
        "duration_s": total_us / 1e6,
        "leds_in_map": sorted(known),
        "leds_decoded": sorted(decoded_ids),
        **summarize_frames(frames, boxes_total, boxes_hit),
        "wall_time_s": wall,
        "x_real_time": (total_us / 1e6) / wall if wall > 0 else None,
        "cmax_ms_per_window": (float(np.mean(cmax_ms)) if cmax_ms else None),
        "notes": list(seq.notes),
    }
    # flat aliases kept for the demo report
    summary["position_error_median_m"] = summary["error_m"]["median"]
    summary["position_error_mean_m"] = summary["error_m"]["mean"]
    summary["position_error_l1_mean_m"] = summary["error_l1_m"]["mean"]
    return {"config": to_dict(cfg), "frames": frames, "summary": summary}


def _decode_into(dec: TimeMapDecoder, ev: np.ndarray, buf: _Decodes) -> None:
    if len(ev) == 0:
        return
    idx, ids = dec.decode_sparse(ev)
    if len(idx):
        e = ev[idx]
        buf.add(e["x"].astype(np.float64), e["y"].astype(np.float64), e["t"], ids.copy())


def _pose_at(t_k, buf, sx, sy, comp, led_map, known, cam, cfg, prev_T, seq_gt) -> dict[str, Any]:
    obs = detect_leds(np.floor(buf.u + 0.5).astype(np.int64), np.floor(buf.v + 0.5).astype(np.int64), buf.id,
                      known_ids=known, cfg=cfg.detection)
    if comp is not None and obs:
        su, sv = comp.to_sensor(np.array([o.u for o in obs]), np.array([o.v for o in obs]), t_k)
        from dataclasses import replace

        obs = [replace(o, u=float(a), v=float(b)) for o, a, b in zip(obs, su, sv)]
    res = estimate_pose(obs, led_map, cam, prev_T, cfg.continuity_weight_px_per_m, ransac=cfg.ransac,
                        ransac_min_leds=cfg.ransac_min_leds)
    rec: dict[str, Any] = {"t_us": int(t_k), "leds": [o.led_id for o in obs], "ok": res.ok,
                           "centres_px": {str(o.led_id): [round(o.u, 3), round(o.v, 3)] for o in obs}}
    if res.ok:
        rec["_T"] = res.T_world_cam
        rec["position_m"] = [float(v) for v in res.position]
        rec["reproj_error_px"] = res.reproj_error_px
        if seq_gt is not None:
            gt = seq_gt.gt_camera_pose(np.array([t_k]))[0][:3, 3]
            rec["error_l1_m"], rec["error_m"] = location_errors(res.position, gt)
    else:
        rec["reason"] = res.reason
    return rec
