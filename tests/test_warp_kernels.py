"""Scene-sample warp kernels against closed forms: a textured fronto-parallel plane seen by a sliding camera.

The plane ``Z = z0`` (camera frame of keyframe A) carries the value ``f(X) = 10 + 2 X`` (linear, so bilinear
resampling is exact); the camera slides along x. Every sample value has a closed form.
"""

from __future__ import annotations

import numpy as np

from evlc_sim.kernels.warp import correspondences, interpolate_samples, warp_pixels

W, H, F, Z0, SHIFT_M = 48, 32, 40.0, 2.0, 0.25
CX, CY = (W - 1) / 2, (H - 1) / 2
DIST = np.zeros(5)


def _rays():
    u, v = np.meshgrid(np.arange(W, dtype=float), np.arange(H, dtype=float))
    return np.ascontiguousarray(np.c_[((u - CX) / F).ravel(), ((v - CY) / F).ravel()])


def _pose(x_m):
    T = np.eye(4)
    T[0, 3] = x_m
    return T


def _image(x_cam_m):
    """Value and depth seen from a camera at x = x_cam_m (world = camera A frame)."""
    u = np.tile(np.arange(W, dtype=float), H)
    X = (u - CX) * Z0 / F + x_cam_m
    return 10.0 + 2.0 * X, np.full(W * H, Z0)


def _inner():
    # Pixels whose surface stays in view in both keyframes (no border clamping).
    u = np.arange(W * H) % W
    margin = int(np.ceil(SHIFT_M * F / Z0)) + 1
    return np.flatnonzero((u >= margin) & (u < W - margin)).astype(np.int64)


def test_correspondences_and_interpolation_follow_the_plane():
    rays = _rays()
    val_a, dep_a = _image(0.0)
    val_b, dep_b = _image(SHIFT_M)
    pix = _inner()
    T_a, T_b = _pose(0.0), _pose(SHIFT_M)
    qa, qb = np.empty((len(pix), 2)), np.empty((len(pix), 2))
    oka, okb = np.empty(len(pix), bool), np.empty(len(pix), bool)
    correspondences(pix, rays, W, H, F, F, CX, CY, DIST, dep_b, np.linalg.inv(T_a) @ T_b, dep_a, 0.0, 0.02, qa, oka)
    correspondences(pix, rays, W, H, F, F, CX, CY, DIST, dep_a, np.linalg.inv(T_b) @ T_a, dep_b, 0.0, 0.02, qb, okb)
    d_px = SHIFT_M * F / Z0
    np.testing.assert_allclose(qa[:, 0], pix % W + d_px, atol=1e-9)  # B's surface lies further right in A
    np.testing.assert_allclose(qb[:, 0], pix % W - d_px, atol=1e-9)
    assert oka.all() and okb.all()
    alphas = np.array([0.0, 0.3, 0.75, 1.0])
    out = np.full((len(pix), len(alphas)), -1.0)
    nf = interpolate_samples(pix, W, H, qa, oka, val_a, qb, okb, val_b, alphas, out)
    assert nf == 0
    for j, alpha in enumerate(alphas):
        expect, _ = _image(alpha * SHIFT_M)
        np.testing.assert_allclose(out[:, j], expect[pix], atol=1e-9)


def test_backward_warp_matches_the_plane_at_the_sample_pose():
    rays = _rays()
    val_a, dep_a = _image(0.0)
    val_b, dep_b = _image(SHIFT_M)
    pix = _inner()
    alphas = np.array([0.2, 0.6])
    T_a, T_b = _pose(0.0), _pose(SHIFT_M)
    T_t = [_pose(a * SHIFT_M) for a in alphas]
    inv = np.linalg.inv
    T_at = np.array([inv(T_a) @ T for T in T_t])
    T_ta = np.array([inv(T) @ T_a for T in T_t])
    T_bt = np.array([inv(T_b) @ T for T in T_t])
    T_tb = np.array([inv(T) @ T_b for T in T_t])
    out = np.full((len(pix), len(alphas)), -1.0)
    nf = warp_pixels(pix, rays, W, H, F, F, CX, CY, DIST, val_a, dep_a, T_at, T_ta, val_b, dep_b, T_bt, T_tb,
                     alphas, 2, 0.5, 0.02, out)
    assert nf == 0
    for j, alpha in enumerate(alphas):
        expect, _ = _image(alpha * SHIFT_M)
        np.testing.assert_allclose(out[:, j], expect[pix], atol=1e-9)
    # A pixel whose surface is nowhere (infinite depth in both keyframes) falls back to the time blend.
    dep_none = np.full(W * H, np.inf)
    one = pix[:1]
    out1 = np.full((1, len(alphas)), -1.0)
    nf = warp_pixels(one, rays, W, H, F, F, CX, CY, DIST, val_a, dep_none, T_at, T_ta, val_b, dep_none, T_bt, T_tb,
                     alphas, 2, 0.5, 0.02, out1)
    assert nf == len(alphas)
    np.testing.assert_allclose(out1[0], (1 - alphas) * val_a[one[0]] + alphas * val_b[one[0]], rtol=1e-15)
