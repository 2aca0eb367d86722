"""Depth-based warping of rendered keyframes to intermediate times (scene-event samples).

Between two rendered keyframes A (time t_A) and B (t_B), every listed pixel ``p`` gets two exact
depth-based correspondences, computed once per keyframe pair:

* ``q_A(p)``: where the surface seen at ``p`` in B lies in A (B's depth at ``p`` back-projected along the
  pixel's ray, moved to camera A, projected with the lens model); accepted when A's depth there agrees
  (the point is not hidden in A);
* ``q_B(p)``: the same from A to B.

An intermediate sample at ``alpha = (t - t_A) / (t_B - t_A)`` assumes that image motion is linear in time
inside the keyframe interval (keyframes are a few pixels of motion apart): the point seen at ``p`` at
time ``t`` was at ``p + alpha (q_A - p)`` in A and will be at ``p + (1 - alpha) (q_B - p)`` in B. Its value
is the time blend ``(1 - alpha) A(.) + alpha B(.)`` of the bilinear samples over the accepted
correspondences, so a region hidden in one keyframe (disocclusion) takes its value from the other; with
neither accepted the pixel keeps the time blend of the two keyframes at ``p``.

Threads: :func:`warp_pixels` (tens of milliseconds per keyframe interval at 1280x720) runs in parallel; the
shorter kernels (a few milliseconds: the changed mask, the correspondences, the interpolated samples) run
serially: beside the generator's renderer and frame-camera threads on a 2-core machine, waking a worker
for them costs more than it saves (measured in-process; the figure is in ``docs/results.md``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._jit import njit


@njit
def _project(X0, X1, X2, fx, fy, cx, cy, dist):
    """Pixel of a camera-frame point with the OpenCV plumb-bob model (NaN when behind the camera)."""
    if X2 <= 1e-9:
        return np.nan, np.nan
    xn = X0 / X2
    yn = X1 / X2
    k1, k2, p1, p2, k3 = dist[0], dist[1], dist[2], dist[3], dist[4]
    r2 = xn * xn + yn * yn
    radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
    xd = xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn)
    yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn
    return fx * xd + cx, fy * yd + cy


@njit
def _bilinear(img, W, H, u, v):
    """Bilinear sample of a flat (H*W) image at pixel-centre coordinates (clamped to the border)."""
    u = min(max(u, 0.0), W - 1.0)
    v = min(max(v, 0.0), H - 1.0)
    x0 = min(int(math.floor(u)), W - 2) if W > 1 else 0
    y0 = min(int(math.floor(v)), H - 2) if H > 1 else 0
    ax = u - x0
    ay = v - y0
    x1 = min(x0 + 1, W - 1)
    y1 = min(y0 + 1, H - 1)
    a = img[y0 * W + x0]
    b = img[y0 * W + x1]
    c = img[y1 * W + x0]
    d = img[y1 * W + x1]
    return (1 - ay) * ((1 - ax) * a + ax * b) + ay * ((1 - ax) * c + ax * d)


@njit
def changed_mask(a, b, eps, ratio, out):
    """``out[i] = 1`` where ``(a[i] + eps) / (b[i] + eps)`` lies outside ``[1 / ratio, ratio]``, else 0.

    Args:
        a, b: (N,) float64 images (lux); eps: offset (lux); ratio: ``exp`` of the log threshold.
        out: (N,) uint8.
    """
    for i in range(a.shape[0]):
        x = a[i] + eps
        y = b[i] + eps
        out[i] = 1 if (x > y * ratio or y > x * ratio) else 0


@njit
def correspondences(pix, rays, W, H, fx, fy, cx, cy, dist, dep_src, T_dst_src, dep_dst, tol_m, tol_frac,
                    out_q, out_ok):
    """Where the surfaces seen at listed pixels of a source keyframe lie in a destination keyframe.

    Args:
        pix: (K,) int64 flat pixel indices (of both images: same camera).
        rays: (H*W, 2) float64 undistorted normalised coordinates of every pixel centre.
        W, H, fx, fy, cx, cy, dist: image size and lens ((5,) float64 OpenCV distortion).
        dep_src: (H*W,) source depth (metres along the optic axis; inf = nothing).
        T_dst_src: (4, 4) destination-camera-from-source-camera.
        dep_dst: (H*W,) destination depth.
        tol_m, tol_frac: depth agreement needed to accept (``tol_m + tol_frac * z``).
        out_q: (K, 2) float64 destination pixel coordinates (written for every pixel).
        out_ok: (K,) bool accepted.
    """
    for k in range(len(pix)):
        i = pix[k]
        out_q[k, 0] = i % W
        out_q[k, 1] = i // W
        out_ok[k] = False
        z = dep_src[i]
        if not np.isfinite(z):
            continue
        X0 = rays[i, 0] * z
        X1 = rays[i, 1] * z
        X2 = z
        D0 = T_dst_src[0, 0] * X0 + T_dst_src[0, 1] * X1 + T_dst_src[0, 2] * X2 + T_dst_src[0, 3]
        D1 = T_dst_src[1, 0] * X0 + T_dst_src[1, 1] * X1 + T_dst_src[1, 2] * X2 + T_dst_src[1, 3]
        D2 = T_dst_src[2, 0] * X0 + T_dst_src[2, 1] * X1 + T_dst_src[2, 2] * X2 + T_dst_src[2, 3]
        u, v = _project(D0, D1, D2, fx, fy, cx, cy, dist)
        if not (u >= -0.5 and u <= W - 0.5 and v >= -0.5 and v <= H - 0.5):
            continue
        out_q[k, 0] = u
        out_q[k, 1] = v
        j = min(max(int(u + 0.5), 0), W - 1) + W * min(max(int(v + 0.5), 0), H - 1)
        zd = dep_dst[j]
        out_ok[k] = np.isfinite(zd) and abs(zd - D2) <= tol_m + tol_frac * D2


@njit(inline="always")
def fill_gaps(out, r, use, p, alphas):
    """Fill the sample columns of row ``r`` that pattern ``use[p]`` leaves out, linearly in time between the
    used ones (and the ends)."""
    n = alphas.shape[0] - 1
    last = 0
    for j in range(1, n + 1):
        if j < n and not use[p, j]:
            continue
        if j > last + 1:
            a0 = alphas[last]
            a1 = alphas[j]
            v0 = out[r, last]
            v1 = out[r, j]
            for g in range(last + 1, j):
                f = (alphas[g] - a0) / (a1 - a0)
                out[r, g] = v0 + f * (v1 - v0)
        last = j


@njit
def interpolate_samples(pix, rows, W, H, q_a, ok_a, val_a, q_b, ok_b, val_b, alphas, use, pat, out):
    """Values at the sample times of the listed pixels from the keyframe correspondences (module docstring).

    Pixel-major: each pixel's samples are made together (its neighbourhood stays in cache). A pixel's
    samples are made at the columns its pattern uses; the others are filled linearly in time between them.

    Args:
        pix: (K,) int64 flat pixel indices; rows: (K,) int64 their rows in ``out``.
        q_a, ok_a: (K, 2), (K,) correspondences into A (from B);
        val_a: (H*W,) float64 keyframe A; q_b, ok_b, val_b: the same for B (from A).
        alphas: (n + 1,) float64 time fractions of the samples (0 at A, 1 at B).
        use: (P, n + 1) bool sample patterns; pat: (K,) int64 each pixel's pattern.
        out: (R, n + 1) float64 sample values, columns 0 and n filled by the caller; the others written.

    Returns:
        Number of pixel samples with neither correspondence accepted.
    """
    n_fallback = 0
    n = alphas.shape[0] - 1
    for k in range(len(pix)):
        i = pix[k]
        r = rows[k]
        p = pat[k]  # (indexed, not sliced: no array view per pixel)
        px = float(i % W)
        py = float(i // W)
        oa = ok_a[k]
        ob = ok_b[k]
        qa0 = q_a[k, 0]
        qa1 = q_a[k, 1]
        qb0 = q_b[k, 0]
        qb1 = q_b[k, 1]
        for j in range(1, n):
            if not use[p, j]:
                continue
            alpha = alphas[j]
            wa = (1.0 - alpha) if oa else 0.0
            wb = alpha if ob else 0.0
            if oa and not ob:
                wa = 1.0
            if ob and not oa:
                wb = 1.0
            if wa + wb == 0.0:
                n_fallback += 1
                out[r, j] = (1.0 - alpha) * val_a[i] + alpha * val_b[i]
                continue
            acc = 0.0
            if wa > 0.0:
                acc += wa * _bilinear(val_a, W, H, px + alpha * (qa0 - px), py + alpha * (qa1 - py))
            if wb > 0.0:
                acc += wb * _bilinear(val_b, W, H, px + (1.0 - alpha) * (qb0 - px), py + (1.0 - alpha) * (qb1 - py))
            out[r, j] = acc / (wa + wb)
        fill_gaps(out, r, use, p, alphas)
    return n_fallback


@njit(inline="always")
def _warp_one(i, x, y, W, H, fx, fy, cx, cy, dist, val, dep, T_kt, T_tk, j, n_iter, max_err_px, z0):
    """Backward warp of flat target pixel ``i`` from one keyframe; ``(value, depth at t, accepted)``.

    Fixed point on the target-frame depth ``z`` of the surface seen at ``i``: ``X_t = z ray(i)`` goes to the
    keyframe, the keyframe depth at its projection gives the surface point there, and its target-frame z
    is the next ``z``. It starts from ``z0`` when finite (the pixel's solution at the previous sample), else
    from the keyframe depth at ``i``. Accepted when the final surface point reprojects within
    ``max_err_px`` of ``i``.

    ``(x, y)`` is the pixel's ray and ``T_kt[j]``, ``T_tk[j]`` the sample's transforms (indexed here, not
    sliced: no array views per sample). Inlined into :func:`warp_pixels`; the products of the transform
    with the ray and the first two rows of the way back are formed once (the same operations, so the same
    values, as evaluating every iteration in full).
    """
    z = z0 if np.isfinite(z0) else dep[i]
    if not np.isfinite(z):
        return 0.0, np.inf, False
    a00 = T_kt[j, 0, 0] * x
    a01 = T_kt[j, 0, 1] * y
    a10 = T_kt[j, 1, 0] * x
    a11 = T_kt[j, 1, 1] * y
    a20 = T_kt[j, 2, 0] * x
    a21 = T_kt[j, 2, 1] * y
    u = np.nan
    v = np.nan
    K0 = 0.0
    K1 = 0.0
    K2 = 0.0
    s = 0.0
    Y2 = 1.0
    for _ in range(n_iter):
        K0 = a00 * z + a01 * z + T_kt[j, 0, 2] * z + T_kt[j, 0, 3]
        K1 = a10 * z + a11 * z + T_kt[j, 1, 2] * z + T_kt[j, 1, 3]
        K2 = a20 * z + a21 * z + T_kt[j, 2, 2] * z + T_kt[j, 2, 3]
        u, v = _project(K0, K1, K2, fx, fy, cx, cy, dist)
        if not (u >= -0.5 and u <= W - 0.5 and v >= -0.5 and v <= H - 0.5):
            return 0.0, np.inf, False
        jk = min(max(int(u + 0.5), 0), W - 1) + W * min(max(int(v + 0.5), 0), H - 1)
        zk = dep[jk]
        if not np.isfinite(zk):
            return 0.0, np.inf, False
        s = zk / K2
        Y2 = T_tk[j, 2, 0] * K0 * s + T_tk[j, 2, 1] * K1 * s + T_tk[j, 2, 2] * K2 * s + T_tk[j, 2, 3]
        if Y2 <= 1e-9:
            return 0.0, np.inf, False
        z = Y2
    # The rest of the final surface point (only its depth steers the iterations).
    Y0 = T_tk[j, 0, 0] * K0 * s + T_tk[j, 0, 1] * K1 * s + T_tk[j, 0, 2] * K2 * s + T_tk[j, 0, 3]
    Y1 = T_tk[j, 1, 0] * K0 * s + T_tk[j, 1, 1] * K1 * s + T_tk[j, 1, 2] * K2 * s + T_tk[j, 1, 3]
    ex = fx * (Y0 / Y2 - x)
    ey = fy * (Y1 / Y2 - y)
    if ex * ex + ey * ey > max_err_px * max_err_px:
        return 0.0, z, False
    return _bilinear(val, W, H, u, v), z, True


@njit(parallel=True)
def warp_pixels(pix, rows, rays, W, H, fx, fy, cx, cy, dist,
                val_a, dep_a, T_at, T_ta, val_b, dep_b, T_bt, T_tb, alphas, use, pat, n_iter, max_err_px,
                depth_tol, out):
    """Values at the sample times of the listed pixels, backward-warped from keyframes A (before) and B (after).

    Pixel-major: each pixel's samples are made together, at the columns its pattern uses; the others are
    filled linearly in time between them.

    Args:
        pix: (K,) int64 flat target pixel indices; rows: (K,) int64 their rows in ``out``.
        rays: (H*W, 2) float64 undistorted normalised coordinates of every pixel centre.
        W, H: image size; fx, fy, cx, cy, dist: lens (OpenCV model, (5,) float64).
        val_a, dep_a: (H*W,) float64 value and depth (metres, inf = no hit) of keyframe A.
        T_at, T_ta: (n + 1, 4, 4) camera-A-from-camera-at-sample and its inverse, per sample.
        val_b, dep_b, T_bt, T_tb: the same for keyframe B.
        alphas: (n + 1,) float64 ``(t - t_A) / (t_B - t_A)`` of the samples.
        use: (P, n + 1) bool sample patterns; pat: (K,) int64 each pixel's pattern.
        n_iter: fixed-point iterations; max_err_px: reprojection tolerance for accepting a warp.
        depth_tol: relative depth difference above which the two warps saw different surfaces (the
            nearer one is visible at t and wins).
        out: (R, n + 1) float64 sample values, columns 0 and n filled by the caller; the others written.

    Returns:
        Number of pixel samples that fell back to the per-pixel time blend (neither warp accepted).
    """
    n_fallback = 0
    n = alphas.shape[0] - 1
    for k in numba.prange(len(pix)):
        i = pix[k]
        r = rows[k]
        p = pat[k]
        x = rays[i, 0]
        y = rays[i, 1]
        za = np.inf
        zb = np.inf
        for j in range(1, n):
            if not use[p, j]:
                continue
            alpha = alphas[j]
            # After the first sample the search starts from the previous sample's surface (a few tenths of a
            # pixel away): one iteration less.
            it_a = n_iter if not np.isfinite(za) else max(1, n_iter - 1)
            it_b = n_iter if not np.isfinite(zb) else max(1, n_iter - 1)
            va, za, oka = _warp_one(i, x, y, W, H, fx, fy, cx, cy, dist, val_a, dep_a, T_at, T_ta, j, it_a,
                                    max_err_px, za)
            vb, zb, okb = _warp_one(i, x, y, W, H, fx, fy, cx, cy, dist, val_b, dep_b, T_bt, T_tb, j, it_b,
                                    max_err_px, zb)
            if oka and okb:
                if za < zb * (1.0 - depth_tol):  # B's surface is hidden behind A's at t
                    out[r, j] = va
                elif zb < za * (1.0 - depth_tol):
                    out[r, j] = vb
                else:
                    out[r, j] = (1.0 - alpha) * va + alpha * vb
            elif oka:
                out[r, j] = va
            elif okb:
                out[r, j] = vb
            else:
                n_fallback += 1
                out[r, j] = (1.0 - alpha) * val_a[i] + alpha * val_b[i]
        fill_gaps(out, r, use, p, alphas)
    return n_fallback


@njit
def square_union(centres, radii, W, H, out, diff):
    """``out[i] = 1`` where pixel ``i`` lies within the square of radius ``radii[k]`` of any ``centres[k]``.

    The union of the dilations of each centre by a ``(2 r + 1)``-square, clipped to the image (what
    ``cv2.dilate`` of a seed image per radius does, OR-ed over the radii), in one pass: every square adds
    +1 / -1 at its row ends (a difference array per row) and a running sum over each row marks the pixels.

    Args:
        centres: (N,) int64 flat pixel indices; radii: (N,) int64 their radii (>= 0).
        W, H: image size.
        out: (H*W,) uint8 (every entry written).
        diff: (H, W + 1) int32 scratch, all zero on entry and left all zero (reused between calls).
    """
    for k in range(centres.shape[0]):
        p = centres[k]
        r = radii[k]
        y = p // W
        x = p - y * W
        x0 = max(x - r, 0)
        x1 = min(x + r, W - 1)
        for yy in range(max(y - r, 0), min(y + r, H - 1) + 1):
            diff[yy, x0] += 1
            diff[yy, x1 + 1] -= 1
    for yy in range(H):
        c = 0
        base = yy * W
        for xx in range(W):
            c += diff[yy, xx]
            diff[yy, xx] = 0
            out[base + xx] = 1 if c > 0 else 0
        diff[yy, W] = 0


@njit
def sample_ends(pix, first, last, out):
    """The end columns of a sample matrix: ``out[k, 0] = first[pix[k]]``, ``out[k, -1] = last[pix[k]]``."""
    n = out.shape[1] - 1
    for k in range(pix.shape[0]):
        i = pix[k]
        out[k, 0] = first[i]
        out[k, n] = last[i]


@njit
def linear_fill(out, rows, f):
    """``out[r, 1:-1] = out[r, 0] + (out[r, -1] - out[r, 0]) * f`` for every listed row ``r``.

    Args:
        out: (R, n + 1) float64 sample values, end columns filled; rows: (K,) int64; f: (n - 1,) float64.
    """
    n = out.shape[1] - 1
    for k in range(rows.shape[0]):
        r = rows[k]
        v0 = out[r, 0]
        d = out[r, n] - v0
        for j in range(1, n):
            out[r, j] = v0 + d * f[j - 1]


@njit
def value_range(pix, lo_a, hi_a, lo_b, hi_b, scale, lo, hi):
    """``lo[k] = min(lo_a, lo_b)[pix[k]] * scale`` and ``hi[k] = max(hi_a, hi_b)[pix[k]] * scale`` (float64).

    The minimum and maximum are taken in the inputs' dtype (NaN wins, as in ``np.minimum``), then widened.
    """
    for k in range(pix.shape[0]):
        i = pix[k]
        a = lo_a[i]
        b = lo_b[i]
        m = a if (a <= b or math.isnan(a)) else b
        lo[k] = np.float64(m) * scale
        a = hi_a[i]
        b = hi_b[i]
        m = a if (a >= b or math.isnan(a)) else b
        hi[k] = np.float64(m) * scale


@njit
def scatter_column(dst, pix, src, j):
    """``dst[pix[k]] = src[k, j]`` for every ``k`` (one sample column into a flat image, no transpose)."""
    for k in range(pix.shape[0]):
        dst[pix[k]] = src[k, j]


@njit(inline="always")
def _lo(a, b):
    """``b`` when it is below ``a``, else ``a`` (a bare select: vectorises, unlike ``min`` with its NaN rule)."""
    return b if b < a else a  # noqa: FURB136


@njit(inline="always")
def _hi(a, b):
    """``b`` when it is above ``a``, else ``a``."""
    return b if b > a else a  # noqa: FURB136


@njit
def cell_min(img, g, out):
    """Minimum of ``img`` over every ``g x g`` cell; border cells hold only the pixels inside the image.

    The same values as ``np.min`` over each cell of the image padded with ``inf`` (NaN wins). Row by row,
    an element-wise running minimum over the cell's rows, then one minimum per cell.

    Args:
        img: (H, W) float32; g: cell size; out: (ceil(H / g), ceil(W / g)) float32 (every entry written).
    """
    H, W = img.shape
    Hc, Wc = out.shape
    acc = np.empty(W, img.dtype)
    nan = np.zeros(W, np.bool_)
    for cy in range(Hc):
        acc[:] = np.inf
        nan[:] = False
        for y in range(cy * g, min(cy * g + g, H)):
            for x in range(W):
                v = img[y, x]
                acc[x] = _lo(acc[x], v)
                nan[x] = nan[x] | math.isnan(v)
        for cx in range(Wc):
            m = acc[cx * g]
            bad = False
            for x in range(cx * g, min(cx * g + g, W)):
                m = _lo(m, acc[x])
                bad |= nan[x]
            out[cy, cx] = np.nan if bad else m


@njit
def depth_jumps(depth, tol_frac, pix, z_near, z_far):
    """Pixels where the depth jumps: the 3x3 maximum minus minimum exceeds ``tol_frac`` times the depth.

    Non-finite depths count as 1e6 m and the 3x3 window is clipped to the image (what ``cv2.dilate`` and
    ``cv2.erode`` with a 3x3 square give); the test is float32 arithmetic, as NumPy does it on the float32
    image (``z_far - z_near > tol_frac * z``), so the same pixels. Row by row: the column extrema over the
    three rows, then over three columns.

    Args:
        depth: (H, W) float32 depth (metres); tol_frac: relative jump.
        pix: (H*W,) int64 output, the jump pixels (increasing); z_near, z_far: (H*W,) float32 outputs, their
            3x3 minimum and maximum depth.

    Returns:
        Number of jump pixels written.
    """
    H, W = depth.shape
    tol = np.float32(tol_frac)
    big = np.float32(1e6)
    z = np.empty((3, W), np.float32)  # rows y - 1, y, y + 1 (finite), cycled
    cmin = np.empty(W, np.float32)
    cmax = np.empty(W, np.float32)
    n = 0
    for y in range(H):
        for r in range(3):
            yy = min(max(y - 1 + r, 0), H - 1)
            for x in range(W):
                v = depth[yy, x]
                z[r, x] = v if np.isfinite(v) else big
        for x in range(W):
            a = z[0, x]
            b = z[1, x]
            c = z[2, x]
            lo = _lo(_lo(a, b), c)
            hi = _hi(_hi(a, b), c)
            cmin[x] = lo
            cmax[x] = hi
        for x in range(W):
            x0 = max(x - 1, 0)
            x1 = min(x + 1, W - 1)
            lo = cmin[x0]
            lo = _lo(_lo(lo, cmin[x]), cmin[x1])
            hi = cmax[x0]
            hi = _hi(_hi(hi, cmax[x]), cmax[x1])
            if hi - lo > tol * z[1, x]:
                pix[n] = y * W + x
                z_near[n] = lo
                z_far[n] = hi
                n += 1
    return n


@njit
def pixel_cells(pix, W, g, Wc, out):
    """``out[k]`` = the ``g``-pixel grid cell (row-major, ``Wc`` per row) of increasing flat pixels ``pix``.

    The row advances along the sorted list (no division per pixel but the column's).
    """
    y = 0
    row_end = W
    for k in range(pix.shape[0]):
        i = pix[k]
        while i >= row_end:
            y += 1
            row_end += W
        out[k] = (y // g) * Wc + (i - (row_end - W)) // g
