"""The annotation rule: an LED gets a box only when it shows as a blinking blob in the events, at least
``optics.box_min_firing_px`` of its pixels expected to fire at an ON edge (the ON threshold and its spread)."""

from __future__ import annotations

import numpy as np
import pytest

from evlc_sim import SequenceGenerator, resolve_config
from evlc_sim.synth.leds import expected_firing_pixels

N_TRIG = 6  # 120 Hz ON triggers in 0.05 s


def _wall(sens: str, lux: float, cd: float | None = None, duration_s: float = 0.05):
    extra = [] if cd is None else [f"optics.luminous_intensity_cd={cd}"]
    return resolve_config("static", sens, lux, duration_s, 0,
                          overrides=["frame_camera.enabled=false", "scene.backend=analytic", *extra])


def _footprint():
    """(P,) LED and scene illuminance of the footprint pixels (lux), (P,) their LED index, the config."""
    cfg = _wall("medium", 1200.0)
    with SequenceGenerator(cfg) as gen:
        scene = gen.schedule.scene_lux
        (pix, led, w), _ = gen.geometry.footprints(0.0, scene, cfg.optics.box_cutoff_log)
    return w, scene[pix].astype(np.float64), led, cfg


def _monte_carlo_firing(change: np.ndarray, theta: float, sigma: float, rng: np.random.Generator) -> float:
    """Mean number of pixels whose change reaches a threshold drawn from N(theta, sigma) per pixel and trial
    (the reference for :func:`expected_firing_pixels`)."""
    th = rng.normal(theta, sigma, (4000, len(change)))
    return float((change[None] >= th).sum(axis=1).mean())


def test_expected_firing_pixels_is_the_mean_count_over_drawn_thresholds():
    rng = np.random.default_rng(3)
    for _ in range(5):
        c = rng.uniform(0.0, 0.3, 40)
        want = _monte_carlo_firing(c, 0.1, 0.01, rng)
        assert abs(expected_firing_pixels(c, 0.1, 0.01) - want) < 0.3
    assert expected_firing_pixels(np.array([0.05, 0.1, 0.2]), 0.1, 0.0) == 2.0


def test_a_box_needs_a_blob_of_firing_pixels():
    """Dimmed LEDs at 1200 lux: at an intensity where an LED's brightest pixel clears the ON threshold but every
    LED has fewer than ``box_min_firing_px`` pixels expected to fire (the rule's change against drawn
    thresholds), no LED is annotated; at one where every LED has more, all four are, at every trigger."""
    from evlc_sim.synth.leds import BlobRule

    w, e_s, led, cfg = _footprint()
    rule = BlobRule.of_sensor(cfg.sensor, cfg.optics.box_min_firing_px, cfg.protocol.base_period_us)
    th, sigma, need = rule.theta_on_log, rule.sigma_log, rule.min_firing_px
    rng = np.random.default_rng(0)
    peak = max(float((w / e_s)[led == j].max()) for j in range(4))
    scales = np.expm1(th) / peak * np.geomspace(1.02, 80.0, 60)  # the brightest LED's peak step at 1.02-80 x threshold
    mc = np.array([[_monte_carlo_firing(rule.change_log(s * w[led == j], e_s[led == j]), th, sigma, rng)
                    for j in range(4)] for s in scales])
    dim = scales[np.flatnonzero(mc.max(axis=1) < need - 0.5)[-1]]  # every LED below the blob size
    bright = scales[np.flatnonzero(mc.min(axis=1) > need + 0.5)[0]]  # every LED above it
    assert np.log1p(dim * w / e_s).max() >= th  # (a rule of a brightest pixel at the threshold annotated it)
    for scale, boxes in ((dim, 0), (bright, 4 * N_TRIG)):
        with SequenceGenerator(_wall("medium", 1200.0, cfg.optics.luminous_intensity_cd * scale)) as gen:
            while not gen.done:
                gen.step()
            ann = gen.annotations()
        assert len(ann) == boxes


def _rk4_swing(e_led: np.ndarray, e_scene: np.ndarray, tau_us, on_us: float, off_us: float) -> np.ndarray:
    """Peak-to-peak swing of ``dV/dt = (L(t) - V) / tau(E(t))`` under the blink, by RK4 steps of 0.25 us from
    ``V = L_off`` until the cycle repeats (the reference for :func:`blink_swing_log`)."""
    L_off, L_on = np.log(e_scene), np.log(e_scene + e_led)
    k_off, k_on = 1.0 / tau_us(e_scene), 1.0 / tau_us(e_scene + e_led)
    dt = 0.25
    v = L_off.copy()
    last = np.full_like(v, np.nan)
    for _ in range(400):
        for L, k, n in ((L_on, k_on, int(on_us / dt)), (L_off, k_off, int(off_us / dt))):
            for _ in range(n):
                f1 = k * (L - v)
                f2 = k * (L - (v + 0.5 * dt * f1))
                f3 = k * (L - (v + 0.5 * dt * f2))
                f4 = k * (L - (v + dt * f3))
                v = v + dt * (f1 + 2 * f2 + 2 * f3 + f4) / 6
            if L is L_on:
                high = v.copy()
        low = v
        if np.all(np.abs(high - last) < 1e-9):
            break
        last = high
    return high - low


def test_tau_us_is_the_kernels_time_constant():
    """``SensorConfig.tau_us`` (numpy, for the box rule) against the pixel kernel's ``k1_of`` it restates, at
    every preset from 0.01 lux to 1 Mlux (the clip at ``tau_min`` included; the dark current keeps every preset
    under ``tau_max``)."""
    from evlc_sim.kernels.pixel import k1_of

    e = np.geomspace(1e-2, 1e6, 200)
    for sens in ("low", "medium", "high"):
        s = resolve_config("static", sens, 1200.0, 0.05, 0).sensor
        p = s.params()
        want = np.array([1.0 / k1_of(np.log(x + s.e_dark_lux), p) for x in e])
        np.testing.assert_allclose(s.tau_us(e), want, rtol=1e-12)
        assert s.tau_us(e).min() == s.tau_min_us


def test_blink_swing_matches_a_brute_force_photoreceptor():
    """The steady-state swing of a photoreceptor whose time constant follows its input (fast on the LED, slow on a
    dark scene) against a numerical integration, for the three presets' time constants and 0.5 lux to 100 klux."""
    from evlc_sim.synth.leds import blink_swing_log

    rng = np.random.default_rng(11)
    for sens in ("low", "medium", "high"):
        tau = resolve_config("static", sens, 1200.0, 0.05, 0).sensor.tau_us
        e_scene = 10 ** rng.uniform(np.log10(0.5), 5, 24)
        e_led = e_scene * 10 ** rng.uniform(-2, 4, 24)
        for on_us in (200.0, 600.0):
            got = blink_swing_log(e_led, e_scene, tau, on_us, 200.0)
            want = _rk4_swing(e_led, e_scene, tau, on_us, 200.0)
            np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-7)
    # Bright light: the photoreceptor settles both ways and swings by the whole step.
    e = np.array([2e4])
    assert abs(blink_swing_log(e, e, tau, 200.0, 200.0)[0] - np.log(2.0)) < 1e-6


def _on_per_edge(cfg) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run the wall; per footprint pixel: its LED and scene lux, its LED index and its ON events per rising edge of
    its LED (past 10 ms, the first pulses' transient); and the annotations."""
    from evlc_sim.sim.protocol import word_edges

    with SequenceGenerator(cfg) as gen:
        events = []
        while not gen.done:
            events.append(gen.step().events)
        scene = gen.schedule.scene_lux
        (pix, led, w), _ = gen.geometry.footprints(0.0, scene, cfg.optics.box_cutoff_log)
        ids = gen.led_ids
        ann = gen.annotations()
    ev = np.concatenate(events)
    ev = ev[(ev["t"] >= 10_000) & (ev["p"] == 1)]
    on = np.bincount(ev["y"].astype(np.int64) * cfg.sensor.width + ev["x"], minlength=cfg.sensor.width * cfg.sensor.height)
    span_us = cfg.duration_s * 1e6 - 10_000
    edges = np.array([span_us * (len(word_edges(int(i), cfg.protocol)[0]) // 2) / word_edges(int(i), cfg.protocol)[1]
                      for i in ids])
    return w, scene[pix].astype(np.float64), led, on[pix] / edges[led], ann


@pytest.mark.parametrize("sens", ["low", "medium", "high"])
def test_the_rule_tells_the_pixels_that_fire_at_the_edges(sens):
    """On the static wall at 10 and 1200 lux, with the LEDs dimmed from 0.001 to 1 cd, the rule's ``change_log``
    against the ON threshold tells which footprint pixels the sensor makes fire at most ON edges for at least
    93 % of them at every preset; the whole step against the threshold does worse (and much worse in the dark)."""
    from evlc_sim.synth.leds import BlobRule

    for lux, cds in ((10.0, (0.001, 0.003, 0.01)), (1200.0, (0.03, 0.1, 0.3, 1.0))):
        new, old = [], []
        for cd in cds:
            cfg = _wall(sens, lux, cd, 0.06)
            rule = BlobRule.of_sensor(cfg.sensor, 3, cfg.protocol.base_period_us)
            w, e_s, _, per_edge, _ = _on_per_edge(cfg)
            fired = per_edge > 0.5
            new.append(fired == (rule.change_log(w, e_s) >= rule.theta_on_log))
            old.append(fired == (np.log1p(w / e_s) >= rule.theta_on_log))
        agree_new, agree_old = np.concatenate(new).mean(), np.concatenate(old).mean()
        assert agree_new >= 0.93, (lux, agree_new)
        assert agree_new > agree_old, (lux, agree_new, agree_old)


def test_in_the_dark_a_box_needs_pixels_that_follow_the_blink():
    """At 10 lux the photoreceptor falls back slowly between two pulses. An LED dimmed until its whole step still
    clears the ON threshold on many pixels, but the rule's change does not, gets no box, and indeed its pixels
    give no ON event at its edges; brighter, where the change clears it, it is boxed and its pixels fire."""
    from evlc_sim.synth.leds import BlobRule

    cfg = _wall("medium", 10.0)
    rule = BlobRule.of_sensor(cfg.sensor, cfg.optics.box_min_firing_px, cfg.protocol.base_period_us)
    need = rule.min_firing_px
    with SequenceGenerator(cfg) as gen:
        scene = gen.schedule.scene_lux
        (pix, led, w), _ = gen.geometry.footprints(0.0, scene, cfg.optics.box_cutoff_log)
    e_s = scene[pix].astype(np.float64)
    scales = np.geomspace(1e-6, 1e-2, 60)

    def firing(scale: float, blink: bool) -> np.ndarray:
        c = [rule.change_log(scale * w[led == j], e_s[led == j]) if blink else np.log1p(scale * w[led == j] / e_s[led == j])
             for j in range(4)]
        return np.array([expected_firing_pixels(x, rule.theta_on_log, rule.sigma_log) for x in c])

    dim = [k for k in scales if firing(k, False).min() > need + 3 and firing(k, True).max() < need - 0.5][-1]
    bright = [k for k in scales if firing(k, True).min() > need + 3][0]
    for scale, boxed in ((dim, False), (bright, True)):
        _, _, led_k, per_edge, ann = _on_per_edge(_wall("medium", 10.0, cfg.optics.luminous_intensity_cd * scale))
        firing_px = np.bincount(led_k, per_edge, minlength=4)  # ON events per edge over each footprint
        assert len(ann) == (4 * N_TRIG if boxed else 0)
        # Boxed: every edge fires somewhere in the footprint (near the margin the rule counts up to twice the
        # pixels the sensor fires, the reference sitting higher than half an OFF step); unboxed: under the blob.
        assert (firing_px.min() >= 1.0) if boxed else (firing_px.max() < need), (scale, firing_px)
