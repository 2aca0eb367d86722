"""LED detection kernel: connected components of points linked within a radius (union-find sweep)."""

from __future__ import annotations

import numpy as np

from ._jit import njit


@njit
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit
def radius_components_kernel(px, py, link, out):
    """Label points so that points closer than ``link`` share a label (transitively).

    Args:
        px, py: (N,) float64 coordinates, sorted by ``px``.
        link: linking radius (same units).
        out: (N,) int64 output labels (the smallest index of each component).
    """
    n = px.shape[0]
    parent = np.arange(n)
    l2 = link * link
    for i in range(n):
        j = i + 1
        while j < n and px[j] - px[i] <= link:
            dy = py[j] - py[i]
            dx = px[j] - px[i]
            if dx * dx + dy * dy <= l2:
                ri = _find(parent, i)
                rj = _find(parent, j)
                if ri != rj:
                    if ri < rj:
                        parent[rj] = ri
                    else:
                        parent[ri] = rj
            j += 1
    for i in range(n):
        out[i] = _find(parent, i)
