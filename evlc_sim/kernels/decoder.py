"""Time-map decoder kernel for the interval protocol (per-pixel state, ON events only)."""

from __future__ import annotations

import numpy as np

from ._jit import njit

NO_ID = -1


@njit
def timemap_decode_kernel(x, y, t, p, width, last_t, nbits_seen, cand, base_us, tol_us, gate_us,
                          num_bits, out_id):
    """Decode a time-sorted event chunk, updating per-pixel state in place.

    A pixel's ON event starts a new blink when ``t - last_t > gate_us`` (the time-map update); the
    interval to the previous blink is then classified with open windows ``k * base_us +- tol_us``:
    k = 2 is a '0', k = 3 a '1' (bit ``nbits_seen`` set, LSB first), k = 4 the start symbol, which emits
    the candidate when exactly ``num_bits`` bits were seen; anything else resets the word.

    Args:
        x, y: (N,) uint16 pixel coordinates; t: (N,) int64 us; p: (N,) uint8 polarity.
        width: sensor width (flat pixel index = y * width + x).
        last_t: (H*W,) int64 last blink time per pixel.
        nbits_seen: (H*W,) int32 bits received since the last start.
        cand: (H*W,) int64 bits received so far.
        base_us, tol_us, gate_us: base period, tolerance and time-map gate in microseconds.
        num_bits: word length.
        out_id: (N,) int64 output: the decoded ID at events that complete a word, else -1.
    """
    lo2 = 2 * base_us - tol_us
    hi2 = 2 * base_us + tol_us
    lo3 = 3 * base_us - tol_us
    hi3 = 3 * base_us + tol_us
    lo4 = 4 * base_us - tol_us
    hi4 = 4 * base_us + tol_us
    for k in range(t.shape[0]):
        out_id[k] = NO_ID
        if p[k] == 0:
            continue
        i = np.int64(y[k]) * width + np.int64(x[k])
        dt = t[k] - last_t[i]
        if dt <= gate_us:
            continue
        last_t[i] = t[k]
        if lo2 < dt < hi2:
            nbits_seen[i] += 1
        elif lo3 < dt < hi3:
            if nbits_seen[i] < 63:
                cand[i] |= np.int64(1) << nbits_seen[i]
            nbits_seen[i] += 1
        elif lo4 < dt < hi4:
            if nbits_seen[i] == num_bits:
                out_id[k] = cand[i]
            nbits_seen[i] = 0
            cand[i] = 0
        else:
            nbits_seen[i] = 0
            cand[i] = 0
        if nbits_seen[i] > 64:
            nbits_seen[i] = 64
