"""Background-activity kernels: Poisson events over fixed time bins, drawn by thinning.

Noise events are drawn per fixed time bin ``[b * bin_us, (b + 1) * bin_us)`` from a set of *groups*, each
a rectangle of pixels with an upper bound on the per-pixel rate (tiles of the frame for background
activity; single pixels for hot pixels). For bin ``b``:

1. the candidate count is ``Poisson(sum_g bound_g * npix_g * bin_us)``, drawn from the hash stream
   ``2 b``;
2. candidate ``j`` (hash stream ``2 b + 1``, counters ``8 j ... 8 j + 5``) picks a group with probability
   proportional to its weight, a pixel uniformly inside it and an integer microsecond uniformly inside the
   bin, and is kept with probability ``rate(pixel) / bound_g`` (thinning; hot pixels are always kept).

A thinned homogeneous Poisson process is the inhomogeneous one with the pixel's rate, so each pixel gets a
Poisson process of its own rate, while the cost is proportional to the candidates (about the events), not
to pixels x bins. Every draw is keyed by (bin, candidate), so the events of a bin do not depend on how a
sequence is cut into windows or spread over workers.

Background rates (see :mod:`evlc_sim.sim.noise` for the model and its sources), per pixel of scene-referred
illuminance ``E``::

    r_on(E)  = shot_on  * ((E_ref + E_floor) / (E + E_floor)) ** exp_on + leak_per_lux * E
    r_off(E) = shot_off * ((E_ref + E_floor) / (E + E_floor)) ** exp_off
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit
from .rng import uniform

# Indices into the float64 rate-parameter vector built by evlc_sim.sim.noise.NoiseModel.
R_SHOT_ON = 0
R_SHOT_OFF = 1
R_E_REF = 2
R_E_FLOOR = 3
R_EXP_ON = 4
R_EXP_OFF = 5
R_LEAK_PER_LUX = 6
N_RATE_PARAMS = 7

#: ``on_fraction`` of a background group (polarity from the pixel's rates, thinning applies).
BACKGROUND = -1.0

_POISSON_CHUNK = 8.0


@njit
def rate_on_off(E, params):
    """(ON, OFF) background rates in events per second of a pixel at illuminance ``E`` (lux)."""
    x = (params[R_E_REF] + params[R_E_FLOOR]) / (max(E, 0.0) + params[R_E_FLOOR])
    on = params[R_SHOT_ON] * x ** params[R_EXP_ON] + params[R_LEAK_PER_LUX] * max(E, 0.0)
    off = params[R_SHOT_OFF] * x ** params[R_EXP_OFF]
    return on, off


@njit
def poisson(key, stream, lam):
    """Poisson(lam) draw from hashed uniforms (counters 0, 1, ...), exact for any lam >= 0.

    The mean is split into chunks of at most 8 (a sum of Poisson variables is Poisson) and each chunk is
    drawn by CDF inversion, so the cost grows with lam, like the events it counts.
    """
    n = 0
    c = 0
    while lam > 0.0:
        lc = min(lam, _POISSON_CHUNK)
        lam -= lc
        u = uniform(key, stream, np.uint64(c))
        c += 1
        p = math.exp(-lc)
        cdf = p
        k = 0
        while u > cdf and k < 200:
            k += 1
            p *= lc / k
            cdf += p
        n += k
    return n


@njit
def bin_counts(key, b0, lam_per_bin, counts):
    """Candidate counts of bins ``b0 .. b0 + len(counts) - 1`` (each Poisson(lam_per_bin))."""
    for i in range(counts.shape[0]):
        counts[i] = poisson(key, np.uint64(2 * (b0 + i)), lam_per_bin)


@njit
def tile_extrema(e_lux, width, height, tile, emin, emax):
    """Smallest and largest illuminance of each ``tile`` x ``tile`` block (row-major tiles, edge tiles cut).

    Args:
        e_lux: (H*W,) float64 illuminance.
        emin, emax: (ty * tx,) float64 outputs, ``tx = ceil(W / tile)``, ``ty = ceil(H / tile)``.
    """
    tx = (width + tile - 1) // tile
    emin[:] = np.inf
    emax[:] = -np.inf
    # Tile by tile along each row, the extrema kept in registers (no division or tile store per pixel);
    # the same comparisons in the same order as pixel by pixel, so the same values (NaN skipped).
    for y in range(height):
        row = (y // tile) * tx
        base = y * width
        for c in range(tx):
            lo = np.inf
            hi = -np.inf
            for x in range(c * tile, min(c * tile + tile, width)):
                e = e_lux[base + x]
                if e < lo:
                    lo = e
                if e > hi:
                    hi = e
            g = row + c
            if lo < emin[g]:
                emin[g] = lo
            if hi > emax[g]:
                emax[g] = hi


@njit
def uniform_tile_rates(emin, emax, params, r_on, r_off):
    """(ON, OFF) rates of every tile whose pixels all have one illuminance (``emin == emax``), else NaN.

    :func:`fill_bins` uses them instead of reading the candidate pixel's illuminance and recomputing its
    rates: the same numbers, without the random access into the illuminance map.
    """
    for g in range(emin.shape[0]):
        if emin[g] == emax[g]:
            r_on[g], r_off[g] = rate_on_off(emin[g], params)
        else:
            r_on[g] = math.nan
            r_off[g] = math.nan


@njit
def fill_bins(key, b0, counts, bin_us, gcdf, gx0, gy0, gw, gh, gbound, gon, g_on_hz, g_off_hz, e_lux, width,
              params, out_t, out_pix, out_p, out_group):
    """Draw the candidates of consecutive bins and keep the thinned ones.

    Args:
        key: uint64 key.
        b0: index of the first bin; ``counts[i]`` candidates are drawn in bin ``b0 + i``.
        bin_us: bin length in microseconds.
        gcdf: (G,) float64 cumulative group weights (``bound * npix``); the last entry is the total.
        gx0, gy0, gw, gh: (G,) int64 group rectangles (first column, first row, width, height).
        gbound: (G,) float64 per-pixel rate bound of each group (events/s).
        gon: (G,) float64 ON fraction of a fixed-rate group (hot pixel), or ``BACKGROUND``.
        g_on_hz, g_off_hz: (G,) float64 rates shared by every pixel of a background group
            (:func:`uniform_tile_rates`), NaN where they differ (then read from ``e_lux``).
        e_lux: (H*W,) float64 illuminance per pixel (background groups).
        width: image width.
        params: rate parameters (``R_*`` indices).
        out_t, out_pix, out_p, out_group: (sum(counts),) outputs (int64 us, int64 flat pixel, uint8
            polarity, int64 group index).

    Returns:
        Number of kept events (the first entries of the outputs, in bin then candidate order).
    """
    n = 0
    total = gcdf[gcdf.shape[0] - 1]
    ng = gcdf.shape[0]
    for i in range(counts.shape[0]):
        b = b0 + i
        stream = np.uint64(2 * b + 1)
        for j in range(counts[i]):
            c = np.uint64(8 * j)
            target = uniform(key, stream, c) * total
            lo, hi = 0, ng - 1
            while lo < hi:  # first group whose cumulative weight exceeds target
                mid = (lo + hi) // 2
                if gcdf[mid] > target:
                    hi = mid
                else:
                    lo = mid + 1
            g = lo
            x = gx0[g] + min(np.int64(uniform(key, stream, c + np.uint64(1)) * gw[g]), gw[g] - 1)
            y = gy0[g] + min(np.int64(uniform(key, stream, c + np.uint64(2)) * gh[g]), gh[g] - 1)
            t = b * bin_us + min(np.int64(uniform(key, stream, c + np.uint64(3)) * bin_us), bin_us - 1)
            pix = y * width + x
            u_acc = uniform(key, stream, c + np.uint64(4))
            u_pol = uniform(key, stream, c + np.uint64(5))
            if gon[g] >= 0.0:
                p = 1 if u_pol < gon[g] else 0
            else:
                on = g_on_hz[g]
                off = g_off_hz[g]
                if math.isnan(on):
                    on, off = rate_on_off(e_lux[pix], params)
                r = on + off
                if u_acc * gbound[g] >= r:
                    continue
                p = 1 if u_pol * r < on else 0
            out_t[n] = t
            out_pix[n] = pix
            out_p[n] = p
            out_group[n] = g
            n += 1
    return n
