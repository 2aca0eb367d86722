"""Prophesee EVT 3.0 and EVT 2.0 word codecs (numba state machines over preallocated buffers).

Decoders take a slice of the word stream and a small int64 state vector that carries everything a
decoder needs between words (time base, wrap count, current row, vector base), so a file is decoded in
chunks of any size and decoding may restart at any chunk boundary whose state was saved.

EVT 3.0 (16-bit words, type in bits 15..12): ADDR_Y 0x0, EM_Y 0x1, ADDR_X 0x2, VECT_BASE_X 0x3, VECT_12 0x4,
VECT_8 0x5, TIME_LOW 0x6, CONTINUED_4 0x7, TIME_HIGH 0x8, EXT_TRIGGER 0xA, IMU 0xD, OTHERS 0xE,
CONTINUED_12 0xF. Time = wraps * 2^24 + (high << 12) + low in microseconds; a wrap is counted when TIME_HIGH
drops by at least (4095 - 10) steps (OpenEB's loop threshold), so smaller drops are out-of-order stamps.

EVT 2.0 (32-bit words, type in bits 31..28): CD_OFF 0x0, CD_ON 0x1 (y 10..0, x 21..11, ts_lsb 27..22),
TIME_HIGH 0x8 (ts bits 33..6), EXT_TRIGGER 0xA (value bit 0, id 12..8, ts_lsb 27..22).
"""

from __future__ import annotations

import numpy as np

from ._jit import njit

# EVT3 decoder state slots.
S3_TH, S3_TL, S3_LOOPS, S3_Y, S3_BASE_X, S3_VPOL, S3_IS_CD, S3_HAVE_TH, S3_BAD_XY, S3_UNKNOWN, S3_SKIPPED = range(11)
# EVT2 decoder state slots.
S2_TH, S2_LOOPS, S2_HAVE_TH, S2_BAD_XY, S2_UNKNOWN, S2_SKIPPED = range(6)
STATE_LEN = 12

EVT3_MAX_TH = 4095
EVT3_LOOP_THRESHOLD = 10
EVT2_MAX_TH = (1 << 28) - 1
EVT2_LOOP_THRESHOLD = 10


def new_state() -> np.ndarray:
    """A fresh decoder state (also for the encoders)."""
    s = np.zeros(STATE_LEN, np.int64)
    return s


@njit
def decode_evt3(words, start, stop, state, width, height, out, tt, tv, tid):
    """Decode EVT 3.0 words ``words[start:stop]`` into preallocated outputs.

    Args:
        words: (W,) uint16 word stream.
        start, stop: word range to decode.
        state: (STATE_LEN,) int64 decoder state, updated in place.
        width, height: events outside the sensor are dropped and counted in ``state[S3_BAD_XY]``.
        out: (C,) structured event output (``EVENT_DTYPE``).
        tt, tv, tid: (D,) int64, uint8, uint8 trigger outputs (time, value, channel id).

    Returns:
        (next word index, events written, triggers written). Decoding stops early, at a word boundary,
        when fewer than 12 event slots or 1 trigger slot are left.
    """
    cap = out.shape[0]
    tcap = tt.shape[0]
    n = 0
    m = 0
    th = state[S3_TH]
    tl = state[S3_TL]
    loops = state[S3_LOOPS]
    y = state[S3_Y]
    base_x = state[S3_BASE_X]
    vpol = state[S3_VPOL]
    is_cd = state[S3_IS_CD]
    have_th = state[S3_HAVE_TH]
    bad = state[S3_BAD_XY]
    unknown = state[S3_UNKNOWN]
    skipped = state[S3_SKIPPED]
    i = start
    while i < stop:
        if n + 12 > cap or m + 1 > tcap:
            break
        w = np.int64(words[i])
        typ = w >> 12
        if have_th == 0 and typ != 0x8:
            skipped += 1
        elif typ == 0x6:
            tl = w & 0xFFF
        elif typ == 0x2:
            if is_cd == 1:
                x = w & 0x7FF
                if x < width and y < height:
                    out[n]['x'] = x
                    out[n]['y'] = y
                    out[n]['t'] = (loops << 24) + (th << 12) + tl
                    out[n]['p'] = (w >> 11) & 1
                    n += 1
                else:
                    bad += 1
        elif typ == 0x0:
            y = w & 0x7FF
            is_cd = 1
        elif typ == 0x8:
            new_th = w & 0xFFF
            if have_th == 1 and new_th < th and th - new_th >= EVT3_MAX_TH - EVT3_LOOP_THRESHOLD:
                loops += 1
            th = new_th
            tl = 0
            have_th = 1
        elif typ == 0x1:
            y = w & 0x7FF
            is_cd = 0
        elif typ == 0x3:
            base_x = w & 0x7FF
            vpol = (w >> 11) & 1
        elif typ == 0x4 or typ == 0x5:
            nb = 12 if typ == 0x4 else 8
            if is_cd == 1:
                tcur = (loops << 24) + (th << 12) + tl
                for b in range(nb):
                    if (w >> b) & 1:
                        x = base_x + b
                        if x < width and y < height:
                            out[n]['x'] = x
                            out[n]['y'] = y
                            out[n]['t'] = tcur
                            out[n]['p'] = vpol
                            n += 1
                        else:
                            bad += 1
            base_x += nb
        elif typ == 0xA:
            tt[m] = (loops << 24) + (th << 12) + tl
            tv[m] = w & 1
            tid[m] = (w >> 8) & 0xF
            m += 1
        elif typ == 0x7 or typ == 0xD or typ == 0xE or typ == 0xF:
            pass
        else:
            unknown += 1
        i += 1
    state[S3_TH] = th
    state[S3_TL] = tl
    state[S3_LOOPS] = loops
    state[S3_Y] = y
    state[S3_BASE_X] = base_x
    state[S3_VPOL] = vpol
    state[S3_IS_CD] = is_cd
    state[S3_HAVE_TH] = have_th
    state[S3_BAD_XY] = bad
    state[S3_UNKNOWN] = unknown
    state[S3_SKIPPED] = skipped
    return i, n, m


@njit
def decode_evt2(words, start, stop, state, width, height, out, tt, tv, tid):
    """Decode EVT 2.0 words ``words[start:stop]`` (uint32); same outputs and return as :func:`decode_evt3`."""
    cap = out.shape[0]
    tcap = tt.shape[0]
    n = 0
    m = 0
    th = state[S2_TH]
    loops = state[S2_LOOPS]
    have_th = state[S2_HAVE_TH]
    bad = state[S2_BAD_XY]
    unknown = state[S2_UNKNOWN]
    skipped = state[S2_SKIPPED]
    i = start
    while i < stop:
        if n + 1 > cap or m + 1 > tcap:
            break
        w = np.int64(words[i])
        typ = w >> 28
        if typ == 0x8:
            new_th = w & 0x0FFFFFFF
            if have_th == 1 and new_th < th and th - new_th >= EVT2_MAX_TH - EVT2_LOOP_THRESHOLD:
                loops += 1
            th = new_th
            have_th = 1
        elif have_th == 0:
            skipped += 1
        elif typ == 0x0 or typ == 0x1:
            x = (w >> 11) & 0x7FF
            y = w & 0x7FF
            if x < width and y < height:
                out[n]['x'] = x
                out[n]['y'] = y
                out[n]['t'] = (loops << 34) + (th << 6) + ((w >> 22) & 0x3F)
                out[n]['p'] = typ
                n += 1
            else:
                bad += 1
        elif typ == 0xA:
            tt[m] = (loops << 34) + (th << 6) + ((w >> 22) & 0x3F)
            tv[m] = w & 1
            tid[m] = (w >> 8) & 0x1F
            m += 1
        elif typ == 0xD or typ == 0xE or typ == 0xF:
            pass
        else:
            unknown += 1
        i += 1
    state[S2_TH] = th
    state[S2_LOOPS] = loops
    state[S2_HAVE_TH] = have_th
    state[S2_BAD_XY] = bad
    state[S2_UNKNOWN] = unknown
    state[S2_SKIPPED] = skipped
    return i, n, m


# Encoder state slots (shared by both encoders): absolute time-high counter already emitted (-1 = none),
# last TIME_LOW (EVT3), last row (EVT3), next trigger to emit.
E_TH, E_TL, E_Y, E_TRIG = range(4)


def new_encoder_state() -> np.ndarray:
    """A fresh encoder state."""
    s = np.zeros(STATE_LEN, np.int64)
    s[E_TH] = -1
    s[E_TL] = -1
    s[E_Y] = -1
    return s


@njit
def _evt3_time(t, state, out, k):
    """Emit TIME_HIGH steps (every intermediate one going forward) and TIME_LOW to reach ``t``."""
    th_abs = t >> 12
    if th_abs != state[E_TH]:
        if th_abs > state[E_TH]:
            a = state[E_TH] + 1
        else:
            a = th_abs  # a backwards stamp: one step back
        for v in range(a, th_abs + 1):
            out[k] = 0x8000 | (v & 0xFFF)
            k += 1
        state[E_TH] = th_abs
        state[E_TL] = -1
    tl = t & 0xFFF
    if tl != state[E_TL]:
        out[k] = 0x6000 | tl
        k += 1
        state[E_TL] = tl
    return k


@njit
def encode_evt3(x, y, t, p, trig_t, trig_v, trig_id, state, out, flush):
    """Encode events (arrival order) and triggers (time order) as EVT 3.0 words.

    Triggers are written before the first event later than them. Events that share ``t``, ``y`` and
    ``p`` and whose ``x`` increases within 32 columns are written as VECT_BASE_X + VECT_12 / VECT_8 words.

    Args:
        x, y, t, p: (N,) event fields.
        trig_t, trig_v, trig_id: (M,) trigger times, values and channel ids (all triggers of the file;
            ``state[E_TRIG]`` says how many are already written).
        state: encoder state (:func:`new_encoder_state`), updated in place.
        out: (C,) uint16 output, with ``C >= 8 * N + 3 * M + (t span) / 4096 + 16``.
        flush: also write the triggers after the last event.

    Returns:
        Number of words written.
    """
    k = 0
    j = state[E_TRIG]
    ntr = trig_t.shape[0]
    n = t.shape[0]
    i = 0
    while i < n:
        ti = t[i]
        while j < ntr and trig_t[j] <= ti:
            k = _evt3_time(trig_t[j], state, out, k)
            out[k] = 0xA000 | ((trig_id[j] & 0xF) << 8) | (trig_v[j] & 1)
            k += 1
            j += 1
        k = _evt3_time(ti, state, out, k)
        if y[i] != state[E_Y]:
            out[k] = 0x0000 | y[i]
            k += 1
            state[E_Y] = y[i]
        # Longest run of same (t, y, p) with increasing x within 32 columns of x[i].
        r = i
        while (r + 1 < n and t[r + 1] == ti and y[r + 1] == y[i] and p[r + 1] == p[i]
               and x[r + 1] > x[r] and x[r + 1] - x[i] < 32):
            r += 1
        if r == i:
            out[k] = 0x2000 | (np.int64(p[i]) << 11) | x[i]
            k += 1
        else:
            base = np.int64(x[i])
            out[k] = 0x3000 | (np.int64(p[i]) << 11) | base
            k += 1
            q = i
            last = np.int64(x[r])
            while base <= last:
                width = 12 if last - base + 1 > 8 else 8
                mask = 0
                while q <= r and x[q] < base + width:
                    mask |= 1 << (x[q] - base)
                    q += 1
                out[k] = (0x4000 if width == 12 else 0x5000) | mask
                k += 1
                base += width
        i = r + 1
    if flush:
        while j < ntr:
            k = _evt3_time(trig_t[j], state, out, k)
            out[k] = 0xA000 | ((trig_id[j] & 0xF) << 8) | (trig_v[j] & 1)
            k += 1
            j += 1
    state[E_TRIG] = j
    return k


@njit
def _evt2_time(t, state, out, k):
    th_abs = t >> 6
    if th_abs != state[E_TH]:
        out[k] = np.uint32(0x80000000) | np.uint32(th_abs & 0x0FFFFFFF)
        k += 1
        state[E_TH] = th_abs
    return k


@njit
def encode_evt2(x, y, t, p, trig_t, trig_v, trig_id, state, out, flush):
    """Encode events and triggers as EVT 2.0 words (same arguments as :func:`encode_evt3`, ``out`` uint32
    with ``C >= 2 * N + 2 * M + 1``)."""
    k = 0
    j = state[E_TRIG]
    ntr = trig_t.shape[0]
    for i in range(t.shape[0]):
        while j < ntr and trig_t[j] <= t[i]:
            k = _evt2_time(trig_t[j], state, out, k)
            out[k] = (np.uint32(0xA) << 28) | np.uint32((trig_t[j] & 0x3F) << 22) \
                | np.uint32((trig_id[j] & 0x1F) << 8) | np.uint32(trig_v[j] & 1)
            k += 1
            j += 1
        k = _evt2_time(t[i], state, out, k)
        out[k] = (np.uint32(p[i] & 1) << 28) | np.uint32((t[i] & 0x3F) << 22) | (np.uint32(x[i]) << 11) \
            | np.uint32(y[i])
        k += 1
    if flush:
        while j < ntr:
            k = _evt2_time(trig_t[j], state, out, k)
            out[k] = (np.uint32(0xA) << 28) | np.uint32((trig_t[j] & 0x3F) << 22) \
                | np.uint32((trig_id[j] & 0x1F) << 8) | np.uint32(trig_v[j] & 1)
            k += 1
            j += 1
    state[E_TRIG] = j
    return k


@njit
def running_max_index(t, t_max, t0_us, next_ms, base, out):
    """One pass of the millisecond index over timestamps in arrival order.

    Args:
        t: (N,) int64 timestamps.
        t_max: running maximum before this chunk.
        t0_us: time of index entry 0.
        next_ms: first index entry not yet written.
        base: global index of ``t[0]``.
        out: (K,) uint64 output for entries ``next_ms, next_ms + 1, ...`` (large enough for every entry up
            to the chunk's maximum).

    Returns:
        (new running maximum, events below the running maximum, new next_ms, entries written).
    """
    n_back = 0
    k = 0
    for i in range(t.shape[0]):
        v = t[i]
        if v < t_max:
            n_back += 1
            continue
        t_max = v
        last = (t_max - t0_us) // 1000
        while next_ms <= last:  # (a `while t0 + 1000 * next_ms <= t_max` form crashed numba 0.68 / llvmlite 0.50)
            out[k] = base + i
            k += 1
            next_ms += 1
    return t_max, n_back, next_ms, k
