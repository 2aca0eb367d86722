"""The ``fast`` crossing mode against ``exact``: the timestamp-resolution bound of issue 18.

Each case generates a short static sequence (analytic wall: LEDs, background noise, readout) twice with the
same config and seed, once per crossing mode, and checks the three bounds of
:mod:`evlc_sim.sim.crossing_agreement`. The per-crossing draws are counter-based (pixel, crossing number), so
both runs see the same threshold noise and jitter as long as their crossings correspond. The cases visit
the edges of the shipped range: every preset, the dimmest (0.1 lux) and brightest (100 klux) scenes, the
shipped 1200 lux, and 3 lux, where the Low preset's photoreceptor is slower than its high-pass filter,
in both refractory modes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from evlc_sim import SequenceGenerator, resolve_config
from evlc_sim.kernels.pixel import crossing_decay, crossing_fast, d_coeffs, first_crossing, k1_of, rate_consts
from evlc_sim.sim.crossing_agreement import crossing_agreement

DURATION_S = 0.04


def _events(sens: str, lux: float, crossing: str, extra: tuple[str, ...] = ()) -> tuple[np.ndarray, int]:
    cfg = resolve_config("static", sens, lux, DURATION_S, 3, overrides=[
        "scene.backend=analytic", f"sensor.crossing={crossing}", *extra])
    g = SequenceGenerator(cfg)
    parts = []
    while not g.done:
        parts.append(g.step().events)
    return np.concatenate(parts), cfg.sensor.width


CASES = [(s, lux, ()) for s in ("low", "medium", "high") for lux in (0.1, 3.0, 1200.0, 100_000.0)]
CASES += [("high", 1200.0, ("sensor.refractory_mode=esim",)), ("low", 3.0, ("sensor.refractory_mode=esim",))]


@pytest.mark.parametrize(("sens", "lux", "extra"), CASES)
def test_fast_meets_the_bound(sens, lux, extra):
    exact, width = _events(sens, lux, "exact", extra)
    fast, _ = _events(sens, lux, "fast", extra)
    a = crossing_agreement(exact, fast, width, DURATION_S)
    assert a.n_exact > 0
    assert a.identical_frac >= 0.999, a
    assert a.max_shift_us <= 1, a
    assert a.max_count_diff <= 1, a
    assert a.meets_bound


def test_low_preset_at_3_lux_is_the_slow_photoreceptor_regime():
    """The 3 lux cases above do reach the ordering where the high-pass is faster than the photoreceptor."""
    cfg = resolve_config("static", "low", 3.0, DURATION_S, 3, overrides=["scene.backend=analytic"])
    p = cfg.sensor.params()
    from evlc_sim.kernels.pixel import P_E_DARK, P_K2

    assert k1_of(math.log(3.0 + p[P_E_DARK]), p) < p[P_K2]


def test_agreement_sees_moves_and_count_changes():
    rng = np.random.default_rng(0)
    from evlc_sim import EVENT_DTYPE

    ev = np.zeros(1000, EVENT_DTYPE)
    ev["x"] = rng.integers(0, 50, 1000)
    ev["y"] = rng.integers(0, 50, 1000)
    ev["t"] = np.sort(rng.integers(0, 100_000, 1000))
    ev["p"] = rng.integers(0, 2, 1000)
    same = crossing_agreement(ev, ev[::-1].copy(), 64, 0.1)
    assert (same.identical_frac, same.max_shift_us, same.max_count_diff) == (1.0, 0, 0) and same.meets_bound
    moved = ev.copy()
    moved["t"][:3] += 2
    a = crossing_agreement(ev, moved, 64, 0.1)
    assert a.max_shift_us == 2 and not a.meets_bound and a.identical_frac == pytest.approx(0.997)
    extra = np.concatenate([ev, ev[:1], ev[:1]])
    b = crossing_agreement(ev, extra, 64, 0.1)
    assert b.max_count_diff == 2 and b.identical_frac == 1.0 and not b.meets_bound


@settings(max_examples=300, deadline=None)
@given(v0=st.floats(-3, 3), dr=st.floats(-0.5, 0.5), L=st.floats(-3, 3), k1=st.floats(1e-5, 0.3),
       ratio=st.floats(1e-5, 30.0), th_on=st.floats(0.05, 0.6), th_off=st.floats(0.05, 0.6))
def test_crossing_decay_is_first_crossing(v0, dr, L, k1, ratio, th_on, th_off):
    """crossing_decay is first_crossing bit for bit, and its decay is exp(-k1 u) to 1e-12."""
    k2 = k1 * ratio
    r0 = v0 - dr
    u, pol = first_crossing(v0, r0, L, k1, k2, th_on, th_off)
    uf, pf, e1 = crossing_decay(v0, r0, L, k1, k2, th_on, th_off)
    assert (uf, pf) == (u, pol)
    if u >= 0:
        assert e1 == pytest.approx(math.exp(-k1 * u), rel=1e-12, abs=1e-300)


@pytest.mark.kernel_reference
@settings(max_examples=400, deadline=None)
@given(v0=st.floats(-3, 3), dr=st.floats(-0.5, 0.5), L=st.floats(-3, 3), k1=st.floats(1e-5, 0.3),
       ratio=st.floats(1e-5, 30.0), th_on=st.floats(0.05, 0.6), th_off=st.floats(0.05, 0.6))
@example(v0=1.0, dr=0.0, L=0.0, k1=1e-5, ratio=1.0, th_on=0.5, th_off=0.25)  # equal rates (see the docstring)
def test_crossing_fast_is_crossing_decay(v0, dr, L, k1, ratio, th_on, th_off):
    """crossing_fast finds crossing_decay's crossing (same polarity, the time to 1e-6 us plus rounding), and its
    decay is exp(-k1 u) to 1e-12.

    "Rounding" is the crossing time's own conditioning: d(u) = a exp(-k1 u) + b exp(-k2 u) is known only to
    about eps (|a| + |b|), so the time to that over the slope |d'(u)|. It matters where the two rates (nearly)
    meet: ``d_coeffs`` nudges k2 to k1 (1 - 1e-6), a and b grow to about 1e6 and cancel, and both solvers stop
    anywhere within about 1e-5 us of each other (hypothesis found k1 = k2 = 1e-5 / us, u = 35 740 us: 1.4e-5
    us apart, far under the 1 us timestamp resolution that the bound of issue 18 is about)."""
    k2 = k1 * ratio
    r0 = v0 - dr
    u, pol, _ = crossing_decay(v0, r0, L, k1, k2, th_on, th_off)
    _, inv_k1, c12, k2n = rate_consts(k1, k2, 5.0)
    uf, pf, e1 = crossing_fast(v0, r0, L, k1, k2, th_on, th_off, inv_k1, c12, k2n)
    assert (uf >= 0) == (u >= 0)
    if u >= 0:
        assert pf == pol
        a, b, k2n_ = d_coeffs(v0, r0, L, k1, k2)
        slope = abs(k1 * a * math.exp(-k1 * u) + k2n_ * b * math.exp(-k2n_ * u))
        cond_us = 8 * np.finfo(float).eps * (abs(a) + abs(b)) / slope if slope > 0 else math.inf
        assert uf == pytest.approx(u, rel=1e-12, abs=2e-6 + cond_us)
        assert e1 == pytest.approx(math.exp(-k1 * uf), rel=1e-12, abs=1e-300)


def test_crossing_fast_takes_its_closed_form_step():
    """A burst step of a bright LED (the reference just reset to the photoreceptor, a slow high-pass): the
    closed-form step gives the exact solver's crossing to rounding."""
    k1, k2, L, v0 = 0.2, 5e-6, 5.0, 3.0
    _, inv_k1, c12, k2n = rate_consts(k1, k2, 5.0)
    u, pol, e1 = crossing_decay(v0, v0, L, k1, k2, 0.21, 0.21)
    uf, pf, e1f = crossing_fast(v0, v0, L, k1, k2, 0.21, 0.21, inv_k1, c12, k2n)
    assert pf == pol == 1
    assert uf == pytest.approx(u, rel=1e-14) and e1f == pytest.approx(e1, rel=1e-14)
