"""Kernel of the LED footprint: the pixels one LED lights and the illuminance it adds (PSF + halo + rays).

It computes what ``footprint`` of ``tests/reference.py`` defines with its ``psf_weights``
(the NumPy reference the tests compare it with): the Gaussian core integrated over each pixel (separable,
so one erf pair per column and per row), the Moffat halo (beta = 1.5) and the diffraction spikes sampled
at pixel centres, over a square around the LED plus the rays rasterised beyond it.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit

# Indices into the optics parameter vector built by evlc_sim.sim.emission.optics_params (the Gaussian
# core's width is per LED: its defocus depends on the LED's distance).
O_HALO_FRAC = 0
O_HALO_A = 1
O_STREAK_SHARE = 2
O_STREAK_S0 = 3
O_STREAK_FALL = 4
O_STREAK_SIG = 5
O_MAX_RADIUS = 6
O_STREAK_FRACTION = 7
O_STREAK_MAX_LEN = 8
N_OPTICS = 9


@njit
def _streaks(du, dv, cos_a, sin_a, norm, s0, fall, sig):
    out = 0.0
    for k in range(cos_a.shape[0]):
        along = du * cos_a[k] + dv * sin_a[k]
        if along >= 0.0:
            across = dv * cos_a[k] - du * sin_a[k]
            if abs(across) < 8.5 * sig:  # farther out the ray adds below 1e-15 of its own peak
                q = 1.0 + along / s0
                dec = 1.0 / (q * q) if fall == 2.0 else q ** (-fall)  # the default fall-off without pow
                out += norm * dec * math.exp(-0.5 * (across / sig) ** 2)
    return out


@njit
def _weight(du, dv, gx, gy, total, op, cos_a, sin_a, norm):
    a = op[O_HALO_A]
    q = 1.0 + (du * du + dv * dv) / (a * a)
    halo = 0.5 / (math.pi * a * a) / (q * math.sqrt(q))
    share = op[O_STREAK_SHARE]
    w = (1.0 - op[O_HALO_FRAC] - share) * gx * gy + op[O_HALO_FRAC] * halo
    if share > 0.0:
        w += share * _streaks(du, dv, cos_a, sin_a, norm, op[O_STREAK_S0], op[O_STREAK_FALL], op[O_STREAK_SIG])
    return total * w


@njit
def _gauss_cell(d, s):
    if abs(d) - 0.5 > 6.0 * s:  # both erf are exactly +-1 in double precision: the difference is 0
        return 0.0
    return 0.5 * (math.erf((d + 0.5) / s) - math.erf((d - 0.5) / s))


@njit
def _ray_band(u, v, c, sn, s_from, s_to, half_width, width, height, mark, stamp, out_pix, n):
    """Append the unmarked pixels within ``half_width`` of a ray (as ``_ray_pixels`` of ``tests/reference.py`` walks it)."""
    x_major = abs(c) >= abs(sn)
    cm = c if x_major else sn
    cn = sn if x_major else c
    p_m = u if x_major else v
    p_n = v if x_major else u
    a = p_m + s_from * cm
    b = p_m + s_to * cm
    hw = int(math.ceil(half_width / abs(cm))) + 1
    for major in range(int(math.floor(min(a, b))), int(math.ceil(max(a, b))) + 1):
        centre = np.rint(p_n + (major - p_m) * cn / cm)
        for off in range(-hw, hw + 1):
            minor = int(centre) + off
            x = major if x_major else minor
            y = minor if x_major else major
            if 0 <= x < width and 0 <= y < height:
                p = y * width + x
                if mark[p] != stamp:
                    mark[p] = stamp
                    out_pix[n] = p
                    n += 1
    return n


@njit
def _kept(w, scene, cut):
    """Whether an LED adding ``w`` lux to a pixel of scene illuminance ``scene`` changes its log by ``cut``.

    ``log1p(w / scene) >= cut``; a black pixel (``scene`` 0: a dark texel or shadow rendered to 0) has an
    unbounded log change, so it is kept wherever the LED adds light (NumPy's ``log1p(w / 0) = inf``, the
    reference's result; numba's Python error model would raise ZeroDivisionError instead).
    """
    if scene <= 0.0:
        return w > 0.0
    return math.log1p(w / scene) >= cut


@njit
def footprints_kernel(uv, total, sigma, scene, width, height, cut, need_rays, op, cos_a, sin_a, mark, stamp0,
                      out_pix, out_led, out_w):
    """Footprints of many LEDs on one scene image: the pixels each lights and the illuminance it adds.

    Per LED: the search square is sized by the halo against the darkest scene within ``max_radius`` of the
    LED, each diffraction ray is rasterised beyond it as far as its peak passes the cut-off against
    ``need_rays``, and a pixel is kept where ``log1p(w / scene) >= cut`` (what
    ``footprint`` in ``tests/reference.py``, the NumPy reference, computes LED by LED).

    Args:
        uv: (N, 2) sub-pixel LED centres (NaN: not visible); total: (N,) total illuminance (lux, 0: off).
        sigma: (N,) standard deviation of each LED's Gaussian core, pixels (> 0: focus and defocus).
        scene: (H*W,) scene illuminance; width, height: image size.
        cut: smallest kept log change (> 0); need_rays: ``(exp(cut) - 1) * floor`` for the rays (lux).
        op: (N_OPTICS,) optics parameters; cos_a, sin_a: (streak_count,) ray directions (empty: none).
        mark: (H*W,) int64 scratch, never equal to a stamp from ``stamp0`` to ``stamp0 + N`` on entry.
        stamp0: first stamp value (the caller advances it by N after each call).
        out_pix, out_led, out_w: outputs, grown by the caller when the return value is -1.

    Returns:
        Number of entries written (sorted by LED, then pixel), or -1 when the outputs are too short.
    """
    a_h = op[O_HALO_A]
    n_rays = cos_a.shape[0]
    s0 = op[O_STREAK_S0]
    fall = op[O_STREAK_FALL]
    sig = op[O_STREAK_SIG]
    norm = 0.0
    if n_rays > 0:
        norm = (fall - 1.0) / s0 / (math.sqrt(2.0 * math.pi) * sig) / n_rays
    R = int(op[O_MAX_RADIUS])
    ecut = math.exp(cut) - 1.0
    cap = out_pix.shape[0]
    n = 0
    for j in range(uv.shape[0]):
        u = uv[j, 0]
        v = uv[j, 1]
        tot = total[j]
        if not (tot > 0.0 and np.isfinite(u) and np.isfinite(v)):
            continue
        s = sigma[j] * math.sqrt(2.0)
        cu = int(math.floor(u))
        cv = int(math.floor(v))
        # The darkest scene within the largest radius sizes the square.
        need_sq = need_rays
        xs0 = max(cu - R, 0)
        xs1 = min(cu + R + 1, width - 1)
        ys0 = max(cv - R, 0)
        ys1 = min(cv + R + 1, height - 1)
        if xs1 >= xs0 and ys1 >= ys0:
            lo = np.inf
            for y in range(ys0, ys1 + 1):
                for x in range(xs0, xs1 + 1):
                    lo = min(lo, scene[y * width + x])
            need_sq = ecut * max(lo, need_rays / ecut)
        peak_halo = op[O_HALO_FRAC] * tot * 0.5 / (math.pi * a_h * a_h)
        r_halo = 0.0
        if peak_halo > need_sq:
            r_halo = a_h * math.sqrt(max((peak_halo / need_sq) ** (2.0 / 3.0) - 1.0, 0.0))
        r = int(min(float(R), max(4.0 * sigma[j] + 2.0, r_halo + 1.0)))
        x0 = max(cu - r, 0)
        x1 = min(cu + r + 1, width - 1)
        y0 = max(cv - r, 0)
        y1 = min(cv + r + 1, height - 1)
        length = 0.0
        if n_rays > 0 and op[O_STREAK_FRACTION] > 0.0:
            peak = tot * op[O_STREAK_FRACTION] * (fall - 1.0) / s0 / (math.sqrt(2.0 * math.pi) * sig) / n_rays
            if peak > need_rays:
                length = min(s0 * ((peak / need_rays) ** (1.0 / fall) - 1.0), op[O_STREAK_MAX_LEN])
        # Candidates: the square, then the ray pixels outside it, each once.
        n_sq = max(x1 - x0 + 1, 0) * max(y1 - y0 + 1, 0)
        n_ray_max = 0
        if length > r:
            for q in range(n_rays):
                cm = max(abs(cos_a[q]), abs(sin_a[q]))
                n_ray_max += (int((length + 1.0 - (r - 1.0)) * cm) + 3) * (2 * (int(math.ceil(3.0 * sig / cm)) + 1) + 1)
        if n + n_sq + n_ray_max > cap:
            return -1
        stamp = stamp0 + j
        start = n
        if x1 >= x0 and y1 >= y0:
            gx = np.empty(x1 - x0 + 1)
            for x in range(x0, x1 + 1):
                gx[x - x0] = _gauss_cell(x - u, s)
            for y in range(y0, y1 + 1):
                gy = _gauss_cell(y - v, s)
                for x in range(x0, x1 + 1):
                    p = y * width + x
                    mark[p] = stamp
                    w = _weight(x - u, y - v, gx[x - x0], gy, tot, op, cos_a, sin_a, norm)
                    if _kept(w, scene[p], cut):
                        out_pix[n] = p
                        out_led[n] = j
                        out_w[n] = w
                        n += 1
        if length > r:
            m0 = n
            m = n
            for q in range(n_rays):
                m = _ray_band(u, v, cos_a[q], sin_a[q], r - 1.0, length + 1.0, 3.0 * sig, width, height, mark,
                              stamp, out_pix, m)
            kept = n
            for k in range(m0, m):
                p = out_pix[k]
                x = p % width
                y = p // width
                w = _weight(x - u, y - v, _gauss_cell(x - u, s), _gauss_cell(y - v, s), tot, op, cos_a, sin_a,
                            norm)
                if _kept(w, scene[p], cut):
                    out_pix[kept] = p
                    out_led[kept] = j
                    out_w[kept] = w
                    kept += 1
            n = kept
            if n > m0 and m0 > start:
                order = np.argsort(out_pix[start:n], kind="mergesort")
                out_pix[start:n] = out_pix[start:n][order]
                out_w[start:n] = out_w[start:n][order]
    return n


