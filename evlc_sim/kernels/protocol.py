"""Kernel of the interval-protocol transmitters: every LED's edges in a window, in one call."""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit
from .rng import normal


@njit
def bank_edges(offsets, periods, phases, rates, led_ids, jitter_us, jitter_key, base_us, t0, t1, eptr, out_t,
               out_lev):
    """Edges of all transmitters in ``[t0, t1)`` as a CSR (the vectorised ``Transmitter.edges``).

    Args:
        offsets: (J, E) int64 nominal edge offsets of each LED's word (rising, falling, ...).
        periods: (J,) int64 word durations (us); phases: (J,) float64 first rising edge of word 0 (us).
        rates: (J,) float64 clock rates (1 + drift); led_ids: (J,) int64 jitter streams.
        jitter_us: edge jitter sigma (us); jitter_key: uint64 key of the jitter draws.
        base_us: base period p (us); jitter is clipped at min(3 sigma, p / 4) so edges never swap.
        t0, t1: the window (us).
        eptr: (J+1,) int64 output offsets; out_t: (cap,) float64 edge times; out_lev: (cap,) uint8 levels.

    Returns:
        Number of edges written, or -1 if ``cap`` is too small.
    """
    n_led, n_per = offsets.shape
    cap = out_t.shape[0]
    margin = 6.0 * jitter_us + 1.0
    lim = min(3.0, base_us / (4.0 * jitter_us)) if jitter_us > 0.0 else 3.0
    n = 0
    eptr[0] = 0
    for j in range(n_led):
        rate = rates[j]
        period = periods[j]
        w0 = int(math.floor(((t0 - margin - phases[j]) / rate) / period))
        w1 = int(math.floor(((t1 + margin - phases[j]) / rate) / period)) + 1
        for w in range(w0, w1):
            for e in range(n_per):
                tau = w * period + offsets[j, e]
                t = phases[j] + tau * rate
                if jitter_us > 0.0:
                    # (through int64: a word before the phase has a negative index, wrapped as in numba)
                    g = normal(jitter_key, np.uint64(led_ids[j]), np.uint64(np.int64(w * n_per + e)))
                    t += min(max(g, -lim), lim) * jitter_us
                if t0 <= t < t1:
                    if n >= cap:
                        return -1
                    out_t[n] = t
                    out_lev[n] = 1 if e % 2 == 0 else 0
                    n += 1
        eptr[j + 1] = n
    return n
