import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import brute_force_pixel

from evlc_sim import SequenceGenerator, resolve_config
from evlc_sim.events import is_time_sorted
from evlc_sim.kernels.pixel import S_R, S_V
from evlc_sim.sim.sensor import SensorConfig, SensorModel


def single_pixel_run(cfg, e_scene, e_led, t_edges, levels, t_end, windows=1, seed=0):
    """Drive pixel (0, 0) with one LED of illuminance e_led switched at t_edges."""
    model = SensorModel(cfg, np.random.default_rng(seed))
    scene = np.full(cfg.width * cfg.height, e_scene)
    bounds = np.linspace(0, t_end, windows + 1)
    ev = model.run_single_led(np.array([0]), np.array([e_led]), t_edges.astype(np.float64), levels, scene,
                              bounds, 7)
    return ev, model


def ideal_cfg(**kw):
    base = dict(width=4, height=2, threshold_mismatch_frac=0.0, threshold_noise_frac=0.0, latency_us=0.0,
                latency_jitter_us=0.0, refractory_mode="esim")
    base.update(kw)
    cfg = SensorConfig(**base)
    from dataclasses import replace
    return replace(cfg, mapping=replace(cfg.mapping, hpf_hz_at_zero=0.0, refractory_us_at_zero=0.0))


def square_wave(period_us, n):
    t = np.arange(n) * period_us / 2 + 100.0
    return t, np.tile(np.array([1, 0], np.uint8), n // 2 + 1)[:n]


def test_kernel_matches_brute_force_reference():
    cfg = ideal_cfg()
    t_edges, levels = square_wave(1000, 8)
    ev, _ = single_pixel_run(cfg, 100.0, 5000.0, t_edges, levels, 5000)
    dark = cfg.e_dark_lux
    L_off, L_on = math.log(100.0 + dark), math.log(5100.0 + dark)

    def tau(L):
        E = math.exp(L) - dark
        return min(max(cfg.tau_at_ref_us * (cfg.e_ref_lux / (E + dark)) ** cfg.tau_exponent, cfg.tau_min_us),
                   cfg.tau_max_us)

    lt = [0.0] + list(t_edges)
    lL = [L_off] + [L_on if l else L_off for l in levels]
    times, pols = brute_force_pixel(lt, lL, 5000, cfg.theta_on_log, cfg.theta_off_log, tau)
    assert len(ev) == len(times)
    assert ev["p"].tolist() == pols
    assert np.all(np.abs(ev["t"] - np.floor(times)) <= 1)


def test_esim_reconstruction_invariant_and_sorted():
    cfg = ideal_cfg()
    rng = np.random.default_rng(3)
    t_edges = np.sort(rng.uniform(0, 20_000, 40))
    levels = np.tile(np.array([1, 0], np.uint8), 20)
    ev, model = single_pixel_run(cfg, 300.0, 20_000.0, t_edges, levels, 25_000, windows=3)
    assert is_time_sorted(ev)
    # Sum of +-theta per event = reference; the reference stays within one threshold of the photoreceptor.
    L0 = math.log(300.0 + cfg.e_dark_lux)
    rec = L0 + cfg.theta_on_log * np.sum(ev["p"] == 1) - cfg.theta_off_log * np.sum(ev["p"] == 0)
    assert abs(rec - model.pixels.model.state[S_R, 0]) < 1e-9
    assert abs(model.pixels.model.state[S_V, 0] - rec) <= max(cfg.theta_on_log, cfg.theta_off_log)
    # After 5 ms of constant input the photoreceptor equals the log intensity.
    L_end = math.log(300.0 + cfg.e_dark_lux + (20_000.0 if levels[-1] else 0.0))
    assert abs(rec - L_end) <= max(cfg.theta_on_log, cfg.theta_off_log)


def test_esim_refractory_output_is_subset():
    from dataclasses import replace

    cfg0 = ideal_cfg()
    cfg1 = replace(cfg0, mapping=replace(cfg0.mapping, refractory_us_at_zero=15.0))
    t_edges, levels = square_wave(800, 20)
    ev0, _ = single_pixel_run(cfg0, 200.0, 50_000.0, t_edges, levels, 9000)
    ev1, _ = single_pixel_run(cfg1, 200.0, 50_000.0, t_edges, levels, 9000)
    assert 0 < len(ev1) < len(ev0)
    s0 = set(map(tuple, np.stack([ev0["t"], ev0["p"]], 1).tolist()))
    assert all(tuple(r) in s0 for r in np.stack([ev1["t"], ev1["p"]], 1).tolist())
    dt = np.diff(ev1["t"])
    assert np.all(dt >= 14)  # stamps are floored, so 15 us apart can read 14


def test_reset_refractory_spaces_events():
    from dataclasses import replace

    cfg = replace(ideal_cfg(refractory_mode="reset"))
    cfg = replace(cfg, mapping=replace(cfg.mapping, refractory_us_at_zero=30.0))
    t_edges, levels = square_wave(800, 20)
    ev, _ = single_pixel_run(cfg, 200.0, 50_000.0, t_edges, levels, 9000)
    assert len(ev) > 0 and np.all(np.diff(ev["t"]) >= 29)


@pytest.mark.parametrize("windows", [2, 7])
def test_windowed_sensor_equals_whole(windows):
    cfg = SensorConfig(width=4, height=2)
    t_edges, levels = square_wave(600, 30)
    whole, _ = single_pixel_run(cfg, 50.0, 1e5, t_edges, levels, 10_000, windows=1, seed=5)
    parts, _ = single_pixel_run(cfg, 50.0, 1e5, t_edges, levels, 10_000, windows=windows, seed=5)
    assert whole.tobytes() == parts.tobytes()


def test_generator_window_length_does_not_change_output():
    a = SequenceGenerator(resolve_config("static", "medium", 1200, 0.06, 4, overrides=["window_us=5000"]))
    b = SequenceGenerator(resolve_config("static", "medium", 1200, 0.06, 4, overrides=["window_us=20000"]))
    ea = np.concatenate([a.step().events for _ in range(12)])
    eb = np.concatenate([b.step().events for _ in range(3)])
    assert a.done and b.done and len(ea) > 1000
    assert ea.tobytes() == eb.tobytes()


def test_preset_event_rates_ordered_and_decodable():
    """The issue's check: static, 1200 lux, 4 LEDs at 3 m, 2 s: High > Medium > Low, every ID decoded."""
    from reference import prophesee_decode

    from evlc_sim.pipeline.decoder import DecoderConfig, TimeMapDecoder

    rates = {}
    for sens in ("low", "medium", "high"):
        g = SequenceGenerator(resolve_config("static", sens, 1200, 2.0, 0))
        dec = TimeMapDecoder(1280, 720, DecoderConfig(num_bits=16, gate="prophesee"))
        n, decoded, head = 0, [], []
        while not g.done:
            ev = g.step().events
            n += len(ev)
            ids = dec.decode(ev)
            decoded.append(ids[ids >= 0])
            if g.t_us <= 40_000:
                head.append(ev)
        rates[sens] = n / 2.0
        want = {tx.led_id for tx in g.transmitters}
        decoded = np.concatenate(decoded)
        assert set(decoded.tolist()) >= want
        # Rare wrong IDs (a noise event inside a word flips a bit) stay below 0.1 % of the decodes.
        assert np.mean(~np.isin(decoded, list(want))) < 1e-3
        # The slow reference decoder (Prophesee's acceptance rule) decodes them all in the first 40 ms.
        ref = prophesee_decode(np.concatenate(head), 1280, 16)
        assert want <= set(int(v) for v in np.unique(ref) if v >= 0)
    assert rates["high"] > rates["medium"] > rates["low"]


@settings(max_examples=25, deadline=None)
@given(
    gaps=st.lists(st.floats(5.0, 3000.0), min_size=2, max_size=30),
    e_scene=st.floats(1.0, 3000.0),
    e_led=st.floats(10.0, 1e5),
    refr_us=st.floats(0.0, 200.0),
    windows=st.integers(1, 5),
    seed=st.integers(0, 2**31 - 1),
)
def test_sensor_properties(gaps, e_scene, e_led, refr_us, windows, seed):
    """For random LED waveforms: sorted output, refractory output a subset (ESIM mode), ESIM invariant."""
    from dataclasses import replace

    t_edges = np.cumsum(np.asarray(gaps))
    levels = (np.arange(len(t_edges)) % 2 == 0).astype(np.uint8)
    t_end = float(t_edges[-1] + 20_000.0)
    cfg0 = ideal_cfg()
    ev0, m0 = single_pixel_run(cfg0, e_scene, e_led, t_edges, levels, t_end, windows=windows, seed=seed)
    assert is_time_sorted(ev0)
    # ESIM invariant: +-theta per event rebuilds the reference exactly and the settled log intensity
    # within one threshold.
    dark = cfg0.e_dark_lux
    L0 = math.log(e_scene + dark)
    rec = L0 + cfg0.theta_on_log * np.sum(ev0["p"] == 1) - cfg0.theta_off_log * np.sum(ev0["p"] == 0)
    assert abs(rec - m0.pixels.model.state[S_R, 0]) < 1e-9
    L_end = math.log(e_scene + dark + (e_led if levels[-1] else 0.0))
    assert abs(rec - L_end) <= max(cfg0.theta_on_log, cfg0.theta_off_log) + 1e-9
    # ESIM refractory: a subset of the events without it.
    cfg1 = replace(cfg0, mapping=replace(cfg0.mapping, refractory_us_at_zero=refr_us))
    ev1, _ = single_pixel_run(cfg1, e_scene, e_led, t_edges, levels, t_end, windows=windows, seed=seed)
    assert is_time_sorted(ev1)
    s0 = set(map(tuple, np.stack([ev0["t"], ev0["p"]], 1).tolist()))
    assert len(ev1) <= len(ev0)
    assert all(tuple(r) in s0 for r in np.stack([ev1["t"], ev1["p"]], 1).tolist())


@settings(max_examples=15, deadline=None)
@given(windows=st.integers(2, 9), seed=st.integers(0, 2**31 - 1), e_scene=st.floats(5.0, 2000.0))
def test_full_model_windowing_is_invisible(windows, seed, e_scene):
    """With noise, jitter, hpf and reset refractory on: any cut into windows gives the same bytes."""
    cfg = SensorConfig(width=4, height=2)
    rng = np.random.default_rng(seed)
    t_edges = np.cumsum(rng.uniform(100, 900, 40))
    levels = (np.arange(40) % 2 == 0).astype(np.uint8)
    whole, _ = single_pixel_run(cfg, e_scene, 5e4, t_edges, levels, 30_000, windows=1, seed=seed)
    parts, _ = single_pixel_run(cfg, e_scene, 5e4, t_edges, levels, 30_000, windows=windows, seed=seed)
    assert len(whole) > 0 and whole.tobytes() == parts.tobytes()


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 300), st.integers(1, 40), st.integers(1, 60), st.integers(0, 2**32 - 1))
def test_emit_sorted_matches_reference(n, t_span, n_pix, seed):
    """Counting sort + in-bucket insertion sort = a stable sort by (t, pix, p), split at t1, records written."""
    from reference import emit_sorted_reference

    from evlc_sim.events import EVENT_DTYPE
    from evlc_sim.kernels.emit import EventBuffers, emit_sorted

    rng = np.random.default_rng(seed)
    width = 7
    t = rng.integers(1000, 1000 + t_span, n).astype(np.int64)
    pix = rng.integers(0, n_pix, n).astype(np.int64)
    if seed % 2:  # the pixel kernel's layout: pixel-major, time-sorted per pixel
        o = np.lexsort((t, pix))
        t, pix = t[o], pix[o]
    p = rng.integers(0, 2, n).astype(np.uint8)
    src = rng.integers(-3, 5, n).astype(np.int32)
    t1 = 1000 + int(rng.integers(-2, t_span + 2))
    ev = np.empty(n, EVENT_DTYPE)
    src_out = np.empty(n, np.int32)
    pend = (np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.uint8), np.empty(n, np.int32))
    cut = emit_sorted(EventBuffers(t, pix, p, src), t1, width, ev, src_out, EventBuffers(*pend))
    records, pending = emit_sorted_reference(t, pix, p, src, t1, width)
    got = [(int(e["t"]), int(e["x"]), int(e["y"]), int(e["p"]), int(s)) for e, s in zip(ev[:cut], src_out[:cut])]
    assert got == records
    assert list(zip(*(a[: n - cut].tolist() for a in pend))) == pending


def test_small_output_buffers_give_the_same_events():
    """A window that overflows the kernel's buffers (set aside, grown, pending events kept first) changes
    nothing, in one call over the window's pixels or in parallel chunks (whose slices fill and go on alone)."""
    outs = []
    for cap, chunk_cap, parallel in ((1 << 16, 4096, False), (4, 4096, False), (64, 4096, False),
                                     (1 << 16, 4096, True), (4, 1, True), (64, 1, True)):
        g = SequenceGenerator(resolve_config("static", "high", 1200, 0.03, 1, overrides=["scene.backend=analytic"]))
        g.sensor.pixels.buffers.capacity = cap
        g.sensor.pixels.chunk_events = chunk_cap
        g.sensor.pixels.parallel_min_work = 0 if parallel else math.inf
        outs.append(np.concatenate([g.step(g.t_us + 7000).events for _ in range(5)]).tobytes())
    assert len(outs[0]) > 0 and all(o == outs[0] for o in outs[1:])
