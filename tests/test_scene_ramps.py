"""Scene input of the sensor: ESIM-style log-linear ramps between rendered samples, merged with LEDs."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import brute_force_ramp_pixel

from evlc_sim.events import SOURCE_SCENE, is_time_sorted
from evlc_sim.sim.sensor import LedInput, SensorConfig, SensorModel


def ramp_cfg(k2_hz=0.0, **kw):
    base = dict(width=4, height=2, threshold_mismatch_frac=0.0, threshold_noise_frac=0.0, latency_us=0.0,
                latency_jitter_us=0.0, refractory_mode="esim", tau_exponent=0.0, tau_at_ref_us=30.0,
                scene_band_frac=0.0)
    base.update(kw)
    cfg = SensorConfig(**base)
    return replace(cfg, mapping=replace(cfg.mapping, hpf_hz_at_zero=k2_hz, refractory_us_at_zero=0.0))


def no_leds():
    z = np.zeros(0, np.int64)
    return LedInput(z, np.zeros(1, np.int64), z, np.zeros(0), np.zeros(1, np.int64), np.zeros(0),
                    np.zeros(0, np.uint8), np.zeros(0, np.uint8), np.zeros(0, np.int32))


def run_samples(cfg, samples_t, samples_lux, seed=0):
    """Feed whole-frame scene samples (pixel 0 varies, the rest constant) and return all events."""
    model = SensorModel(cfg, np.random.default_rng(seed))
    n = cfg.width * cfg.height
    frames = []
    for lux in samples_lux:
        f = np.full(n, 100.0)
        f[0] = lux
        frames.append(f)
    out, src = [], []
    for k in range(len(samples_t) - 1):
        ev, s = model.process(no_leds(), frames[k], samples_t[k], samples_t[k + 1], frames[k + 1])
        out.append(ev)
        src.append(s)
    ev, s = model.flush()
    return np.concatenate(out + [ev]), np.concatenate(src + [s]), model


@pytest.mark.parametrize("k2_hz", [0.0, 200.0])
def test_ramp_crossings_match_brute_force(k2_hz):
    cfg = ramp_cfg(k2_hz)
    t = np.array([0.0, 300.0, 700.0, 900.0, 1500.0])
    lux = np.array([100.0, 900.0, 150.0, 150.0, 2000.0])
    ev, src, _ = run_samples(cfg, t, lux)
    dark = cfg.e_dark_lux
    k2 = 2 * math.pi * cfg.hpf_hz * 1e-6 if k2_hz else 0.0
    times, pols = brute_force_ramp_pixel(t, np.log(lux + dark), cfg.theta_on_log, cfg.theta_off_log, 30.0, k2)
    assert len(ev) == len(times) > 10
    assert ev["p"].tolist() == pols
    assert np.all(np.abs(ev["t"] - np.floor(times)) <= 1)
    assert np.all(src == SOURCE_SCENE)
    assert np.all((ev["x"] == 0) & (ev["y"] == 0))  # constant pixels stay silent


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(1.0, 5000.0), min_size=2, max_size=12), st.integers(0, 2**31 - 1))
def test_ramp_esim_invariant(lux_values, seed):
    """Summing +-theta per event reproduces the final log intensity within one threshold."""
    cfg = ramp_cfg(0.0, tau_at_ref_us=3.0)
    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(50, 3000, len(lux_values) - 1))])
    lux = np.asarray(lux_values)
    # End with a long constant stretch so the photoreceptor settles.
    t = np.append(t, t[-1] + 2000.0)
    lux = np.append(lux, lux[-1])
    ev, _, model = run_samples(cfg, t, lux)
    assert is_time_sorted(ev)
    L0 = math.log(lux[0] + cfg.e_dark_lux)
    rec = L0 + cfg.theta_on_log * np.sum(ev["p"] == 1) - cfg.theta_off_log * np.sum(ev["p"] == 0)
    assert abs(rec - math.log(lux[-1] + cfg.e_dark_lux)) <= max(cfg.theta_on_log, cfg.theta_off_log) + 1e-9


def test_led_and_scene_share_one_state_and_stream():
    """An LED pixel under a moving scene edge: one state, both sources, one sorted stream."""
    cfg = ramp_cfg(0.0)
    n = cfg.width * cfg.height
    model = SensorModel(cfg, np.random.default_rng(1))
    led_pix = np.array([1], np.int64)
    edges_t = np.array([100.0, 300.0, 500.0, 700.0])
    edges_l = np.array([1, 0, 1, 0], np.uint8)
    samples_t = [0.0, 400.0, 800.0, 1200.0]
    frames = []
    for lux in [100.0, 1000.0, 1000.0, 50.0]:
        f = np.full(n, 100.0)
        f[[0, 1]] = lux
        frames.append(f)
    out, srcs = [], []
    for k in range(3):
        a, b = samples_t[k], samples_t[k + 1]
        sel = (edges_t >= a) & (edges_t < b)
        level0 = np.array([0 if k == 0 else edges_l[edges_t < a][-1]], np.uint8)
        inp = LedInput(led_pix, np.array([0, 1], np.int64), np.array([0], np.int64), np.array([3000.0]),
                       np.array([0, int(sel.sum())]), edges_t[sel], edges_l[sel], level0,
                       np.array([4242], np.int32))
        ev, s = model.process(inp, frames[k], a, b, frames[k + 1])
        out.append(ev)
        srcs.append(s)
    ev = np.concatenate(out)
    src = np.concatenate(srcs)
    assert is_time_sorted(ev)
    assert set(src[ev["x"] == 1].tolist()) == {4242}
    assert set(src[ev["x"] == 0].tolist()) == {SOURCE_SCENE}
    assert np.sum(ev["x"] == 0) > 0 and np.sum(ev["x"] == 1) > 0


def test_constant_ramp_equals_constant_scene():
    """``scene_lux_end`` equal to ``scene_lux`` is the piecewise-constant path, byte for byte."""
    cfg = SensorConfig(width=4, height=2)
    n = cfg.width * cfg.height
    scene = np.full(n, 80.0)
    t_edges = np.arange(20) * 300.0 + 50.0
    levels = np.tile(np.array([1, 0], np.uint8), 10)
    outs = []
    for with_end in (False, True):
        model = SensorModel(cfg, np.random.default_rng(2))
        res = []
        for a, b in [(0.0, 3000.0), (3000.0, 6500.0)]:
            sel = (t_edges >= a) & (t_edges < b)
            level0 = np.array([0 if a == 0 else levels[t_edges < a][-1]], np.uint8)
            inp = LedInput(np.array([3], np.int64), np.array([0, 1], np.int64), np.array([0], np.int64),
                           np.array([5e4]), np.array([0, int(sel.sum())]), t_edges[sel], levels[sel], level0,
                           np.array([9], np.int32))
            res.append(model.process(inp, scene, a, b, scene.copy() if with_end else None)[0])
        res.append(model.flush()[0])
        outs.append(np.concatenate(res))
    assert len(outs[0]) > 10
    assert outs[0].tobytes() == outs[1].tobytes()


def test_unchanged_pixels_are_not_visited_but_slow_drift_is_not_lost():
    """A pixel drifting by less than ``scene_change_min_rel`` per sample still fires once drift adds up."""
    cfg = ramp_cfg(0.0, tau_at_ref_us=3.0, scene_change_min_rel=1e-2)
    t = np.arange(0, 401) * 100.0
    lux = 100.0 * np.exp(0.004 * np.arange(401))  # 0.4 % per sample, 1.6 log units in all
    ev, _, _ = run_samples(cfg, t, lux)
    n_expected = int(1.6 // cfg.theta_on_log)
    assert abs(int(np.sum(ev["p"] == 1)) - n_expected) <= 1
    assert np.sum(ev["p"] == 0) == 0


def _moving_edge_events(band_frac, width=32, height=8, dt_us=200.0, t_end_us=20_000.0):
    """A soft edge (plus a drifting texture) moving about 1 px/ms over a small sensor."""
    xx = np.tile(np.arange(width, dtype=float), height)
    yy = np.repeat(np.arange(height, dtype=float), width)

    def frame(t_us):
        pos = 4 + t_us * 1e-3 * (1 + 0.1 * yy)
        return 50 + 400 / (1 + np.exp(-(xx - pos) / 1.5)) + 30 * np.sin(xx / 3 + t_us * 2e-4)

    cfg = SensorConfig(width=width, height=height, scene_band_frac=band_frac)
    model = SensorModel(cfg, np.random.default_rng(0))
    ts = np.arange(0, t_end_us + dt_us, dt_us)
    out = [model.process(no_leds(), frame(a), a, b, frame(b))[0] for a, b in zip(ts[:-1], ts[1:])]
    out.append(model.flush()[0])
    return np.concatenate(out), width


def test_visit_bands_change_little_against_exact_visits():
    """Skipping pixels whose scene stays in their band: same events to 0.5 %, stamps within a few us."""
    exact, w = _moving_edge_events(0.0)
    banded, _ = _moving_edge_events(0.9)
    assert len(exact) > 1000
    assert abs(len(exact) - len(banded)) <= 0.005 * len(exact)
    errs = []
    ka = exact["y"].astype(np.int64) * w + exact["x"]
    kb = banded["y"].astype(np.int64) * w + banded["x"]
    for px in np.unique(ka):
        for p in (0, 1):
            a = exact["t"][(ka == px) & (exact["p"] == p)]
            b = banded["t"][(kb == px) & (banded["p"] == p)]
            k = min(len(a), len(b))
            errs.extend(np.abs(a[:k] - b[:k]).tolist())
    errs = np.asarray(errs)
    assert np.median(errs) <= 5 and np.percentile(errs, 95) <= 30


def _pair_events(cfg, t_us, pix, lux, use=None, pat=None, windows=1, seed=5):
    """Events of one keyframe interval through begin_scene_pair and its pass's process() calls."""
    model = SensorModel(cfg, np.random.default_rng(seed))
    n = cfg.width * cfg.height
    view0 = np.full(n, 100.0)
    view0[pix] = lux[:, 0]
    scene_pass = model.begin_scene_pair(t_us, pix, lux, np.zeros(0, np.int64), view0, use, pat)
    out = [scene_pass.process(no_leds(), float(a), float(b))[0] for a, b in zip(t_us[:-1], t_us[1:])]
    out.append(model.flush()[0])
    return np.concatenate(out)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), k2_hz=st.sampled_from([0.0, 50.0]))
def test_pair_patterns_ramp_between_a_pixels_own_knots(seed, k2_hz):
    """A pixel's pattern: its scene is log-linear between its used knots, the other columns are ignored.

    The same pixels with the skipped columns holding NaN give the events of a pair whose schedule has only
    the used knots; a pattern using every knot gives the events of the full schedule.
    """
    rng = np.random.default_rng(seed)
    cfg = ramp_cfg(k2_hz, width=16, height=4, threshold_noise_frac=0.05, threshold_mismatch_frac=0.05)
    t_us = np.cumsum(np.r_[0, rng.integers(200, 1500, 6)]).astype(np.int64)
    pix = np.sort(rng.choice(64, 20, replace=False)).astype(np.int64)
    lux = 100.0 * np.exp(np.cumsum(rng.normal(0, 0.4, (20, 7)), axis=1))
    keep = np.array([True, False, True, True, False, False, True])
    use = np.array([np.ones(7, bool), keep])
    pat = np.ones(20, np.int64)
    holey = lux.copy()
    holey[:, ~keep] = np.nan
    got = _pair_events(cfg, t_us, pix, holey, use, pat)
    want = _pair_events(cfg, t_us[keep], pix, lux[:, keep])
    assert len(want) > 0
    assert np.array_equal(got, want)
    assert np.array_equal(_pair_events(cfg, t_us, pix, lux, use, 0 * pat), _pair_events(cfg, t_us, pix, lux))


def test_keyframe_intervals_go_through_their_open_pass_only():
    """A scene-less process() call, a pass's non-sample interval, a full image inside the open pass and a
    closed pass's call are user errors; full images after the pass's end are fine."""
    from evlc_sim.errors import EvlcError

    cfg = ramp_cfg(width=8, height=2)
    model = SensorModel(cfg, np.random.default_rng(0))
    with pytest.raises(EvlcError, match="begin_scene_pair"):
        model.process(no_leds(), None, 0.0, 100.0)
    t_us = np.array([0, 400, 900], np.int64)
    pix = np.array([3], np.int64)
    lux = np.array([[100.0, 150.0, 90.0]])
    scene = np.full(16, 100.0)
    first = model.begin_scene_pair(t_us, pix, lux, np.zeros(0, np.int64), scene)
    with pytest.raises(EvlcError, match="not a sample interval"):
        first.process(no_leds(), 0.0, 900.0)
    with pytest.raises(EvlcError, match="inside the open keyframe interval"):
        model.process(no_leds(), scene, 400.0, 900.0)
    first.process(no_leds(), 0.0, 400.0)
    first.process(no_leds(), 400.0, 900.0)
    second = model.begin_scene_pair(t_us + 900, pix, lux, np.zeros(0, np.int64), scene)
    with pytest.raises(EvlcError, match="closed"):
        first.process(no_leds(), 900.0, 1300.0)
    second.process(no_leds(), 900.0, 1300.0)
    second.process(no_leds(), 1300.0, 1800.0)
    model.process(no_leds(), scene, 1800.0, 2000.0)
    with pytest.raises(EvlcError, match="closed"):
        second.process(no_leds(), 1300.0, 1800.0)


def test_pending_pixels_left_out_of_the_next_pair_keep_their_events():
    """A pixel whose crossings are still pending when its scene stops changing (a slow photoreceptor in
    the dark) is not among the next keyframe interval's changing pixels: the pass takes it on its own, at
    its constant scene, with the events of processing the full images sample by sample."""
    cfg = ramp_cfg(0.0, width=8, height=2, tau_exponent=0.5, tau_at_ref_us=40.0)
    n = cfg.width * cfg.height
    t1 = np.array([0, 500, 1000], np.int64)
    t2 = np.array([1000, 3000, 6000], np.int64)
    lux1 = np.array([[0.5, 2.0, 8.0], [0.5, 0.9, 0.6]])  # pixels 0 and 5 ramp in the first interval only
    lux2 = np.array([[40.0, 40.0, 40.0]])  # then only pixel 3 (constant: a changing pixel's row)
    base = np.full(n, 40.0)
    base[0] = base[5] = 0.5

    def frame(t):
        f = base.copy()
        if t > 0:
            j = int(np.searchsorted(t1, min(t, 1000)))
            f[0], f[5] = lux1[0, j], lux1[1, j]
        return f

    full = SensorModel(cfg, np.random.default_rng(2))
    paired = SensorModel(cfg, np.random.default_rng(2))
    out_full, out_pair = [], []
    for t_us, pix, lux in ((t1, np.array([0, 5], np.int64), lux1), (t2, np.array([3], np.int64), lux2)):
        scene_pass = paired.begin_scene_pair(t_us, pix, lux, np.zeros(0, np.int64), frame(t_us[0]))
        if t_us[0] == 1000:
            # pixel 0 or 5 with a crossing pending across the pairs, taken by the second pass on its own
            assert np.isin([0, 5], scene_pass.carried).any() and not np.isin(scene_pass.carried, pix).any()
        for a, b in zip(t_us[:-1], t_us[1:]):
            out_full.append(full.process(no_leds(), frame(a), float(a), float(b), frame(b))[0])
            out_pair.append(scene_pass.process(no_leds(), float(a), float(b))[0])
    out_full.append(full.flush()[0])
    out_pair.append(paired.flush()[0])
    ev_full, ev_pair = np.concatenate(out_full), np.concatenate(out_pair)
    late = ev_pair[ev_pair["t"] >= 1000]
    assert len(late) > 0  # the pending pixel fired after its scene stopped changing
    assert np.array_equal(ev_full, ev_pair)
