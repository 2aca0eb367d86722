"""Background activity and hot pixels: rate model, statistics, determinism, kernel vs reference."""

import numpy as np
import pytest
from reference import noise_bins_reference

from evlc_sim import SequenceGenerator, resolve_config
from evlc_sim.events import SOURCE_HOT_PIXEL, SOURCE_NOISE, is_time_sorted
from evlc_sim.kernels import noise as kn
from evlc_sim.sim.noise import NoiseConfig, NoiseModel, background_rates_hz

W, H = 96, 64
THETA = NoiseConfig().theta_ref_log


def _lux_map(lo=0.1, hi=1e4):
    """Illuminance growing log-uniformly along the columns (a wall from almost dark to daylight)."""
    col = np.logspace(np.log10(lo), np.log10(hi), W)
    return np.ascontiguousarray(np.tile(col, H))


def _model(seed=0, **kw):
    cfg = NoiseConfig(**kw)
    return NoiseModel(cfg, W, H, THETA, THETA, 1000, np.random.default_rng(seed))


def _run(model, e, bounds):
    evs, srcs = [], []
    for a, b in zip(bounds[:-1], bounds[1:]):
        ev, src = model.process(e, int(a), int(b))
        evs.append(ev)
        srcs.append(src)
    return np.concatenate(evs), np.concatenate(srcs)


def test_rate_vs_lux_follows_the_model():
    p = NoiseConfig().rate_params(THETA, THETA)
    lux = np.logspace(-2, 5, 200)
    on, off = background_rates_hz(lux, p)
    # OFF (shot noise only) falls monotonically with light.
    assert np.all(np.diff(off) < 0)
    # ON falls (shot noise) down to the analytic minimum of shot + leak, then rises (leak).
    cfg = NoiseConfig()
    a, e0, ef = cfg.shot_on_exponent, cfg.e_shot_ref_lux, cfg.e_floor_lux
    k = p[kn.R_LEAK_PER_LUX]
    # d/dE [s ((e0+ef)/(E+ef))^a + k E] = 0  =>  E + ef = (a s (e0+ef)^a / k)^(1/(1+a))
    e_min = (a * p[kn.R_SHOT_ON] * (e0 + ef) ** a / k) ** (1 / (1 + a)) - ef
    assert np.all(np.diff(on[lux < e_min * 0.9]) < 0)
    assert np.all(np.diff(on[lux > e_min * 1.1]) > 0)
    # Sourced magnitudes (IEBCS maps): ~5 / 4 Hz at 0.1 lux, ON ~0.1 Hz and OFF ~0 at 161 lux and 3 klux.
    on_ref, off_ref = background_rates_hz(np.array([0.1, 161.0, 3000.0]), p)
    assert on_ref[0] == pytest.approx(5.0 + k * 0.1) and off_ref[0] == pytest.approx(4.0)
    assert 0.05 < on_ref[1] < 0.2 and off_ref[1] < 0.01
    assert 0.07 < on_ref[2] < 0.15 and off_ref[2] < 0.001
    # The kernel's scalar formula is the vectorised one.
    for e, a_on, a_off in zip(lux[::17], on[::17], off[::17]):
        assert kn.rate_on_off(e, p) == pytest.approx((a_on, a_off), rel=1e-12)


def test_higher_thresholds_mean_less_noise():
    cfg = NoiseConfig()
    on_lo, off_lo = background_rates_hz(np.array([10.0]), cfg.rate_params(0.1, 0.1))
    on_hi, off_hi = background_rates_hz(np.array([10.0]), cfg.rate_params(0.5, 0.5))
    assert on_hi[0] < on_lo[0] and off_hi[0] < off_lo[0]


def test_poisson_sampler_mean_and_variance():
    for lam in (0.3, 5.0, 37.0):
        x = np.array([kn.poisson(np.uint64(7), np.uint64(s), lam) for s in range(4000)])
        se = np.sqrt(lam / len(x))
        assert abs(x.mean() - lam) < 5 * se
        assert x.var() == pytest.approx(lam, rel=0.15)


def test_measured_rates_match_configured_rates():
    m = _model(hot_pixel_fraction=2e-3)
    e = _lux_map()
    T = 2_000_000
    ev, src = _run(m, e, [0, 700_000, T])
    on_hz, off_hz = background_rates_hz(e, m.params)
    bg = src == SOURCE_NOISE
    pix = ev["y"].astype(np.int64) * W + ev["x"]
    # Per column band (8 bands from dark to bright) and polarity: counts within 5 Poisson sigmas.
    band = (np.arange(W * H) % W) * 8 // W
    for pol, rate in ((1, on_hz), (0, off_hz)):
        got = np.bincount(band[pix[bg & (ev["p"] == pol)]], minlength=8)
        expect = np.bincount(band, weights=rate * T * 1e-6, minlength=8)
        assert np.all(np.abs(got - expect) <= 5 * np.sqrt(expect) + 3), (pol, got, expect)
    # Hot pixels: each at its own rate.
    hot = src == SOURCE_HOT_PIXEL
    assert set(np.unique(pix[hot])) <= set(m.hot_pix.tolist())
    idx = np.searchsorted(m.hot_pix, pix[hot])
    got = np.bincount(idx, minlength=len(m.hot_pix))
    expect = m.hot_rate_hz * T * 1e-6
    assert np.all(np.abs(got - expect) <= 5 * np.sqrt(expect) + 3)
    assert np.array_equal(got, m.hot_events)
    assert m.stats.background_on + m.stats.background_off == int(bg.sum())
    assert is_time_sorted(ev)


def test_hot_pixels_are_fixed_by_the_seed():
    a, b, c = _model(0, hot_pixel_fraction=1e-3), _model(0, hot_pixel_fraction=1e-3), _model(1, hot_pixel_fraction=1e-3)
    assert len(a.hot_pix) == round(1e-3 * W * H)
    assert np.array_equal(a.hot_pix, b.hot_pix) and np.array_equal(a.hot_rate_hz, b.hot_rate_hz)
    assert not np.array_equal(a.hot_pix, c.hot_pix)
    # Whatever the light, the same pixels are hot.
    ev1, s1 = a.process(_lux_map(0.1, 1.0), 0, 200_000)
    ev2, s2 = b.process(_lux_map(100, 1e4), 0, 200_000)
    p1 = set((ev1["y"][s1 == SOURCE_HOT_PIXEL].astype(int) * W + ev1["x"][s1 == SOURCE_HOT_PIXEL]).tolist())
    p2 = set((ev2["y"][s2 == SOURCE_HOT_PIXEL].astype(int) * W + ev2["x"][s2 == SOURCE_HOT_PIXEL]).tolist())
    assert p1 and p2 and p1 | p2 <= set(a.hot_pix.tolist())


def test_windowed_equals_whole():
    e = _lux_map(0.05, 50)
    whole = _run(_model(3), e, [0, 300_000])
    rng = np.random.default_rng(1)
    cuts = np.unique(np.sort(rng.integers(1, 300, 12)) * 1000)
    parts = _run(_model(3), e, np.concatenate([[0], cuts, [300_000]]))
    one_bin = _run(_model(3), e, np.arange(0, 300_001, 1000))
    for got in (parts, one_bin):
        assert got[0].tobytes() == whole[0].tobytes() and np.array_equal(got[1], whole[1])
    assert len(whole[0]) > 1000


def _tiled_lux_map():
    """Left half: one illuminance per 16 x 16 tile (the tiles' shared rates are used); right half: varying."""
    e = _lux_map(0.05, 3000).reshape(H, W)
    tiles = np.logspace(-1, 3, (H // 16) * (W // 32)).reshape(H // 16, W // 32)
    e[:, : W // 2] = np.kron(tiles, np.ones((16, 16)))
    return np.ascontiguousarray(e.ravel())


@pytest.mark.kernel_reference
@pytest.mark.parametrize("lux_map", [lambda: _lux_map(0.05, 3000), _tiled_lux_map])
def test_kernel_matches_reference(lux_map):
    m = _model(5, hot_pixel_fraction=2e-3)
    e = lux_map()
    m._groups(e)
    assert np.isnan(m._g_on_hz).any()
    b0, nb = 17, 6
    counts = np.empty(nb, np.int64)
    kn.bin_counts(m.key, b0, float(m._gcdf[-1]) * m.bin_us * 1e-6, counts)
    n_c = int(counts.sum())
    outs = [np.empty(n_c, np.int64), np.empty(n_c, np.int64), np.empty(n_c, np.uint8), np.empty(n_c, np.int64)]
    n = kn.fill_bins(m.key, b0, counts, m.bin_us, m._gcdf, m._gx0, m._gy0, m._gw, m._gh, m._gbound, m._gon,
                     m._g_on_hz, m._g_off_hz, e, W, m.params, *outs)
    got = list(zip(*(o[:n].tolist() for o in outs)))
    ref = noise_bins_reference(int(m.key), b0, nb, m.bin_us, m._gcdf, m._gx0, m._gy0, m._gw, m._gh,
                               m._gbound, m._gon, e, W, m.params)
    assert n > 50 and got == ref


def test_uniform_tile_rates_are_the_pixels_rates():
    m = _model(0)
    e = _tiled_lux_map()
    m._groups(e)
    tile = (np.arange(W * H) // W // 16) * m._tx + (np.arange(W * H) % W) // 16
    uni = ~np.isnan(m._g_on_hz[tile])
    assert uni.sum() == W * H // 2
    for i in np.flatnonzero(uni)[::37]:
        assert (m._g_on_hz[tile[i]], m._g_off_hz[tile[i]]) == kn.rate_on_off(e[i], m.params)


def test_tile_bounds_cover_every_pixel():
    m = _model(0)
    e = np.random.default_rng(0).lognormal(2.0, 3.0, W * H)
    m._groups(e)
    on, off = background_rates_hz(e, m.params)
    t = m.cfg.tile_px
    tile = (np.arange(W * H) // W // t) * m._tx + (np.arange(W * H) % W) // t
    assert np.all(on + off <= m._gbound[tile])


def test_generator_noise_is_window_independent_and_tagged():
    over = ["noise.hot_pixel_fraction=0.0001"]
    cfg_a = resolve_config("static", "medium", 20.0, 0.02, 0, overrides=over + ["window_us=2000"])
    cfg_b = resolve_config("static", "medium", 20.0, 0.02, 0, overrides=over + ["window_us=10000"])
    outs = []
    for cfg in (cfg_a, cfg_b):
        g = SequenceGenerator(cfg)
        w = []
        while not g.done:
            w.append(g.step())
        outs.append((np.concatenate([x.events for x in w]), np.concatenate([x.source for x in w])))
    assert outs[0][0].tobytes() == outs[1][0].tobytes() and np.array_equal(outs[0][1], outs[1][1])
    ev, src = outs[0]
    assert is_time_sorted(ev)
    assert np.sum(src == SOURCE_NOISE) > 100 and np.sum(src == SOURCE_HOT_PIXEL) > 0
    off = SequenceGenerator(resolve_config("static", "medium", 20.0, 0.02, 0, overrides=["noise.enabled=false"]))
    ev_off = np.concatenate([off.step().events, off.step().events])
    assert len(ev_off) == np.sum(src >= 0)


def test_noise_ground_truth_matches_the_written_sequence(static_sequence):
    import json

    import h5py

    gt = json.loads((static_sequence / "gt/noise.json").read_text())
    with h5py.File(static_sequence / "prophesee0/events.hdf5") as f:
        x, y = f["raw_events/x"][:].astype(np.int64), f["raw_events/y"][:].astype(np.int64)
    with h5py.File(static_sequence / "gt/event_source.hdf5") as f:
        src = f["source"][:]
    w = 1280
    hot = {h["y"] * w + h["x"]: h for h in gt["hot_pixels"]}
    assert len(hot) == round(NoiseConfig().hot_pixel_fraction * 1280 * 720)
    pix_hot = (y * w + x)[src == SOURCE_HOT_PIXEL]
    assert set(pix_hot.tolist()) <= set(hot)
    # No readout limit by default: every produced noise event is in the file.
    counts = dict(zip(*np.unique(pix_hot, return_counts=True)))
    assert all(counts.get(p, 0) == h["events"] for p, h in hot.items())
    bg = src == SOURCE_NOISE
    assert int(bg.sum()) == gt["background_events_on"] + gt["background_events_off"] > 0


@pytest.mark.kernel_reference
def test_tile_extrema_match_numpy():
    """The tile extrema kernel against NumPy's per-tile minimum and maximum (edge tiles cut, NaN skipped)."""
    rng = np.random.default_rng(2)
    w, h, tile = 50, 37, 16
    e = rng.random(w * h) * 100.0
    e[::97] = 0.0
    e[11] = np.nan
    tx, ty = -(-w // tile), -(-h // tile)
    emin, emax = np.empty(tx * ty), np.empty(tx * ty)
    kn.tile_extrema(e, w, h, tile, emin, emax)
    img = e.reshape(h, w)
    for ty_ in range(ty):
        for tx_ in range(tx):
            block = img[ty_ * tile:(ty_ + 1) * tile, tx_ * tile:(tx_ + 1) * tile]
            assert emin[ty_ * tx + tx_] == np.nanmin(block)
            assert emax[ty_ * tx + tx_] == np.nanmax(block)
