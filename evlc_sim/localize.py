"""The localization pipeline on any sequence folder: decode, detect, SQPnP, compare with ground truth.

Stream: events are read in chunks that end at each ON trigger (120 Hz); the decoder's state persists
across chunks. At every ON trigger the decodes of the last ``lookback_us`` give the LED observations; the
annotation boxes of that trigger are scored for the detection rate (a box counts as detected when at least
one of its pixels decoded the box's ID in the look-back window, the paper's DR). At every frame timing
(every third ON trigger, 40 fps) the pose is estimated and compared with the interpolated GT camera pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .config import to_dict
from .decoder import DecoderConfig, TimeMapDecoder
from .detection import detect_leds
from .errors import EvlcError
from .io.sequence import Sequence
from .pose import estimate_pose


@dataclass(frozen=True)
class LocalizeConfig:
    """Pipeline parameters.

    Attributes:
        decoder: decoder parameters (``num_bits`` and ``base_period_us`` default to the sequence's).
        lookback_us: decodes older than this before an evaluation time are not used.
        continuity_weight_px_per_m: SQPnP candidate choice: reprojection error plus this times the jump
            from the previous pose.
    """

    decoder: DecoderConfig = field(default_factory=DecoderConfig)
    lookback_us: int = 25000
    continuity_weight_px_per_m: float = 0.5


def localize_sequence(seq: Sequence, cfg: LocalizeConfig | None = None, *, progress: bool = False,
                      ) -> dict[str, Any]:
    """Run the pipeline over a sequence.

    Returns:
        ``{"config", "frames": [...per frame...], "summary": {...}}`` (JSON-ready).
    """
    if cfg is None:
        cfg = LocalizeConfig(decoder=_decoder_from_meta(seq))
    cam = seq.calibration.event
    dec = TimeMapDecoder(cam.width, cam.height, cfg.decoder)
    on = seq.on_triggers_us
    if len(on) == 0:
        raise EvlcError(f"{seq.path}: no ON triggers in {seq.events.path.name}, so no evaluation times")
    frame_set = set(int(t) for t in seq.frame_times_us)
    led_map = seq.led_map
    known = set(led_map)
    ann = seq.annotations
    has_gt = seq.gt_poses is not None
    dx, dy, dt, did = [], [], [], []  # decodes kept for the look-back
    frames: list[dict[str, Any]] = []
    boxes_total = boxes_hit = 0
    decoded_ids: set[int] = set()
    prev_T = None
    t_prev = seq.events.t_first_us if seq.events.n_events else 0
    t_prev = min(t_prev, int(on[0]))
    i_prev = seq.events.index_at(t_prev)
    n_events = 0
    for k, t_k in enumerate(on):
        t_k = int(t_k)
        i_k = seq.events.index_at(t_k + 1)  # events with t <= t_k
        ev = seq.events.read(i_prev, i_k)
        i_prev = i_k
        n_events += len(ev)
        ids = dec.decode(ev)
        hit = ids >= 0
        if np.any(hit):
            dx.append(ev["x"][hit]); dy.append(ev["y"][hit]); dt.append(ev["t"][hit]); did.append(ids[hit])
        if dx:
            X, Y, T, I = (np.concatenate(a) for a in (dx, dy, dt, did))
            keep = T > t_k - cfg.lookback_us
            X, Y, T, I = X[keep], Y[keep], T[keep], I[keep]
            dx, dy, dt, did = [X], [Y], [T], [I]
        else:
            X = Y = T = I = np.zeros(0, np.int64)
        sel = np.flatnonzero(ann.frame == k) if len(ann) else np.zeros(0, np.int64)
        for b in sel:
            xtl, ytl, xbr, ybr = ann.box[b]
            m = (I == ann.led_id[b]) & (X >= np.floor(xtl)) & (X < np.ceil(xbr)) & (Y >= np.floor(ytl)) \
                & (Y < np.ceil(ybr))
            boxes_total += 1
            boxes_hit += int(np.any(m))
        if t_k not in frame_set:
            continue
        obs = detect_leds(X, Y, I, known_ids=known)
        decoded_ids.update(o.led_id for o in obs)
        res = estimate_pose(obs, led_map, cam, prev_T, cfg.continuity_weight_px_per_m)
        rec: dict[str, Any] = {"t_us": t_k, "leds": [o.led_id for o in obs], "ok": res.ok}
        if res.ok:
            prev_T = res.T_world_cam
            rec["position_m"] = [float(v) for v in res.position]
            rec["reproj_error_px"] = res.reproj_error_px
            if has_gt:
                gt = seq.gt_camera_pose(np.array([t_k]))[0][:3, 3]
                err = res.position - gt
                rec["error_m"] = float(np.linalg.norm(err))
                rec["error_l1_m"] = float(np.sum(np.abs(err)))
        else:
            rec["reason"] = res.reason
        frames.append(rec)
    errs = np.array([f["error_m"] for f in frames if "error_m" in f])
    errs_l1 = np.array([f["error_l1_m"] for f in frames if "error_l1_m" in f])
    summary = {
        "sequence": str(seq.path),
        "events": n_events,
        "frames": len(frames),
        "frames_with_pose": int(sum(f["ok"] for f in frames)),
        "leds_in_map": sorted(known),
        "leds_decoded": sorted(decoded_ids),
        "detection_rate": boxes_hit / boxes_total if boxes_total else None,
        "annotation_boxes": boxes_total,
        "position_error_median_m": float(np.median(errs)) if len(errs) else None,
        "position_error_mean_m": float(np.mean(errs)) if len(errs) else None,
        "position_error_l1_mean_m": float(np.mean(errs_l1)) if len(errs_l1) else None,
    }
    return {"config": to_dict(cfg), "frames": frames, "summary": summary}


def _decoder_from_meta(seq: Sequence) -> DecoderConfig:
    """Decoder settings from a synthetic sequence's protocol, defaults otherwise."""
    proto = ((seq.meta or {}).get("config") or {}).get("protocol") or {}
    return DecoderConfig(base_period_us=int(proto.get("base_period_us", 200)),
                         num_bits=int(proto.get("num_bits", 16)))
