"""LED optics: PSF energy, diffraction-spike streaks in the footprint and the boxes, streak events."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import footprint, footprint_fast, psf_weights, streak_weights

from evlc_sim import SequenceGenerator, resolve_config
from evlc_sim.sim.emission import LedOpticsConfig, decodable_speed_px_ms, footprint_box

W, H = 1280, 720
UV = np.array([640.3, 360.7])


def _box(total_lux, cfg, scene_lux=720.0):
    scene = np.full(W * H, scene_lux)
    pix, _ = footprint(UV, total_lux, scene, W, H, cfg, cfg.box_cutoff_log)
    return footprint_box(pix, W)


def _width(box):
    return (box[2] - box[0], box[3] - box[1])


def test_psf_energy_is_normalised():
    # A large streak share makes an error in the spikes' normalisation visible.
    cfg = LedOpticsConfig(streak_fraction=0.2, halo_fraction=0.05, streak_angle_deg=10.0)
    half = 400
    d = np.arange(-half, half + 1, dtype=np.float64)
    du, dv = np.meshgrid(d - 0.3, d + 0.2)
    s0, a = cfg.streak_scale_px, cfg.streak_falloff
    # Share of each ray inside the square: 1 - (1 + R / s0) ** (1 - a), R = distance to the square's edge.
    rays = []
    for phi in cfg.streak_angles_rad:
        R = half / max(abs(math.cos(phi)), abs(math.sin(phi)))
        rays.append(1 - (1 + R / s0) ** (1 - a))
    expect_streak = float(np.mean(rays))
    # Sampling the rays at pixel centres near their start loses about 1 % of them.
    assert streak_weights(du, dv, cfg).sum() == pytest.approx(expect_streak, rel=0.015)
    # Moffat beta = 1.5 inside radius R holds 1 - (1 + R^2 / a^2) ** -0.5 (a disc inside the square).
    total = psf_weights(du, dv, cfg).sum()
    halo_in = 1 - (1 + half**2 / cfg.halo_radius_px**2) ** -0.5
    expect = (1 - cfg.halo_fraction - cfg.streak_fraction) + cfg.halo_fraction * halo_in \
        + cfg.streak_fraction * expect_streak
    assert total == pytest.approx(expect, abs=0.015 * cfg.streak_fraction + 5e-4) and total <= 1.0
    # Turning the spikes off keeps the total: their share goes back to the core.
    c0 = dataclasses.replace(cfg, streak_count=0)
    assert psf_weights(du, dv, c0).sum() == pytest.approx(1 - cfg.halo_fraction * (1 - halo_in), abs=2e-3)


def test_close_bright_led_gets_streaks_beyond_the_psf_box():
    cfg = LedOpticsConfig()
    plain = dataclasses.replace(cfg, streak_count=0)
    close = 3e8  # about 0.5 m from the camera
    bs, bp = _box(close, cfg), _box(close, plain)
    assert _width(bs)[0] > 1.3 * _width(bp)[0] and _width(bs)[1] > 1.3 * _width(bp)[1]
    assert bs[0] <= bp[0] and bs[1] <= bp[1] and bs[2] >= bp[2] and bs[3] >= bp[3]
    # The spikes point where the config says: the pixel farthest from the centre lies on a ray.
    pix, w = footprint(UV, close, np.full(W * H, 720.0), W, H, cfg, cfg.box_cutoff_log)
    du, dv = pix % W - UV[0], pix // W - UV[1]
    k = int(np.argmax(du * du + dv * dv))
    ang = math.degrees(math.atan2(dv[k], du[k])) % 360
    rays = np.degrees(cfg.streak_angles_rad) % 360
    assert np.min(np.abs((ang - rays + 180) % 360 - 180)) < 3.0


def test_far_dim_led_has_no_streaks_and_length_grows_with_irradiance():
    cfg = LedOpticsConfig()
    plain = dataclasses.replace(cfg, streak_count=0)
    assert _box(1e6, cfg) == _box(1e6, plain)  # about 8 m away: the spikes stay under the cut-off
    widths = [_width(_box(t, cfg))[0] - _width(_box(t, plain))[0] for t in (1e6, 3e7, 3e8, 1e9)]
    assert widths[0] == 0 and all(b > a for a, b in zip(widths, widths[1:]))


def test_footprint_stays_small_without_streaks_firing():
    cfg = LedOpticsConfig()
    plain = dataclasses.replace(cfg, streak_count=0)
    scene = np.full(W * H, 720.0)
    p1, _ = footprint(UV, 1e6, scene, W, H, cfg)
    p0, _ = footprint(UV, 1e6, scene, W, H, plain)
    assert len(p1) <= len(p0) + 8


def test_streak_pixels_fire_events():
    # The analytic wall (board_size_m is its parameter): an LED near the image centre at 1 m.
    over = ["scene.backend=analytic", "static.distance_m=1.0", "static.board_size_m=0.2", "noise.enabled=false"]
    g = SequenceGenerator(resolve_config("static", "high", 20.0, 0.03, 0, overrides=over))
    ev = np.concatenate([g.step().events for _ in range(3)])
    cfg = g.cfg.optics
    _, scene_lux, imgs = g.led_footprints(0.0)
    cut = 2.5 * g.cfg.sensor.theta_on_log
    # Pixels the LED changes by well over a threshold only because of the spikes.
    with_streaks, _ = footprint(imgs.uv[0], imgs.total_lux[0], scene_lux, W, H, cfg, cut)
    plain, _ = footprint(imgs.uv[0], imgs.total_lux[0], scene_lux, W, H,
                         dataclasses.replace(cfg, streak_count=0), cut)
    only = np.setdiff1d(with_streaks, plain)
    assert len(only) >= 30
    fired = np.isin(only, ev["y"].astype(np.int64) * W + ev["x"])
    assert fired.mean() > 0.9


@settings(max_examples=40, deadline=None)
@given(
    u=st.floats(-1.5, 1280.5), v=st.floats(-1.5, 720.5), log_total=st.floats(2.0, 9.0),
    lux=st.sampled_from([10.0, 600.0, 1200.0, 30000.0]), streaks=st.sampled_from([0, 4, 6]),
    seed=st.integers(0, 2**31 - 1), sigma=st.one_of(st.none(), st.floats(0.3, 4.0)),
)
@pytest.mark.kernel_reference
def test_footprint_kernel_equals_numpy_reference(u, v, log_total, lux, streaks, seed, sigma):
    """footprint_fast (numba) gives footprint's pixels and weights (to rounding) on any LED image, in focus
    (None: the config's core) or defocused (a wider core)."""

    cfg = dataclasses.replace(LedOpticsConfig(), streak_count=streaks)
    rng = np.random.default_rng(seed)
    scene = lux * rng.uniform(0.3, 1.0, 1280 * 720)
    uv = np.array([u, v])
    a = footprint(uv, 10.0 ** log_total, scene, 1280, 720, cfg, sigma_px=sigma)
    b = footprint_fast(uv, 10.0 ** log_total, scene, 1280, 720, cfg, sigma_px=sigma)
    assert np.array_equal(a[0], b[0])
    assert np.allclose(a[1], b[1], rtol=1e-10, atol=0.0)


@pytest.mark.kernel_reference
@settings(max_examples=25, deadline=None)
@given(n=st.integers(1, 6), seed=st.integers(0, 2**31 - 1), streaks=st.sampled_from([0, 6]))
def test_footprint_imager_many_leds_equals_the_reference_led_by_led(n, seed, streaks):
    """One call for N LEDs (shared scratch, overlapping footprints, invisible ones) = footprint() per LED."""
    from evlc_sim.sim.emission import FootprintImager

    cfg = dataclasses.replace(LedOpticsConfig(), streak_count=streaks)
    rng = np.random.default_rng(seed)
    scene = 600.0 * rng.uniform(0.05, 1.0, W * H)
    uv = np.c_[rng.uniform(-3, W + 3, n), rng.uniform(-3, H + 3, n)]
    uv[rng.uniform(size=n) < 0.2] = np.nan  # not visible
    uv[1:2] = uv[:1] + rng.uniform(-5, 5, 2) if n > 1 else uv[1:2]  # two footprints overlapping
    total = 10.0 ** rng.uniform(2.0, 8.0, n)
    sigma = rng.uniform(0.5, 3.0, n)  # each LED its own defocus
    imager = FootprintImager(W, H, cfg)
    for _ in range(2):  # the scratch is reused across calls
        pix, led, w = imager.footprints(uv, total, scene, None, 30.0, sigma)
        for j in range(n):
            ref_pix, ref_w = footprint(uv[j], total[j], scene, W, H, cfg, None, 30.0, sigma[j])
            assert np.array_equal(pix[led == j], ref_pix)
            assert np.allclose(w[led == j], ref_w, rtol=1e-10, atol=0.0)
        assert np.all(np.diff(led) >= 0)


def test_footprint_on_black_pixels_keeps_the_lit_ones_like_the_reference():
    """A scene with black pixels (rendered 0 lux: a dark texel at an extreme texture contrast, as a refit
    reached) gives the reference's footprint (every lit black pixel kept), not a ZeroDivisionError."""
    from evlc_sim.sim.emission import FootprintImager

    cfg = LedOpticsConfig()
    rng = np.random.default_rng(3)
    scene = 600.0 * rng.uniform(0.05, 1.0, W * H)
    black = rng.uniform(size=W * H) < 0.3
    scene[black] = 0.0
    uv = np.array([[640.3, 360.7], [100.2, 50.9]])
    total = np.array([1e6, 3e3])
    pix, led, w = FootprintImager(W, H, cfg).footprints(uv, total, scene, None, 30.0)
    for j in range(2):
        with np.errstate(divide="ignore", invalid="ignore"):
            ref_pix, ref_w = footprint(uv[j], total[j], scene, W, H, cfg, None, 30.0)
        assert np.array_equal(pix[led == j], ref_pix)
        assert np.allclose(w[led == j], ref_w, rtol=1e-10, atol=0.0)
    on_black = black[pix]
    assert on_black.sum() > 10 and np.all(w[on_black] > 0)


@pytest.mark.parametrize("key", ["cutoff_log", "box_cutoff_log"])
def test_zero_footprint_cutoff_is_a_user_error(key):
    from evlc_sim.errors import EvlcError

    with pytest.raises(EvlcError, match=key):
        resolve_config("static", "medium", 1200, 0.01, 7, overrides=[f"optics.{key}=0"])


def test_decodable_speed_is_the_psf_core_crossed_in_the_given_time():
    """The core diameter of :func:`decodable_speed_px_ms` against a brute-force count: the widest row of pixel
    centres (0.01 px grid) where the Gaussian core's share of the flux changes the log intensity by the core
    level; brighter LEDs get wider cores, and an LED whose peak falls short gets none."""
    cfg = LedOpticsConfig()
    bg, core, time_ms = 600.0, 1.07, 16.8
    share = 1.0 - cfg.halo_fraction - cfg.streak_fraction
    x = np.arange(-20.0, 20.0, 0.01)
    speeds = []
    for d, sigma in ((2.0, 1.4), (3.6, 1.0), (10.0, 0.8), (15.0, 0.8)):
        total = cfg.luminous_intensity_cd / d ** 2 * math.pi * 1646.0 ** 2
        e = share * total / (2 * math.pi * sigma ** 2) * np.exp(-x ** 2 / (2 * sigma ** 2))
        width = np.ptp(x[np.log1p(e / bg) >= core])
        v = float(decodable_speed_px_ms(total, sigma, bg, cfg, core, time_ms))
        assert abs(v * time_ms - width) < 0.03
        speeds.append(v)
    assert np.all(np.diff(speeds) < 0)  # farther, dimmer: slower
    assert float(decodable_speed_px_ms(1.0, 0.8, bg, cfg, core, time_ms)) == 0.0


def _thin_lens_disk_px(s_m, focus_m, f_m, n, pitch_m):  # focus_m inf: at infinity
    """The blur disk by the thin-lens equation itself: image distances ``v = f s / (s - f)``, the sensor at the
    focused image, the cone of the aperture ``D = f / N`` cut there: ``D |v - v_f| / v``."""
    v = f_m * s_m / (s_m - f_m)
    v_f = f_m if math.isinf(focus_m) else f_m * focus_m / (focus_m - f_m)
    return f_m / n * abs(v - v_f) / v / pitch_m


@pytest.mark.parametrize("lens, width", [("8mm", 1280), ("16mm", 1280), ("8mm", 320)])
@pytest.mark.parametrize("n, focus_m", [(1.4, math.inf), (2.0, 3.0), (2.8, 1.5)])
def test_defocus_sigma_is_the_thin_lens_blur_disk(lens, width, n, focus_m):
    """:func:`led_sigma_px` against the thin-lens equation solved directly: the disk's ``b / 4`` in quadrature
    with the core, zero defocus at the focus distance, none with ``defocus`` off; a binned readout has the
    same blur in coarser pixels (the lens is the same)."""
    from evlc_sim.calibration import CalibrationConfig, default_calibration
    from evlc_sim.sim.emission import led_sigma_px

    cam = default_calibration(CalibrationConfig(event_lens=lens), (width, width * 9 // 16)).event
    f_m = {"8mm": 8e-3, "16mm": 16e-3}[lens]
    pitch = 4.86e-6 * 1280 / width
    cfg = LedOpticsConfig(f_number=n, focus_dpt=1.0 / focus_m)
    depth = np.array([0.5, 1.0, 2.0, 3.0, 6.0, 14.0])
    got = led_sigma_px(depth, cam, cfg)
    want = np.sqrt(cfg.psf_sigma_px ** 2 + (np.array([_thin_lens_disk_px(s, focus_m, f_m, n, pitch)
                                                      for s in depth]) / 4) ** 2)
    assert np.allclose(got, want, rtol=1e-9)
    if not math.isinf(focus_m):
        assert float(led_sigma_px(np.array([focus_m]), cam, cfg)[0]) == pytest.approx(cfg.psf_sigma_px)
    in_focus = dataclasses.replace(cfg, defocus=False)
    assert np.all(led_sigma_px(depth, cam, in_focus) == cfg.psf_sigma_px)


def test_defocus_spreads_the_flux_it_keeps():
    """A defocused LED lights more pixels with the same flux: the footprint's weights add up to the same total
    (to the share its cut-off drops), its peak falls as 1 / sigma^2, and its box grows."""
    cfg = LedOpticsConfig(streak_count=0)
    scene = np.full(W * H, 600.0)
    total = 3e6
    p1, w1 = footprint(UV, total, scene, W, H, cfg, 1e-6, sigma_px=0.8)
    p2, w2 = footprint(UV, total, scene, W, H, cfg, 1e-6, sigma_px=1.6)
    assert w2.sum() == pytest.approx(w1.sum(), rel=1e-3)
    core = 1.0 - cfg.halo_fraction
    assert w2.max() < 0.4 * w1.max() and w2.max() > 0.2 * core * total / (2 * math.pi * 1.6 ** 2)
    b1 = footprint_box(footprint(UV, total, scene, W, H, cfg, cfg.box_cutoff_log, sigma_px=0.8)[0], W)
    b2 = footprint_box(footprint(UV, total, scene, W, H, cfg, cfg.box_cutoff_log, sigma_px=1.6)[0], W)
    assert _width(b2)[0] > _width(b1)[0]


@pytest.mark.parametrize("over", ["optics.focus_dpt=-0.5", "optics.focus_dpt=25", "optics.f_number=0"])
def test_impossible_lens_settings_are_user_errors(over):
    from evlc_sim.errors import EvlcError

    with pytest.raises(EvlcError, match="f_number > 0 and focus_dpt in 0..20"):
        resolve_config("static", "medium", 1200, 0.01, 7, overrides=[over])
    cfg = resolve_config("static", "medium", 1200, 0.01, 7, overrides=["optics.focus_dpt=0.5", "optics.f_number=2.8"])
    assert cfg.optics.focus_dpt == 0.5 and cfg.optics.f_number == 2.8
