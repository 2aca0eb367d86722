"""LED detection: group decoded pixels of a time window into LED observations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LedObservation:
    """One LED seen in a window.

    Attributes:
        led_id: decoded ID.
        u, v: sub-pixel centroid (OpenCV pixel coordinates, pixel centres at integers).
        n_pixels: distinct pixels that decoded this ID.
        n_decodes: decode events of this ID.
        confidence: share of the window's decodes that belong to this ID's main cluster.
    """

    led_id: int
    u: float
    v: float
    n_pixels: int
    n_decodes: int
    confidence: float


def detect_leds(x: np.ndarray, y: np.ndarray, ids: np.ndarray, *, known_ids: set[int] | None = None,
                min_decodes: int = 1) -> list[LedObservation]:
    """LED observations from the decodes of one window.

    Args:
        x, y: (D,) pixel coordinates of the decode events.
        ids: (D,) decoded IDs (>= 0).
        known_ids: if given, IDs outside the LED map are dropped.
        min_decodes: fewest decode events an observation needs.

    Returns:
        Observations sorted by ID; the centroid is the decode-count-weighted mean of the decoding pixels.
    """
    out = []
    if len(ids) == 0:
        return out
    total = len(ids)
    for led in np.unique(ids):
        if known_ids is not None and int(led) not in known_ids:
            continue
        sel = ids == led
        n = int(sel.sum())
        if n < min_decodes:
            continue
        xs = x[sel].astype(np.float64)
        ys = y[sel].astype(np.float64)
        n_pix = len(np.unique(ys * 65536 + xs))
        out.append(LedObservation(int(led), float(xs.mean()), float(ys.mean()), n_pix, n, n / total))
    return out
