"""Scene-sample warp kernels against closed forms: a textured fronto-parallel plane seen by a sliding camera.

The plane ``Z = z0`` (camera frame of keyframe A) carries the value ``f(X) = 10 + 2 X`` (linear, so bilinear
resampling is exact); the camera slides along x. Every sample value has a closed form.
"""

from __future__ import annotations

import numpy as np
import pytest

from evlc_sim.kernels.warp import (
    cell_min,
    correspondences,
    depth_jumps,
    interpolate_samples,
    linear_fill,
    pixel_cells,
    sample_ends,
    scatter_column,
    square_union,
    value_range,
    warp_pixels,
)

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
    alphas = np.array([0.0, 0.3, 0.55, 0.75, 1.0])
    out = _ends(pix, alphas)
    rows = np.arange(len(pix))
    use = np.ones((1, len(alphas)), bool)
    nf = interpolate_samples(pix, rows, W, H, qa, oka, val_a, qb, okb, val_b, alphas, use, rows * 0, out)
    assert nf == 0
    for j, alpha in enumerate(alphas):
        expect, _ = _image(alpha * SHIFT_M)
        np.testing.assert_allclose(out[:, j], expect[pix], atol=1e-9)
    # A pattern that skips samples: the skipped columns are the linear fill between the made ones.
    use2 = np.array([[True, False, True, False, True]])
    out2 = _ends(pix, alphas)
    interpolate_samples(pix, rows, W, H, qa, oka, val_a, qb, okb, val_b, alphas, use2, rows * 0, out2)
    np.testing.assert_array_equal(out2[:, 2], out[:, 2])
    for j, (lo, hi) in ((1, (0, 2)), (3, (2, 4))):
        f = (alphas[j] - alphas[lo]) / (alphas[hi] - alphas[lo])
        np.testing.assert_allclose(out2[:, j], out2[:, lo] + f * (out2[:, hi] - out2[:, lo]), rtol=1e-14)


def _ends(pix, alphas):
    """A sample matrix with its end columns filled (the plane's values at A and B), the rest unset."""
    out = np.full((len(pix), len(alphas)), -1.0)
    out[:, 0] = _image(alphas[0] * SHIFT_M)[0][pix]
    out[:, -1] = _image(alphas[-1] * SHIFT_M)[0][pix]
    return out


def test_backward_warp_matches_the_plane_at_the_sample_pose():
    rays = _rays()
    val_a, dep_a = _image(0.0)
    val_b, dep_b = _image(SHIFT_M)
    pix = _inner()
    alphas = np.array([0.0, 0.2, 0.6, 1.0])
    T_a, T_b = _pose(0.0), _pose(SHIFT_M)
    T_t = [_pose(a * SHIFT_M) for a in alphas]
    inv = np.linalg.inv
    T_at = np.array([inv(T_a) @ T for T in T_t])
    T_ta = np.array([inv(T) @ T_a for T in T_t])
    T_bt = np.array([inv(T_b) @ T for T in T_t])
    T_tb = np.array([inv(T) @ T_b for T in T_t])
    rows = np.arange(len(pix))
    use = np.ones((1, len(alphas)), bool)
    out = _ends(pix, alphas)
    nf = warp_pixels(pix, rows, rays, W, H, F, F, CX, CY, DIST, val_a, dep_a, T_at, T_ta, val_b, dep_b, T_bt, T_tb,
                     alphas, use, rows * 0, 2, 0.5, 0.02, out)
    assert nf == 0
    for j, alpha in enumerate(alphas):
        expect, _ = _image(alpha * SHIFT_M)
        np.testing.assert_allclose(out[:, j], expect[pix], atol=1e-9)
    # A pixel whose surface is nowhere (infinite depth in both keyframes) falls back to the time blend.
    dep_none = np.full(W * H, np.inf)
    one = pix[:1]
    out1 = _ends(one, alphas)
    nf = warp_pixels(one, rows[:1], rays, W, H, F, F, CX, CY, DIST, val_a, dep_none, T_at, T_ta, val_b, dep_none,
                     T_bt, T_tb, alphas, use, rows[:1], 2, 0.5, 0.02, out1)
    assert nf == len(alphas) - 2
    a = alphas[1:-1]
    np.testing.assert_allclose(out1[0, 1:-1], (1 - a) * val_a[one[0]] + a * val_b[one[0]], rtol=1e-15)


@pytest.mark.kernel_reference
def test_square_union_is_the_union_of_dilations():
    import cv2

    rng = np.random.default_rng(4)
    w, h = 37, 23
    centres = np.concatenate([rng.integers(0, w * h, 40), [0, w - 1, w * h - 1, (h - 1) * w]]).astype(np.int64)
    radii = np.concatenate([rng.integers(0, 9, 40), [3, 0, 12, 30]]).astype(np.int64)
    expect = np.zeros((h, w), np.uint8)
    for r in np.unique(radii).tolist():  # the NumPy / OpenCV reference: one dilation per radius
        seed = np.zeros(w * h, np.uint8)
        seed[centres[radii == r]] = 1
        expect |= cv2.dilate(seed.reshape(h, w), np.ones((2 * r + 1, 2 * r + 1), np.uint8))
    out = np.full(w * h, 7, np.uint8)
    diff = np.zeros((h, w + 1), np.int32)
    square_union(centres, radii, w, h, out, diff)
    np.testing.assert_array_equal(out.reshape(h, w), expect)
    assert not diff.any()  # left zero for the next call
    square_union(centres[:0], radii[:0], w, h, out, diff)
    assert not out.any()


@pytest.mark.kernel_reference
def test_pixel_cells_match_numpy():
    rng = np.random.default_rng(7)
    w, h, g = 45, 33, 16
    pix = np.sort(rng.choice(w * h, 300, replace=False)).astype(np.int64)
    wc = -(-w // g)
    out = np.empty(len(pix), np.int64)
    pixel_cells(pix, w, g, wc, out)
    np.testing.assert_array_equal(out, (pix // w) // g * wc + (pix % w) // g)


@pytest.mark.kernel_reference
def test_sample_matrix_helpers_match_numpy():
    rng = np.random.default_rng(5)
    first, last = rng.random(200), rng.random(200)
    pix = np.sort(rng.choice(200, 50, replace=False)).astype(np.int64)
    out = np.full((len(pix), 6), np.nan)
    sample_ends(pix, first, last, out)
    np.testing.assert_array_equal(out[:, 0], first[pix])
    np.testing.assert_array_equal(out[:, -1], last[pix])
    alphas = np.array([0.0, 0.1, 0.35, 0.5, 0.9, 1.0])
    rows = np.flatnonzero(rng.random(len(pix)) < 0.5).astype(np.int64)
    f = (alphas[1:-1] - alphas[0]) / (alphas[-1] - alphas[0])
    expect = out.copy()
    expect[rows, 1:-1] = expect[rows, :1] + (expect[rows, -1:] - expect[rows, :1]) * f
    linear_fill(out, rows, f)
    np.testing.assert_array_equal(out, expect)  # bit for bit: the same operations
    lo_a, hi_a, lo_b, hi_b = (rng.random(200).astype(np.float32) for _ in range(4))
    lo_a[pix[3]] = np.nan
    hi_b[pix[4]] = np.nan
    lo, hi = np.empty(len(pix)), np.empty(len(pix))
    value_range(pix, lo_a, hi_a, lo_b, hi_b, 1200.0, lo, hi)
    np.testing.assert_array_equal(lo, np.minimum(lo_a[pix], lo_b[pix]).astype(np.float64) * 1200.0)
    np.testing.assert_array_equal(hi, np.maximum(hi_a[pix], hi_b[pix]).astype(np.float64) * 1200.0)
    img, expect_img = first.copy(), first.copy()
    expect_img[pix] = out[:, 2]
    scatter_column(img, pix, out, 2)
    np.testing.assert_array_equal(img, expect_img)


def _depth_scene(w=53, h=31):
    """Float32 depth with steps, a hole (inf), a NaN and a far ramp."""
    rng = np.random.default_rng(6)
    d = np.full((h, w), 3.0, np.float32)
    d[5:20, 10:30] = 1.5
    d[h - 8:, w - 12:] = np.inf
    d[:, :4] = 2.0 + rng.random((h, 4)).astype(np.float32)
    d[12, 40] = np.nan
    d[0, 0] = 0.7
    return d


@pytest.mark.kernel_reference
def test_cell_min_matches_numpy():
    d = _depth_scene()
    h, w = d.shape
    for g in (1, 4, 16):
        hc, wc = -(-h // g), -(-w // g)
        pad = np.full((hc * g, wc * g), np.inf, np.float32)  # the NumPy reference: pad, reshape, minimum
        pad[:h, :w] = d
        expect = pad.reshape(hc, g, wc, g).min(axis=(1, 3))
        out = np.empty((hc, wc), np.float32)
        cell_min(d, g, out)
        np.testing.assert_array_equal(out, expect)


@pytest.mark.kernel_reference
def test_depth_jumps_match_opencv():
    import cv2

    d = _depth_scene()
    k3 = np.ones((3, 3), np.uint8)  # the reference: 3x3 dilation / erosion of the finite depth
    z = np.where(np.isfinite(d), d, 1e6).astype(np.float32)
    z_far, z_near = cv2.dilate(z, k3).ravel(), cv2.erode(z, k3).ravel()
    expect = np.flatnonzero(z_far - z_near > 0.02 * z.ravel())
    pix = np.empty(d.size, np.int64)
    zn, zf = np.empty(d.size, np.float32), np.empty(d.size, np.float32)
    n = depth_jumps(d, 0.02, pix, zn, zf)
    assert n > 0
    np.testing.assert_array_equal(pix[:n], expect)
    np.testing.assert_array_equal(zn[:n], z_near[expect])
    np.testing.assert_array_equal(zf[:n], z_far[expect])
