"""Render post-processing kernels: OpenGL read-out to value and depth, and motion-blur taps of a frame."""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit


@njit
def decode_readout(rgb, zbuf, luma, near_m, far_m, value, depth):
    """One pass from the OpenGL read-out to the linear value and the metric depth (rows flipped).

    Args:
        rgb: (H, W, 3) uint8 colour buffer, bottom row first (OpenGL order).
        zbuf: (H, W) float32 reversed-Z depth buffer ``b`` in [0, 1] (1 at the near plane, 0 at the far
            plane), bottom row first.
        luma: (3,) float64 weights of the channels in ``value`` (already divided by 255).
        near_m, far_m: the projection's near and far planes (metres).
        value: (H, W) float32 output, top row first: ``rgb . luma``.
        depth: (H, W) float32 output, top row first: ``z = n f / (b (f - n) + n)`` (float64 arithmetic),
            ``inf`` where ``b <= 0`` (nothing hit).
    """
    H, W = zbuf.shape
    l0, l1, l2 = luma[0], luma[1], luma[2]
    span = far_m - near_m
    nf = near_m * far_m
    for r in range(H):
        src = H - 1 - r
        for c in range(W):
            value[r, c] = l0 * rgb[src, c, 0] + l1 * rgb[src, c, 1] + l2 * rgb[src, c, 2]
            b = np.float64(zbuf[src, c])
            depth[r, c] = nf / (b * span + near_m) if b > 0.0 else np.inf


@njit
def blur_taps(img, du, dv, taus, out):
    """Mean over taps of the image resampled at ``p - flow(p) * tau`` (bilinear, border replicated).

    Args:
        img: (H, W) float32 image at mid-exposure.
        du, dv: (H, W) float32 optical flow (pixels per second).
        taus: (n,) float64 tap times relative to mid-exposure (seconds).
        out: (H, W) float32 output.
    """
    H, W = img.shape
    n = len(taus)
    for r in range(H):
        for c in range(W):
            acc = 0.0
            fu = du[r, c]
            fv = dv[r, c]
            for k in range(n):
                x = c - fu * taus[k]
                y = r - fv * taus[k]
                fx0 = math.floor(x)
                fy0 = math.floor(y)
                ax = x - fx0
                ay = y - fy0
                x0 = min(max(int(fx0), 0), W - 1)
                x1 = min(max(int(fx0) + 1, 0), W - 1)
                y0 = min(max(int(fy0), 0), H - 1)
                y1 = min(max(int(fy0) + 1, 0), H - 1)
                acc += (1.0 - ay) * ((1.0 - ax) * img[y0, x0] + ax * img[y0, x1]) \
                    + ay * ((1.0 - ax) * img[y1, x0] + ax * img[y1, x1])
            out[r, c] = acc / n
