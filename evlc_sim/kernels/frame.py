"""Frame-camera pixel kernel: signal, shot + read noise, full-well saturation and 8-bit quantisation."""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit


@njit
def expose_kernel(e_lux, normals, scale, full_well_e, read_noise_e, black_dn, dn_per_e, poisson_below_e,
                  poisson_e, out):
    """One fused pass over the pixels of a frame.

    Args:
        e_lux: (N,) float32 exposure-averaged scene illuminance.
        normals: (N,) float32 standard normal draws (one per pixel).
        scale: electrons per lux over the exposure.
        full_well_e, read_noise_e, black_dn, dn_per_e: sensor constants.
        poisson_below_e: below this mean the shot noise is the Poisson draw ``poisson_e`` instead of the
            Gaussian limit.
        poisson_e: (N,) float32 Poisson electron counts (used only where the mean is below the limit).
        out: (N,) uint8 frame.
    """
    r2 = read_noise_e * read_noise_e
    for i in range(len(e_lux)):
        m = min(e_lux[i] * scale, 4.0 * full_well_e)
        if m < poisson_below_e:
            el = poisson_e[i] + read_noise_e * normals[i]
        else:
            el = m + math.sqrt(m + r2) * normals[i]
        el = min(el, full_well_e)
        dn = black_dn + el * dn_per_e
        out[i] = np.uint8(min(max(math.floor(dn + 0.5), 0.0), 255.0))
