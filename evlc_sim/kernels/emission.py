"""Kernel of the LED footprint: the pixels one LED lights and the illuminance it adds (PSF + halo + rays).

It computes what :func:`evlc_sim.emission.footprint` defines with :func:`evlc_sim.emission.psf_weights`
(the NumPy reference the tests compare it with): the Gaussian core integrated over each pixel (separable,
so one erf pair per column and per row), the Moffat halo (beta = 1.5) and the diffraction spikes sampled
at pixel centres, over a square around the LED plus the rays rasterised beyond it.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit

# Indices into the optics parameter vector built by evlc_sim.emission.optics_params.
O_SIGMA = 0
O_HALO_FRAC = 1
O_HALO_A = 2
O_STREAK_SHARE = 3
O_STREAK_S0 = 4
O_STREAK_FALL = 5
O_STREAK_SIG = 6
N_OPTICS = 7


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
def footprint_kernel(u, v, total, scene, width, height, x0, x1, y0, y1, ray_pix, cut, op, cos_a, sin_a,
                     out_pix, out_w):
    """Pixels of the square ``[x0, x1] x [y0, y1]`` and of ``ray_pix`` whose log change reaches ``cut``.

    Args:
        u, v: sub-pixel LED centre (column, row); total: the LED's total illuminance (lux over all pixels).
        scene: (H*W,) scene illuminance; width, height: image size.
        x0, x1, y0, y1: the square (inclusive; empty when x1 < x0).
        ray_pix: (R,) int64 flat pixels of the rays beyond the square (may repeat, may lie in the square).
        cut: smallest kept ``log1p(w / scene)``.
        op: (N_OPTICS,) optics parameters; cos_a, sin_a: (streak_count,) ray directions.
        out_pix, out_w: outputs, at least ``(x1-x0+1)*(y1-y0+1) + R`` long.

    Returns:
        Number of pixels written, increasing flat indices without repeats.
    """
    s = op[O_SIGMA] * math.sqrt(2.0)
    n_rays = cos_a.shape[0]
    norm = 0.0
    if n_rays > 0:
        norm = (op[O_STREAK_FALL] - 1.0) / op[O_STREAK_S0] / (math.sqrt(2.0 * math.pi) * op[O_STREAK_SIG]) / n_rays
    n = 0
    if x1 >= x0 and y1 >= y0:
        gx = np.empty(x1 - x0 + 1)
        for x in range(x0, x1 + 1):
            gx[x - x0] = _gauss_cell(x - u, s)
        for y in range(y0, y1 + 1):
            gy = _gauss_cell(y - v, s)
            for x in range(x0, x1 + 1):
                p = y * width + x
                w = _weight(x - u, y - v, gx[x - x0], gy, total, op, cos_a, sin_a, norm)
                if math.log1p(w / scene[p]) >= cut:
                    out_pix[n] = p
                    out_w[n] = w
                    n += 1
    if ray_pix.shape[0] == 0:
        return n
    rp = np.unique(ray_pix)
    n_sq = n
    for q in range(rp.shape[0]):
        p = rp[q]
        x = p % width
        y = p // width
        if x0 <= x <= x1 and y0 <= y <= y1:
            continue
        w = _weight(x - u, y - v, _gauss_cell(x - u, s), _gauss_cell(y - v, s), total, op, cos_a, sin_a, norm)
        if math.log1p(w / scene[p]) >= cut:
            out_pix[n] = p
            out_w[n] = w
            n += 1
    if n > n_sq and n_sq > 0:
        order = np.argsort(out_pix[:n], kind="mergesort")
        out_pix[:n] = out_pix[:n][order]
        out_w[:n] = out_w[:n][order]
    return n
