"""Time-map decoder kernel for the interval protocol (per-pixel state, ON events only).

The per-pixel state is one (2,) int64 row: ``state[i, 0]`` is the time map (last blink, us) and
``state[i, 1]`` packs the word being received, ``candidate << NBITS_SHIFT | bits_seen``, so that one event
touches one 16-byte row (one cache line) instead of three arrays. The kernel reads the structured event
array directly (no field copies) and writes only the events that complete a word.
"""

from __future__ import annotations

import numpy as np

from ._jit import njit

NO_ID = -1
#: Symbol code of an interval that is none of the three symbols (the word is reset); 0, 1, 2 as in
#: :mod:`evlc_sim.sim.protocol`.
SYMBOL_INVALID = -1
#: Low bits of ``state[:, 1]`` that hold the bit count; the candidate ID sits above them.
NBITS_SHIFT = 7
NBITS_MASK = (1 << NBITS_SHIFT) - 1
#: Bits kept in the candidate (the protocol allows 32; more bits are counted but not stored).
MAX_STORED_BITS = 40
#: Time-map value of a pixel that has not blinked yet (far in the past, no overflow on subtraction).
NEVER_US = np.iinfo(np.int64).min // 2
#: Histogram length of "bits seen between two start symbols" (for word-length detection).
HIST_LEN = 65


@njit
def timemap_decode_kernel(ev, width, state, base_us, tol_us, gate_us, num_bits, out_idx, out_id, hist,
                          sym_idx, sym):
    """Decode a time-sorted event chunk, updating per-pixel state in place.

    A pixel's ON event starts a new blink when ``t - state[i, 0] > gate_us`` (the time-map update);
    the interval to the previous blink is then classified with open windows ``k * base_us +- tol_us``:
    k = 2 is a '0', k = 3 a '1' (bit ``bits_seen`` set, LSB first), k = 4 the start symbol, which emits
    the candidate when exactly ``num_bits`` bits were seen and adds one to ``hist[bits_seen]``;
    anything else resets the word. OFF events, and events outside the canvas, are skipped.

    Args:
        ev: (N,) structured events with fields x (u2), y (u2), t (i8, us), p (u1), time-sorted.
        width: canvas width (flat pixel index = y * width + x).
        state: (H*W, 2) int64 per-pixel state (see the module docstring), updated in place.
        base_us, tol_us, gate_us: base period, tolerance and time-map gate in microseconds.
        num_bits: word length.
        out_idx: (>= N,) int64 output: indices (into ``ev``) of the events that complete a word.
        out_id: (>= N,) int64 output: the IDs decoded at those events.
        hist: (HIST_LEN,) int64 counts of bits seen at each start symbol, updated in place.
        sym_idx: (>= N,) int64 output, or (0,) to record no symbols: the index of every event that starts a
            new blink (after the first of its pixel).
        sym: (like ``sym_idx``) int8 output: the symbol its interval classified (0, 1, 2 = start, or
            :data:`SYMBOL_INVALID`).

    Returns:
        ``(decodes, symbols)``: the numbers written to ``out_idx`` / ``out_id`` and to ``sym_idx`` / ``sym``.
    """
    lo2 = 2 * base_us - tol_us
    hi2 = 2 * base_us + tol_us
    lo3 = 3 * base_us - tol_us
    hi3 = 3 * base_us + tol_us
    lo4 = 4 * base_us - tol_us
    hi4 = 4 * base_us + tol_us
    m = 0
    ms = 0
    record = sym_idx.shape[0] > 0
    n_pix = state.shape[0]
    for k in range(ev.shape[0]):
        e = ev[k]
        if e["p"] == 0:
            continue
        if e["x"] >= width:
            continue
        i = np.int64(e["y"]) * width + np.int64(e["x"])
        if i >= n_pix:
            continue
        t = e["t"]
        dt = t - state[i, 0]
        if dt <= gate_us:
            continue
        first = state[i, 0] == NEVER_US
        state[i, 0] = t
        s = state[i, 1]
        n = s & NBITS_MASK
        c = s >> NBITS_SHIFT
        code = SYMBOL_INVALID
        if lo2 < dt < hi2:
            n += 1
            code = 0
        elif lo3 < dt < hi3:
            if n < MAX_STORED_BITS:
                c |= np.int64(1) << n
            n += 1
            code = 1
        elif lo4 < dt < hi4:
            hist[min(n, HIST_LEN - 1)] += 1
            if n == num_bits:
                out_idx[m] = k
                out_id[m] = c
                m += 1
            n = 0
            c = 0
            code = 2
        else:
            n = 0
            c = 0
        if record and not first:
            sym_idx[ms] = k
            sym[ms] = code
            ms += 1
        if n > HIST_LEN - 1:
            n = HIST_LEN - 1
        state[i, 1] = (c << NBITS_SHIFT) | n
    return m, ms


@njit
def active_pixels_kernel(state, t_min_us, out):
    """Flat indices of the pixels whose time map is at or after ``t_min_us``; returns their count."""
    m = 0
    for i in range(state.shape[0]):
        if state[i, 0] >= t_min_us:
            out[m] = i
            m += 1
    return m
