"""Kernels on event streams: merging time-sorted streams."""

from __future__ import annotations

import numpy as np

from ._jit import njit


@njit
def merge_order(t_a, t_b):
    """Positions that interleave two time-sorted streams into one (ties: ``a`` first).

    Args:
        t_a: (N,) int64 sorted stamps; t_b: (M,) int64 sorted stamps.

    Returns:
        (N,) int64 and (M,) int64 output positions of the events of ``a`` and ``b``.
    """
    n = t_a.shape[0]
    m = t_b.shape[0]
    pa = np.empty(n, dtype=np.int64)
    pb = np.empty(m, dtype=np.int64)
    i = 0
    j = 0
    while i < n or j < m:
        if j >= m or (i < n and t_a[i] <= t_b[j]):
            pa[i] = i + j
            i += 1
        else:
            pb[j] = i + j
            j += 1
    return pa, pb
