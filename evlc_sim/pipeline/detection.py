"""LED detection: group the decodes of a time window into LED observations.

Input: the decode events of the look-back window (pixel, ID), in sensor or motion-compensated canvas
coordinates. Steps:

1. **Vote per pixel**: a pixel that decoded several IDs keeps its most frequent one (bit errors and a
   neighbouring LED's halo lose).
2. **Cluster per ID**: pixels of one ID closer than ``link_px`` form a cluster (connected components of
   the radius graph). The cluster with the most decodes is the LED; the others are reflections or streak
   fragments that decode to the same ID, and are reported as ``n_clusters``.
3. **Robust centre**: mean shift (flat kernel of radius ``core_px``, decode-weighted) started at the
   decode-weighted median of the main cluster, so that glare streaks and halo pixels (which decode less
   often than the core and spread to one side) do not drag the centroid.
4. **Conflicts**: when the main clusters of two IDs lie within ``core_px`` of each other, the one with fewer
   than ``conflict_ratio`` of the other's decodes is dropped (a mis-decoded copy); otherwise both stay
   (two LEDs close together).

``confidence`` is the share of the ID's decodes that fall in its main cluster's core.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..kernels.detection import radius_components_kernel


@dataclass(frozen=True)
class DetectionConfig:
    """Detection parameters.

    Attributes:
        link_px: pixels of one ID closer than this join a cluster.
        core_px: radius of the mean-shift kernel of the centre.
        mean_shift_iters: mean-shift iterations (it stops earlier when it has converged).
        min_decodes: fewest decodes an LED needs.
        conflict_ratio: a weaker ID whose centre is within ``core_px`` of a stronger one is dropped when it
            has fewer than this share of the stronger's decodes.
    """

    link_px: float = 4.0
    core_px: float = 4.0
    mean_shift_iters: int = 10
    min_decodes: int = 1
    conflict_ratio: float = 0.25


@dataclass(frozen=True)
class LedObservation:
    """One LED seen in a window.

    Attributes:
        led_id: decoded ID.
        u, v: sub-pixel centre (pixel centres at integers) in the coordinates of the input decodes.
        n_pixels: distinct pixels of the main cluster.
        n_decodes: decode events of the main cluster.
        confidence: share of this ID's decodes in the main cluster's core (0..1).
        n_clusters: clusters that decoded this ID (reflections and fragments make it > 1).
    """

    led_id: int
    u: float
    v: float
    n_pixels: int
    n_decodes: int
    confidence: float
    n_clusters: int = 1


def _pixel_votes(x: np.ndarray, y: np.ndarray, ids: np.ndarray):
    """Unique (pixel, id) counts, then each pixel's winning ID: (px, py, id, count) arrays."""
    key = (y.astype(np.int64) << 20) | x.astype(np.int64)
    pairs, cnt = np.unique(np.stack([key, ids.astype(np.int64)], axis=1), axis=0, return_counts=True)
    # sort by pixel, then by count descending: the first row of every pixel is its vote winner
    order = np.lexsort((-cnt, pairs[:, 0]))
    pairs, cnt = pairs[order], cnt[order]
    first = np.ones(len(pairs), bool)
    first[1:] = pairs[1:, 0] != pairs[:-1, 0]
    pairs, cnt = pairs[first], cnt[first]
    return pairs[:, 0] & ((1 << 20) - 1), pairs[:, 0] >> 20, pairs[:, 1], cnt


def _clusters(px: np.ndarray, py: np.ndarray, link: float) -> np.ndarray:
    """Connected components of points linked within ``link`` pixels: (n,) int64 labels."""
    order = np.argsort(px, kind="stable")
    lab = np.empty(len(px), np.int64)
    radius_components_kernel(np.ascontiguousarray(px[order], np.float64),
                             np.ascontiguousarray(py[order], np.float64), float(link), lab)
    out = np.empty(len(px), np.int64)
    out[order] = order[lab]  # label = an original index of the component
    return out


def refine_centres(obs: list[LedObservation], counts: np.ndarray, cfg: DetectionConfig = DetectionConfig(),
                   min_events: int = 20) -> list[LedObservation]:
    """LED centres from the image of events: each observation's centre moved by mean shift (flat kernel of
    radius ``core_px``, event-count weighted) over ``counts``, started at its decode centre.

    The decodes of a moving blob are not centred on it, even on a motion-compensated canvas: a pixel on
    the blob's leading side sees its mean brightness rise while the blob comes on, which adds ON events
    between the LED's edges and breaks its words, so fewer pixels decode there and the decode centre
    trails the LED. The ON events themselves are centred (``docs/results.md``, "LED centres on the
    canvas"). An observation with fewer than ``min_events`` events inside the kernel keeps its centre.

    Args:
        obs: observations (:func:`detect_leds`) in the coordinates of ``counts``.
        counts: (H, W) ON-event counts per pixel over the observations' window (sensor or canvas grid).
        cfg: detection parameters (``core_px``, ``mean_shift_iters``).
        min_events: fewest events inside the kernel for a refined centre.

    Returns:
        The observations with their refined centres, in the same order.
    """
    H, W = counts.shape
    r = int(np.ceil(cfg.core_px)) + 1
    out = []
    for o in obs:
        cx, cy = int(np.floor(o.u + 0.5)), int(np.floor(o.v + 0.5))
        x0, x1 = max(cx - 2 * r, 0), min(cx + 2 * r + 1, W)
        y0, y1 = max(cy - 2 * r, 0), min(cy + 2 * r + 1, H)
        if x0 >= x1 or y0 >= y1:
            out.append(o)
            continue
        patch = counts[y0:y1, x0:x1]
        py, px = np.nonzero(patch)
        w = patch[py, px].astype(np.float64)
        px, py = (px + x0).astype(np.float64), (py + y0).astype(np.float64)
        u, v = _mean_shift(px, py, w, o.u, o.v, cfg)
        inside = (px - u) ** 2 + (py - v) ** 2 <= cfg.core_px**2
        out.append(replace(o, u=u, v=v) if w[inside].sum() >= min_events else o)
    return out


def _mean_shift(x: np.ndarray, y: np.ndarray, w: np.ndarray, u: float, v: float,
                cfg: DetectionConfig) -> tuple[float, float]:
    """Mean shift of ``(u, v)`` over weighted points with a flat kernel of radius ``core_px``."""
    for _ in range(cfg.mean_shift_iters):
        core = (x - u) ** 2 + (y - v) ** 2 <= cfg.core_px**2
        if not np.any(core) or w[core].sum() <= 0:
            break
        nu = float(np.average(x[core], weights=w[core]))
        nv = float(np.average(y[core], weights=w[core]))
        done = abs(nu - u) + abs(nv - v) < 1e-3
        u, v = nu, nv
        if done:
            break
    return u, v


def _weighted_median(v: np.ndarray, w: np.ndarray) -> float:
    o = np.argsort(v, kind="stable")
    c = np.cumsum(w[o])
    return float(v[o][np.searchsorted(c, 0.5 * c[-1])])


def detect_leds(x: np.ndarray, y: np.ndarray, ids: np.ndarray, *, known_ids: set[int] | None = None,
                cfg: DetectionConfig = DetectionConfig(), min_decodes: int | None = None,
                ) -> list[LedObservation]:
    """LED observations from the decodes of one window.

    Args:
        x, y: (D,) pixel coordinates of the decode events (integers, sensor or canvas grid).
        ids: (D,) decoded IDs (>= 0).
        known_ids: if given, IDs outside the LED map are dropped.
        cfg: detection parameters.
        min_decodes: overrides ``cfg.min_decodes``.

    Returns:
        Observations sorted by ID.
    """
    min_dec = cfg.min_decodes if min_decodes is None else min_decodes
    if len(ids) == 0:
        return []
    ids = np.asarray(ids, np.int64)
    if known_ids is not None:
        keep = np.isin(ids, np.fromiter(known_ids, np.int64, len(known_ids)))
        x, y, ids = x[keep], y[keep], ids[keep]
        if len(ids) == 0:
            return []
    total_by_id = dict(zip(*np.unique(ids, return_counts=True)))
    px, py, pid, cnt = _pixel_votes(np.asarray(x), np.asarray(y), ids)
    cands = []
    for led in np.unique(pid):
        sel = pid == led
        qx, qy, qc = px[sel].astype(np.float64), py[sel].astype(np.float64), cnt[sel].astype(np.float64)
        lab = _clusters(qx, qy, cfg.link_px)
        labels, inv = np.unique(lab, return_inverse=True)
        weight = np.bincount(inv, weights=qc)
        main = int(np.argmax(weight))
        m = inv == main
        mx, my, mc = qx[m], qy[m], qc[m]
        if mc.sum() < min_dec:
            continue
        u, v = _mean_shift(mx, my, mc, _weighted_median(mx, mc), _weighted_median(my, mc), cfg)
        core = (mx - u) ** 2 + (my - v) ** 2 <= cfg.core_px**2
        conf = float(mc[core].sum() / total_by_id[led])
        cands.append(LedObservation(int(led), u, v, int(m.sum()), int(mc.sum()), conf, len(labels)))
    # conflicts: a much weaker ID on top of a stronger one is a mis-decoded copy
    cands.sort(key=lambda o: -o.n_decodes)
    out: list[LedObservation] = []
    for o in cands:
        clash = any((o.u - p.u) ** 2 + (o.v - p.v) ** 2 <= cfg.core_px**2
                    and o.n_decodes < cfg.conflict_ratio * p.n_decodes for p in out)
        if not clash:
            out.append(o)
    return sorted(out, key=lambda o: o.led_id)
