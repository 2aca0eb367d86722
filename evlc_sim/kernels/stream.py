"""Kernels on event streams: merging time-sorted streams."""

from __future__ import annotations

from ._jit import njit


@njit
def merge_events(ev_a, src_a, ev_b, src_b, ev_out, src_out):
    """Merge two time-sorted EVENT_DTYPE streams and their sources (ties: ``a`` first).

    Args:
        ev_a, src_a: (N,) records and int32 sources; ev_b, src_b: (M,) likewise.
        ev_out, src_out: (N + M,) outputs.
    """
    n = ev_a.shape[0]
    m = ev_b.shape[0]
    i = 0
    j = 0
    while i < n or j < m:
        if j >= m or (i < n and ev_a[i]["t"] <= ev_b[j]["t"]):
            ev_out[i + j] = ev_a[i]
            src_out[i + j] = src_a[i]
            i += 1
        else:
            ev_out[i + j] = ev_b[j]
            src_out[i + j] = src_b[j]
            j += 1
