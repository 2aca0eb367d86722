"""Contrast Maximization kernels: warps with their Jacobians, and the Gaussian IWE's variance + gradient.

The image of warped events (IWE) is the paper's: every warped event adds a sampled Gaussian
``N(p; x'_k, sigma^2 I)`` (sigma = 1 px) to the pixels ``p`` of a (2r+1)^2 footprint around
``round(x'_k)`` (r = 2 by default, see :class:`evlc_sim.pipeline.cmax.CMaxConfig`), lowered by its value at the
footprint's edge so that it is continuous. The objective is the variance of the IWE over a canvas of ``area``
pixels (the sensor), ``var = sum(I^2) / area - mu^2`` with ``mu = sum(I) / area``; pixels outside the
footprints are zero and need no work, so every pass costs O(events x footprint), not O(image).

Gradient (exact for this IWE): ``d var / d theta = 2 / area * sum_k sum_p (I(p) - mu) dN_k(p)/dx' . J_k``
with ``dN/dx' = exp(..) (p - x') / sigma^2 / (2 pi sigma^2)`` and ``J_k = dx'_k / d theta`` from the warp kernels.

Canvas: the caller passes a zeroed float64 image and the integer origin ``(ox, oy)`` of its pixel (0, 0);
footprints that do not fit are skipped (the caller sizes the canvas from the warped events' bounds). The
kernel zeroes the footprints it touched before returning, so the canvas is ready for the next call.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit


@njit
def warp_flow_kernel(x, y, tn, vx, vy, xw, yw, jac):
    """2-DOF feature flow: ``x' = x - tn * v`` (v in pixels per window, tn normalised time).

    Args:
        x, y: (N,) float64 event pixel coordinates.
        tn: (N,) float64 ``(t - t_ref) / window``.
        vx, vy: flow in pixels per window.
        xw, yw: (N,) float64 outputs, warped coordinates.
        jac: (N, 2, 2) float64 output, ``d (x', y') / d (vx, vy)``.
    """
    for k in range(x.shape[0]):
        s = tn[k]
        xw[k] = x[k] - s * vx
        yw[k] = y[k] - s * vy
        jac[k, 0, 0] = -s
        jac[k, 0, 1] = 0.0
        jac[k, 1, 0] = 0.0
        jac[k, 1, 1] = -s


@njit
def _rodrigues(p0, p1, p2, R):
    """``R = exp(phi^)`` for phi = (p0, p1, p2); returns ``(b, c, th2)`` for the left Jacobian
    ``J_l = I + b K + c K^2`` (``R = I + a K + b K^2``). Small angles use Taylor series of a, b, c (exact
    to double precision below 0.01 rad, to 1e-10 below 0.2 rad), which avoids sqrt, sin and cos."""
    th2 = p0 * p0 + p1 * p1 + p2 * p2
    if th2 < 0.04:
        t4 = th2 * th2
        a = 1.0 - th2 / 6.0 + t4 / 120.0 - t4 * th2 / 5040.0
        b = 0.5 - th2 / 24.0 + t4 / 720.0 - t4 * th2 / 40320.0
        c = 1.0 / 6.0 - th2 / 120.0 + t4 / 5040.0 - t4 * th2 / 362880.0
    else:
        th = math.sqrt(th2)
        a = math.sin(th) / th
        b = (1.0 - math.cos(th)) / th2
        c = (th - math.sin(th)) / (th2 * th)
    # K = [phi]_x, K^2 = phi phi^T - th2 I
    R[0, 0] = 1.0 + b * (p0 * p0 - th2)
    R[0, 1] = -a * p2 + b * p0 * p1
    R[0, 2] = a * p1 + b * p0 * p2
    R[1, 0] = a * p2 + b * p1 * p0
    R[1, 1] = 1.0 + b * (p1 * p1 - th2)
    R[1, 2] = -a * p0 + b * p1 * p2
    R[2, 0] = -a * p1 + b * p2 * p0
    R[2, 1] = a * p0 + b * p2 * p1
    R[2, 2] = 1.0 + b * (p2 * p2 - th2)
    return b, c, th2


@njit
def warp_rotation_kernel(bx, by, tn, w0, w1, w2, fx, fy, cx, cy, xw, yw, jac):
    """3-DOF rotation on calibrated coordinates: ``x'^h ~ exp(tn * omega^) x^h``, projected with K.

    ``omega`` is the camera's angular velocity in radians per window (camera frame), so that the
    camera orientation at ``t`` relative to ``t_ref`` is ``exp(tn omega^)``. The Jacobian is exact:
    ``d b'/d omega = -tn [b']_x J_l(tn omega)`` chained with the pinhole projection.

    Args:
        bx, by: (N,) float64 undistorted normalised coordinates (x/z, y/z) of the events.
        tn: (N,) float64 normalised time.
        w0, w1, w2: angular velocity, radians per window.
        fx, fy, cx, cy: pinhole intrinsics of the IWE (pixels).
        xw, yw: (N,) float64 outputs, warped pixel coordinates (undistorted image).
        jac: (N, 2, 3) float64 output, ``d (x', y') / d omega``.
    """
    R = np.empty((3, 3))
    J = np.empty((3, 3))
    for k in range(bx.shape[0]):
        s = tn[k]
        p0, p1, p2 = s * w0, s * w1, s * w2
        b, c, th2 = _rodrigues(p0, p1, p2, R)
        X = R[0, 0] * bx[k] + R[0, 1] * by[k] + R[0, 2]
        Y = R[1, 0] * bx[k] + R[1, 1] * by[k] + R[1, 2]
        Z = R[2, 0] * bx[k] + R[2, 1] * by[k] + R[2, 2]
        if Z < 1e-6:
            Z = 1e-6
        iz = 1.0 / Z
        xw[k] = fx * X * iz + cx
        yw[k] = fy * Y * iz + cy
        # left Jacobian J_l = I + b K + c K^2, K = [phi]_x
        J[0, 0] = 1.0 + c * (p0 * p0 - th2)
        J[0, 1] = -b * p2 + c * p0 * p1
        J[0, 2] = b * p1 + c * p0 * p2
        J[1, 0] = b * p2 + c * p1 * p0
        J[1, 1] = 1.0 + c * (p1 * p1 - th2)
        J[1, 2] = -b * p0 + c * p1 * p2
        J[2, 0] = -b * p1 + c * p2 * p0
        J[2, 1] = b * p0 + c * p2 * p1
        J[2, 2] = 1.0 + c * (p2 * p2 - th2)
        # d b' / d phi = -[b']_x J ; [b']_x rows: (0, -Z, Y), (Z, 0, -X), (-Y, X, 0)
        # projection rows: du/db' = fx (1/Z, 0, -X/Z^2), dv/db' = fy (0, 1/Z, -Y/Z^2)
        # du/dphi = -(du/db') [b']_x J
        u0 = fx * iz
        u2 = -fx * X * iz * iz
        v1 = fy * iz
        v2 = -fy * Y * iz * iz
        # row vector r = du/db' [b']_x : r_j = sum_i du_i * S[i, j]
        ru0 = u2 * (-Y)
        ru1 = u0 * (-Z) + u2 * X
        ru2 = u0 * Y
        rv0 = v1 * Z + v2 * (-Y)
        rv1 = v2 * X
        rv2 = v1 * (-X)
        for j in range(3):
            jac[k, 0, j] = -s * (ru0 * J[0, j] + ru1 * J[1, j] + ru2 * J[2, j])
            jac[k, 1, j] = -s * (rv0 * J[0, j] + rv1 * J[1, j] + rv2 * J[2, j])


@njit
def rotate_points_kernel(bx, by, t_us, t_ref_us, window_us, w0, w1, w2, bin_us, R_anchor, fx, fy, cx, cy,
                         xw, yw):
    """Map many events through ``R_anchor @ exp(tn omega^)``, recomputing the rotation once per ``bin_us``.

    For motion-compensating every event of a window (up to a few 100k), the rotation is evaluated at
    the centre of each ``bin_us`` time bin (events are time-sorted), an error of at most
    ``bin_us / 2 * |omega|``; the result is projected with ``(fx, fy, cx, cy)``.

    Args:
        bx, by: (N,) float64 undistorted normalised coordinates.
        t_us: (N,) int64 times; t_ref_us, window_us: reference time and window length (tn = (t - ref) / T).
        w0, w1, w2: angular velocity, radians per window.
        bin_us: time bin of the rotation cache.
        R_anchor: (3, 3) rotation applied after the window's motion.
        fx, fy, cx, cy: output pinhole.
        xw, yw: (N,) float64 outputs.
    """
    E = np.empty((3, 3))
    R = np.empty((3, 3))
    cur_bin = np.int64(-1) << 62
    for k in range(bx.shape[0]):
        bn = (t_us[k] - t_ref_us) // bin_us
        if bn != cur_bin:
            cur_bin = bn
            s = ((bn + 0.5) * bin_us) / window_us
            _rodrigues(s * w0, s * w1, s * w2, E)
            for i in range(3):
                for j in range(3):
                    R[i, j] = R_anchor[i, 0] * E[0, j] + R_anchor[i, 1] * E[1, j] + R_anchor[i, 2] * E[2, j]
        X = R[0, 0] * bx[k] + R[0, 1] * by[k] + R[0, 2]
        Y = R[1, 0] * bx[k] + R[1, 1] * by[k] + R[1, 2]
        Z = R[2, 0] * bx[k] + R[2, 1] * by[k] + R[2, 2]
        if Z < 1e-6:
            Z = 1e-6
        xw[k] = fx * X / Z + cx
        yw[k] = fy * Y / Z + cy


@njit
def _weights(u, c0, nt, inv2s2, e_step, cut, g, e):
    """1-D footprint weights at pixels ``c0 .. c0 + nt - 1`` of a Gaussian centred at ``u``.

    ``e[a] = exp(-(c0 + a - u)^2 / (2 sigma^2))`` by the recurrence
    ``e[a+1] = e[a] * exp(-(2 d + 1) / (2 sigma^2))`` (two exponentials per axis instead of nt), and
    ``g[a] = max(e[a] - cut, 0)``, the Gaussian lowered by its value ``cut`` at the footprint's edge so
    that an event's weights go to zero continuously as pixels enter or leave its footprint.
    Returns ``sum(g)``.
    """
    d = c0 - u
    ea = math.exp(-d * d * inv2s2)
    ratio = math.exp(-(2.0 * d + 1.0) * inv2s2)
    tot = 0.0
    for a in range(nt):
        e[a] = ea
        w = ea - cut
        if w < 0.0:
            w = 0.0
        g[a] = w
        tot += w
        ea *= ratio
        ratio *= e_step
    return tot


@njit
def iwe_variance_grad_kernel(xw, yw, jac, sigma, r, area, img, ox, oy, grad, work, foot):
    """Variance of the Gaussian IWE and its gradient with respect to the warp parameters.

    Each event's weight at pixel p is ``w(p_x - x') w(p_y - y') / (2 pi sigma^2)`` with
    ``w(d) = exp(-d^2 / (2 sigma^2)) - exp(-R^2 / (2 sigma^2))`` on the footprint ``|d| <= R``,
    ``R = r + 1/2`` (a Gaussian lowered by its value at R, 4 % of its peak at R = 2.5 sigma, 0.2 % at 3.5
    sigma, so that the IWE, and so the objective, is continuous in the warp parameters).

    Args:
        xw, yw: (N,) float64 warped coordinates (pixels).
        jac: (N, 2, D) float64 ``d (x', y') / d theta``.
        sigma: Gaussian standard deviation in pixels (the paper's epsilon).
        r: footprint half-width in pixels (the footprint is (2r+1)^2 pixels around round(x')).
        area: canvas area in pixels for the variance (the sensor's width x height).
        img: (Hc, Wc) float64 zeroed canvas; pixel (r, c) is image pixel (oy + r, ox + c).
        ox, oy: canvas origin.
        grad: (D,) float64 output.
        work: (4, >= N, >= 2r+1) float64 scratch (footprint weights).
        foot: (2, >= N) int64 scratch (footprint corners).

    Returns:
        The variance (pixels are in events per pixel).
    """
    nt = 2 * r + 1
    inv2s2 = 1.0 / (2.0 * sigma * sigma)
    inv_s2 = 1.0 / (sigma * sigma)
    e_step = math.exp(-2.0 * inv2s2)
    R = r + 0.5
    cut = math.exp(-R * R * inv2s2)
    norm = 1.0 / (2.0 * math.pi * sigma * sigma)
    H, W = img.shape
    n = xw.shape[0]
    D = jac.shape[2]
    gx = work[0]
    gy = work[1]
    ex = work[2]
    ey = work[3]
    c0s = foot[0]
    r0s = foot[1]
    total = 0.0
    for k in range(n):
        u = xw[k] - ox
        v = yw[k] - oy
        c0 = int(math.floor(u + 0.5)) - r
        r0 = int(math.floor(v + 0.5)) - r
        if c0 < 0 or r0 < 0 or c0 + nt > W or r0 + nt > H:
            c0s[k] = -1
            continue
        c0s[k] = c0
        r0s[k] = r0
        sx = _weights(u, c0, nt, inv2s2, e_step, cut, gx[k], ex[k])
        sy = _weights(v, r0, nt, inv2s2, e_step, cut, gy[k], ey[k])
        total += sx * sy * norm
        for b in range(nt):
            row = img[r0 + b]
            wy = gy[k, b] * norm
            for a in range(nt):
                row[c0 + a] += wy * gx[k, a]
    mu = total / area
    sq = 0.0
    for i in range(D):
        grad[i] = 0.0
    for k in range(n):
        c0 = c0s[k]
        if c0 < 0:
            continue
        r0 = r0s[k]
        u = xw[k] - ox
        v = yw[k] - oy
        sgx = 0.0
        for a in range(nt):
            sgx += gx[k, a]
        dxs = 0.0
        dys = 0.0
        for b in range(nt):
            row = img[r0 + b]
            s0 = 0.0
            s1 = 0.0
            for a in range(nt):
                A = row[c0 + a] - mu
                s0 += A * gx[k, a]
                s1 += A * ex[k, a] * (c0 + a - u)
            sq += gy[k, b] * (s0 + mu * sgx)
            dxs += gy[k, b] * s1
            dys += ey[k, b] * (r0 + b - v) * s0
        dxs *= inv_s2 * norm
        dys *= inv_s2 * norm
        for i in range(D):
            grad[i] += dxs * jac[k, 0, i] + dys * jac[k, 1, i]
    for k in range(n):
        c0 = c0s[k]
        if c0 < 0:
            continue
        r0 = r0s[k]
        for b in range(nt):
            row = img[r0 + b]
            for a in range(nt):
                row[c0 + a] = 0.0
    for i in range(D):
        grad[i] *= 2.0 / area
    return sq * norm / area - mu * mu


@njit
def splat_gaussian_kernel(xw, yw, sigma, r, img, ox, oy):
    """Accumulate the IWE of :func:`iwe_variance_grad_kernel` into ``img`` (not zeroed afterwards)."""
    nt = 2 * r + 1
    inv2s2 = 1.0 / (2.0 * sigma * sigma)
    e_step = math.exp(-2.0 * inv2s2)
    R = r + 0.5
    cut = math.exp(-R * R * inv2s2)
    norm = 1.0 / (2.0 * math.pi * sigma * sigma)
    H, W = img.shape
    gx = np.empty(nt)
    gy = np.empty(nt)
    e = np.empty(nt)
    for k in range(xw.shape[0]):
        u = xw[k] - ox
        v = yw[k] - oy
        c0 = int(math.floor(u + 0.5)) - r
        r0 = int(math.floor(v + 0.5)) - r
        if c0 < 0 or r0 < 0 or c0 + nt > W or r0 + nt > H:
            continue
        _weights(u, c0, nt, inv2s2, e_step, cut, gx, e)
        _weights(v, r0, nt, inv2s2, e_step, cut, gy, e)
        for b in range(nt):
            for a in range(nt):
                img[r0 + b, c0 + a] += gy[b] * gx[a] * norm


@njit
def canvas_events_kernel(ev, on_only, rotation, lut, sensor_w, t0_us, window_us, th0, th1, th2, off_x, off_y,
                         R_anchor, bin_us, fx, fy, cx, cy, margin, canvas_w, canvas_h, out):
    """Motion-compensate a window's events onto the stabilised canvas (rounded to canvas pixels).

    Flow (``rotation`` False): ``u = x - (off + s * theta) + margin`` with ``s = (t - t0) / window``.
    Rotation: ``u = pi_K(R_anchor exp(s omega^) b(x)) + margin`` with ``b`` from the bearing look-up
    table and the rotation recomputed once per ``bin_us`` (events are time-sorted).

    Args:
        ev: (N,) structured events (x, y, t, p), time-sorted.
        on_only: drop OFF events (the decoder reads only ON events).
        rotation: True for the rotation warp.
        lut: (W*H, 2) float32 undistorted normalised coordinates per sensor pixel (rotation).
        sensor_w: sensor width (LUT index = y * sensor_w + x).
        t0_us, window_us: the window start and length.
        th0, th1, th2: flow (th0, th1) in px per window, or angular velocity in rad per window.
        off_x, off_y: integrated flow at the window start (flow).
        R_anchor: (3, 3) integrated rotation at the window start (rotation).
        bin_us: rotation cache bin.
        fx, fy, cx, cy: pinhole of the rotation canvas (without the margin).
        margin: canvas margin in pixels.
        canvas_w, canvas_h: canvas size.
        out: (>= N,) structured output events; x, y are canvas pixels.

    Returns:
        Number of events written (events that leave the canvas are dropped; order is kept).
    """
    E = np.empty((3, 3))
    R = np.empty((3, 3))
    cur_bin = np.int64(-1) << 62
    m = 0
    for k in range(ev.shape[0]):
        e = ev[k]
        if on_only and e["p"] == 0:
            continue
        s = (e["t"] - t0_us) / window_us
        if not rotation:
            u = e["x"] - (off_x + s * th0) + margin
            v = e["y"] - (off_y + s * th1) + margin
        else:
            bn = (e["t"] - t0_us) // bin_us
            if bn != cur_bin:
                cur_bin = bn
                sb = ((bn + 0.5) * bin_us) / window_us
                _rodrigues(sb * th0, sb * th1, sb * th2, E)
                for i in range(3):
                    for j in range(3):
                        R[i, j] = R_anchor[i, 0] * E[0, j] + R_anchor[i, 1] * E[1, j] + R_anchor[i, 2] * E[2, j]
            li = np.int64(e["y"]) * sensor_w + np.int64(e["x"])
            bx = np.float64(lut[li, 0])
            by = np.float64(lut[li, 1])
            X = R[0, 0] * bx + R[0, 1] * by + R[0, 2]
            Y = R[1, 0] * bx + R[1, 1] * by + R[1, 2]
            Z = R[2, 0] * bx + R[2, 1] * by + R[2, 2]
            if Z < 1e-6:
                continue
            u = fx * X / Z + cx + margin
            v = fy * Y / Z + cy + margin
        ui = math.floor(u + 0.5)
        vi = math.floor(v + 0.5)
        if ui < 0 or vi < 0 or ui >= canvas_w or vi >= canvas_h:
            continue
        o = out[m]
        o["x"] = np.uint16(ui)
        o["y"] = np.uint16(vi)
        o["t"] = e["t"]
        o["p"] = e["p"]
        m += 1
    return m


@njit
def bearing_table_kernel(width, height, fx, fy, cx, cy, k1, k2, p1, p2, k3, out):
    """Undistorted normalised coordinates of every pixel (OpenCV plumb-bob model), by fixed-point iteration.

    The same iteration as OpenCV's ``undistortPoints``, run until the update is below 1e-14 (at most 100
    times), for every pixel centre ``(x, y)``.

    Args:
        width, height: sensor size.
        fx, fy, cx, cy: intrinsics; k1, k2, p1, p2, k3: distortion.
        out: (height * width, 2) float32 output ``(x/z, y/z)``.
    """
    for y in range(height):
        for x in range(width):
            xd = (x - cx) / fx
            yd = (y - cy) / fy
            u = xd
            v = yd
            for _ in range(100):
                r2 = u * u + v * v
                rad = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
                dx = 2.0 * p1 * u * v + p2 * (r2 + 2.0 * u * u)
                dy = p1 * (r2 + 2.0 * v * v) + 2.0 * p2 * u * v
                nu = (xd - dx) / rad
                nv = (yd - dy) / rad
                done = abs(nu - u) + abs(nv - v) < 1e-14
                u = nu
                v = nv
                if done:
                    break
            out[y * width + x, 0] = u
            out[y * width + x, 1] = v
