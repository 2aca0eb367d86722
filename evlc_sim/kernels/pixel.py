"""Per-pixel event generation with exact threshold-crossing times for piecewise-constant input.

Pixel model (all in natural-log units of scene-referred illuminance, microseconds):

* input ``L = ln(E + E_dark)``, constant between input changes (LED edges, footprint updates);
* photoreceptor ``V``: first-order low-pass towards ``L``, ``dV/dt = (L - V) / tau1``, with ``tau1`` a function
  of the current input ``E`` (bandwidth grows with brightness), so after a bright LED turns off in a dim
  scene ``V`` falls slowly and OFF events come late and spread out (the IMX636 "tail");
* reference ``R`` of the change detector, reset by ``+-theta`` at each crossing (ESIM rule) and leaking
  towards ``V`` with ``tau2`` (the high-pass filter, bias_hpf; ``k2 = 1 / tau2 = 0`` disables it);
* an ON event when ``V - R`` reaches ``+theta_on``, OFF when it reaches ``-theta_off``.

Within a constant-input segment starting at ``u = 0`` with ``V0, R0``::

    V(u) = L + (V0 - L) exp(-k1 u)
    d(u) = V(u) - R(u) = a exp(-k1 u) + b exp(-k2 u)        (k2 > 0)
    d(u) = (V0 - L) exp(-k1 u) + (L - R0)                    (k2 = 0)

``d`` has at most one extremum, so the first crossing is found in closed form (``k2 = 0``) or by a
bracketed Newton iteration on one monotone piece whose ends do not depend on the window, which keeps the
result identical however a sequence is cut into windows. Refractory has two modes: ESIM's (a crossing inside
the refractory period is not emitted but still moves the reference, so the output is a subset of the output
without refractory) and the reset mode (the detector is held in reset and its reference restarts at the
photoreceptor level when the period ends). Per-crossing threshold noise and timestamp jitter are
counter-based draws.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit
from .rng import normal, uniform

# Indices into the float64 parameter vector built by evlc_sim.sensor.SensorModel.
P_E_DARK = 0
P_TAU_REF = 1
P_E_REF = 2
P_TAU_EXP = 3
P_TAU_MIN = 4
P_TAU_MAX = 5
P_K2 = 6
P_REFRACTORY = 7
P_SIGMA_THETA = 8
P_LATENCY = 9
P_LATENCY_JITTER = 10
P_MIN_THETA_FRAC = 11
P_REFR_MODE = 12
N_PARAMS = 13

#: Refractory modes: ESIM (crossings inside the period are dropped but move the reference) and RESET (the
#: detector is held in reset for the period and its reference restarts at the photoreceptor level, as in
#: IEBCS and the real pixel; the cost is then proportional to the emitted events).
REFR_ESIM = 0
REFR_RESET = 1

_NO_CROSSING = -1.0


@njit
def tau_of(E, params):
    """Photoreceptor time constant in us for scene-referred illuminance E (lux-equivalent)."""
    tau = params[P_TAU_REF] * (params[P_E_REF] / (E + params[P_E_DARK])) ** params[P_TAU_EXP]
    return min(max(tau, params[P_TAU_MIN]), params[P_TAU_MAX])


@njit
def d_coeffs(v0, r0, L, k1, k2):
    """Coefficients (a, b, k2') of d(u) for a constant-input segment (k2' nudged away from k1)."""
    if k2 == 0.0:
        return v0 - L, L - r0, 0.0
    if abs(k1 - k2) < 1e-6 * k1:
        k2 = k1 * (1.0 - 1e-6)
    a = (v0 - L) * k1 / (k1 - k2)
    return a, (v0 - r0) - a, k2


@njit
def d_eval(u, a, b, k1, k2):
    return a * math.exp(-k1 * u) + b * math.exp(-k2 * u)


@njit
def first_crossing(v0, r0, L, k1, k2, th_on, th_off):
    """First u > 0 at which d(u) reaches +th_on (polarity 1) or -th_off (polarity 0).

    Returns:
        (u, polarity); u = -1.0 when the segment never crosses.
    """
    a, b, k2 = d_coeffs(v0, r0, L, k1, k2)
    if k2 == 0.0:
        d0 = a + b
        if b >= th_on and d0 < th_on and a != 0.0:
            return -math.log((th_on - b) / a) / k1, 1
        if b <= -th_off and d0 > -th_off and a != 0.0:
            return -math.log((-th_off - b) / a) / k1, 0
        return _NO_CROSSING, 0
    if a == 0.0:
        return _NO_CROSSING, 0
    ratio = -b * k2 / (a * k1)
    if ratio <= 0.0:
        return _NO_CROSSING, 0
    ustar = -math.log(ratio) / (k1 - k2)
    if ustar <= 0.0:
        return _NO_CROSSING, 0
    dstar = d_eval(ustar, a, b, k1, k2)
    if dstar >= th_on:
        level = th_on
        pol = 1
    elif dstar <= -th_off:
        level = -th_off
        pol = 0
    else:
        return _NO_CROSSING, 0
    # Bracketed Newton on [0, ustar]; f = d - level changes sign there and is monotone.
    lo = 0.0
    hi = ustar
    f_lo = d_eval(0.0, a, b, k1, k2) - level
    arg = (level - b) / a
    u = -math.log(arg) / k1 if 0.0 < arg < 1.0 else 0.5 * ustar
    if not (lo < u < hi):
        u = 0.5 * (lo + hi)
    for _ in range(100):
        e1 = math.exp(-k1 * u)
        e2 = math.exp(-k2 * u)
        f = a * e1 + b * e2 - level
        if f == 0.0:
            return u, pol
        if (f < 0.0) == (f_lo < 0.0):
            lo = u
            f_lo = f
        else:
            hi = u
        fp = -a * k1 * e1 - b * k2 * e2
        un = u - f / fp if fp != 0.0 else 0.5 * (lo + hi)
        if not (lo < un < hi):
            un = 0.5 * (lo + hi)
        if abs(un - u) <= 1e-6:
            return un, pol
        u = un
    return u, pol


@njit
def advance_state(v0, r0, L, k1, k2, u):
    """(V, R) after u microseconds of constant input."""
    a, b, k2n = d_coeffs(v0, r0, L, k1, k2)
    v = L + (v0 - L) * math.exp(-k1 * u)
    return v, v - d_eval(u, a, b, k1, k2n)


@njit
def _draw_thresholds(i, n, th_on_px, th_off_px, params, key):
    sig = params[P_SIGMA_THETA]
    lo = params[P_MIN_THETA_FRAC]
    if sig == 0.0:
        return th_on_px[i], th_off_px[i]
    u1 = max(uniform(key, np.uint64(2 * i), np.uint64(n)), 1e-300)
    u2 = uniform(key, np.uint64(2 * i + 1), np.uint64(n))
    rad = math.sqrt(-2.0 * math.log(u1))
    f_on = max(lo, 1.0 + sig * rad * math.cos(2.0 * math.pi * u2))
    f_off = max(lo, 1.0 + sig * rad * math.sin(2.0 * math.pi * u2))
    return th_on_px[i] * f_on, th_off_px[i] * f_off


@njit
def pixel_window_kernel(
    pix, e_scene, cptr, cled, cw, eptr, et, elev, led_level0, led_source, t0, t1,
    st_t, st_v, st_r, st_L, st_k1, st_last, st_n, st_thon, st_thoff,
    th_on_px, th_off_px, params, key, start,
    out_t, out_pix, out_p, out_src, n_out, settled,
):
    """Advance every listed pixel from its stored state to ``t1`` and write its events.

    Args:
        pix: (K,) int64 flat pixel indices (row * width + col) to process.
        e_scene: (K,) float64 scene illuminance of each pixel in this interval (lux-equivalent).
        cptr, cled, cw: CSR of LED contributions per listed pixel: (K+1,) int64 offsets, (nnz,) int64 LED
            indices, (nnz,) float64 illuminance added when that LED is on.
        eptr, et, elev: CSR of LED edges in ``[t0, t1)``: (J+1,) offsets, (M,) float64 times (us),
            (M,) uint8 levels after each edge.
        led_level0: (J,) uint8 LED levels at ``t0``.
        led_source: (J,) int32 ground-truth source tag of each LED (its ID).
        t0, t1: interval start and (exclusive) end in microseconds.
        st_*: (H*W,) per-pixel state, updated in place (``st_t`` NaN = never touched).
        th_on_px, th_off_px: (H*W,) fixed-pattern thresholds (log units).
        params: (N_PARAMS,) float64 model parameters.
        key: uint64 key of the counter-based draws.
        start: index into ``pix`` to resume from.
        out_t, out_pix, out_p, out_src: output buffers (int64 stamp us, int64 pixel, uint8, int32).
        n_out: number of events already in the buffers.
        settled: (K,) bool, set True where no crossing is pending after ``t1``.

    Returns:
        (n_out, next): events in the buffers and the index of the first unprocessed pixel (``K`` when
        all are done; less when the buffers filled, in which case that pixel's state is untouched).
    """
    cap = out_t.shape[0]
    k2 = params[P_K2]
    refr = params[P_REFRACTORY]
    reset_mode = params[P_REFR_MODE] == REFR_RESET
    lat = params[P_LATENCY]
    jit = params[P_LATENCY_JITTER]
    dark = params[P_E_DARK]
    npix_total = np.uint64(st_t.shape[0])
    cursor = np.empty(64, dtype=np.int64)
    level = np.empty(64, dtype=np.uint8)
    for k in range(start, pix.shape[0]):
        i = pix[k]
        c0 = cptr[k]
        nc = cptr[k + 1] - c0
        # Snapshot for roll-back if the buffers fill while processing this pixel.
        s_t = st_t[i]; s_v = st_v[i]; s_r = st_r[i]; s_L = st_L[i]; s_k1 = st_k1[i]
        s_last = st_last[i]; s_n = st_n[i]; s_on = st_thon[i]; s_off = st_thoff[i]
        n_start = n_out
        E = e_scene[k]
        src = np.int32(-1)
        wmax = 0.0
        for c in range(nc):
            j = cled[c0 + c]
            cursor[c] = eptr[j]
            level[c] = led_level0[j]
            if level[c]:
                E += cw[c0 + c]
            if cw[c0 + c] > wmax:
                wmax = cw[c0 + c]
                src = led_source[j]
        # One LED (the common case): the input takes two values, computed once.
        if nc == 1:
            e_off = e_scene[k]
            e_on = e_off + cw[c0]
            L_off = math.log(e_off + dark)
            L_on = math.log(e_on + dark)
            k1_off = 1.0 / tau_of(e_off, params)
            k1_on = 1.0 / tau_of(e_on, params)
            L = L_on if level[0] else L_off
            k1 = k1_on if level[0] else k1_off
        else:
            L_off = L_on = k1_off = k1_on = 0.0
            L = math.log(E + dark)
            k1 = 1.0 / tau_of(E, params)
        if math.isnan(st_t[i]):
            st_t[i] = t0; st_v[i] = L; st_r[i] = L; st_L[i] = L; st_k1[i] = k1
            st_last[i] = -1e300
            st_thon[i], st_thoff[i] = _draw_thresholds(i, st_n[i], th_on_px, th_off_px, params, key)
        elif L != st_L[i] or k1 != st_k1[i]:
            v, r = advance_state(st_v[i], st_r[i], st_L[i], st_k1[i], k2, t0 - st_t[i])
            st_t[i] = t0; st_v[i] = v; st_r[i] = r; st_L[i] = L; st_k1[i] = k1
        overflow = False
        while True:
            # Next input change among this pixel's LEDs.
            te = t1
            cn = -1
            for c in range(nc):
                j = cled[c0 + c]
                if cursor[c] < eptr[j + 1] and et[cursor[c]] < te:
                    te = et[cursor[c]]
                    cn = c
            # Crossings of the constant-input segment before te.
            while True:
                if reset_mode and st_t[i] < st_last[i] + refr:
                    t_rel = st_last[i] + refr  # end of the reset: the reference restarts at V
                    if t_rel >= te:
                        break
                    v, r = advance_state(st_v[i], st_r[i], st_L[i], st_k1[i], k2, t_rel - st_t[i])
                    st_t[i] = t_rel; st_v[i] = v; st_r[i] = v
                u, pol = first_crossing(st_v[i], st_r[i], st_L[i], st_k1[i], k2, st_thon[i], st_thoff[i])
                if u < 0.0 or st_t[i] + u >= te:
                    break
                tc = st_t[i] + u
                vc = st_L[i] + (st_v[i] - st_L[i]) * math.exp(-st_k1[i] * u)
                n = st_n[i]
                st_n[i] = n + 1
                if tc - st_last[i] >= refr:
                    if n_out >= cap:
                        overflow = True
                        break
                    stamp = tc + lat
                    if jit > 0.0:
                        stamp += jit * normal(key, npix_total * np.uint64(2) + np.uint64(i), np.uint64(n))
                    if stamp < tc:
                        stamp = tc
                    out_t[n_out] = np.int64(math.floor(stamp))
                    out_pix[n_out] = i
                    out_p[n_out] = pol
                    out_src[n_out] = src
                    n_out += 1
                    st_last[i] = tc
                st_t[i] = tc
                st_v[i] = vc
                st_r[i] = vc
                st_thon[i], st_thoff[i] = _draw_thresholds(i, n + 1, th_on_px, th_off_px, params, key)
            if overflow or cn < 0:
                break
            # Apply the input change at te.
            j = cled[c0 + cn]
            lev = elev[cursor[cn]]
            cursor[cn] += 1
            if lev != level[cn]:
                level[cn] = lev
                if nc == 1:
                    L = L_on if lev else L_off
                    k1 = k1_on if lev else k1_off
                else:
                    E = e_scene[k]
                    for c in range(nc):
                        if level[c]:
                            E += cw[c0 + c]
                    L = math.log(E + dark)
                    k1 = 1.0 / tau_of(E, params)
                v, r = advance_state(st_v[i], st_r[i], st_L[i], st_k1[i], k2, te - st_t[i])
                st_t[i] = te; st_v[i] = v; st_r[i] = r; st_L[i] = L; st_k1[i] = k1
        if overflow:
            st_t[i] = s_t; st_v[i] = s_v; st_r[i] = s_r; st_L[i] = s_L; st_k1[i] = s_k1
            st_last[i] = s_last; st_n[i] = s_n; st_thon[i] = s_on; st_thoff[i] = s_off
            return n_start, k
        blind = reset_mode and st_t[i] < st_last[i] + refr
        if blind:
            settled[k] = False
        else:
            u, pol = first_crossing(st_v[i], st_r[i], st_L[i], st_k1[i], k2, st_thon[i], st_thoff[i])
            settled[k] = u < 0.0
    return n_out, pix.shape[0]
