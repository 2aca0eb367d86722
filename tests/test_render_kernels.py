"""Render post-processing kernels against obviously-correct NumPy / OpenCV references."""

from __future__ import annotations

import numpy as np
import pytest

from evlc_sim.kernels.render import blur_taps, decode_readout


@pytest.mark.kernel_reference
def test_decode_readout_matches_the_numpy_formula():
    rng = np.random.default_rng(1)
    H, W = 7, 11
    rgb = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
    zbuf = rng.uniform(0.0, 1.0, (H, W)).astype(np.float32)
    zbuf[2, 3] = 0.0  # nothing hit
    luma = np.array([0.2126, 0.7152, 0.0722]) / 255.0
    near, far = 0.01, 40.0
    value = np.empty((H, W), np.float32)
    depth = np.empty((H, W), np.float32)
    decode_readout(rgb, zbuf, luma, near, far, value, depth)
    ref_v = rgb[::-1].astype(np.float64) @ luma
    b = zbuf[::-1].astype(np.float64)
    with np.errstate(divide="ignore"):
        ref_z = np.where(b > 0, near * far / (b * (far - near) + near), np.inf)
    np.testing.assert_allclose(value, ref_v, rtol=1e-6)
    np.testing.assert_array_equal(depth, ref_z.astype(np.float32))
    assert np.isinf(depth[H - 1 - 2, 3])


@pytest.mark.kernel_reference
def test_blur_taps_is_the_mean_of_bilinear_remaps():
    import cv2

    rng = np.random.default_rng(2)
    H, W = 40, 60
    img = cv2.GaussianBlur(rng.uniform(0, 100, (H, W)).astype(np.float32), (5, 5), 1.5)
    du = np.full((H, W), 900.0, np.float32) + rng.normal(0, 50, (H, W)).astype(np.float32)
    dv = np.full((H, W), -400.0, np.float32)
    taus = ((np.arange(5) + 0.5) / 5 - 0.5) * 5e-3
    out = np.empty_like(img)
    blur_taps(img, du, dv, taus, out)
    gx, gy = np.meshgrid(np.arange(W, dtype=np.float32), np.arange(H, dtype=np.float32))
    ref = np.mean([cv2.remap(img, gx - du * float(t), gy - dv * float(t), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
                   for t in taus], axis=0)
    # OpenCV quantises the bilinear weights to 1/32: agreement to that resolution.
    print(np.abs(out - ref).max(), np.ptp(img))
    np.testing.assert_allclose(out, ref, atol=np.ptp(img) / 256)
    assert np.abs(out - img).max() > 1.0  # the blur does something
    one = np.empty_like(img)
    blur_taps(img, du, dv, np.zeros(1), one)
    np.testing.assert_allclose(one, img, rtol=1e-6)  # a zero-time tap is the image itself
