"""A translation-z cell's rate as the mean over its whole walk: windows started part way into the shipped
trajectory (the same poses and speeds, no start from rest), weighted by the time the shipped sequence spends
at each part of the leg, and used alike by ``evlc-sim calibrate`` and ``python -m evaluate.rates``.

References are computed here independently: the leg's time shares by sampling the ping-pong's phase on a
fine time grid, the poses by evaluating the unshifted trajectory.
"""

import math

import numpy as np
import pytest

import evlc_sim.evaluation.rates as rates_mod
from evlc_sim.errors import EvlcError
from evlc_sim.evaluation.calibrate import CalibrateConfig, fit, write_calibration
from evlc_sim.evaluation.paper import Cell
from evlc_sim.evaluation.rates import (
    WALK_WINDOWS,
    CellRates,
    cell_config,
    cell_rates,
    cell_windows,
    leg_weights,
    paper_rate,
)
from evlc_sim.scene.trajectory import ShiftedTrajectory, make_trajectory, translation_z_leg_s
from evlc_sim.synth.generator import SequenceGenerator

WALKS = [Cell("translation-z", s, 1200.0) for s in ("low", "medium", "high")]


def _shares_by_sampling(leg_s: float, seq_s: float, n: int) -> np.ndarray:
    """Time share per leg part from the phase of a fine time grid (out, back, out, ...)."""
    t = (np.arange(2_000_000) + 0.5) * seq_s / 2_000_000
    u = np.mod(t, 2 * leg_s)
    phase = np.where(u < leg_s, u, 2 * leg_s - u)
    part = np.minimum((phase / leg_s * n).astype(int), n - 1)
    return np.bincount(part, minlength=n) / len(t)


@pytest.mark.parametrize("leg,seq,n", [(10.567, 60.7, 6), (10.567, 63.1, 8), (1.0, 1.5, 2), (2.0, 1.0, 4),
                                       (10.567, 10.567, 6)])
def test_leg_weights_are_the_sequence_time_shares_and_sum_to_one(leg, seq, n):
    w = np.array(leg_weights(leg, seq, n))
    assert w.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(w, _shares_by_sampling(leg, seq, n), atol=2e-5)
    with pytest.raises(EvlcError):
        leg_weights(leg, seq, 0)


def test_walk_windows_cover_the_leg_and_other_motions_run_once_from_the_start():
    for c in WALKS:
        full = cell_config(c, None, 0)
        leg = translation_z_leg_s(full.trajectory)
        wins = cell_windows(c, 0.1)
        n = WALK_WINDOWS["translation-z"]
        assert len(wins) == n and math.isclose(sum(w.weight for w in wins), 1.0)
        mids = np.array([w.start_s + w.duration_s / 2 for w in wins])
        assert np.allclose(mids, leg * (np.arange(n) + 0.5) / n, atol=1e-5)
        assert wins[0].start_s > 0 and wins[-1].start_s + wins[-1].duration_s < leg
        # the shipped sequence (the paper's mean length) ends part way into a leg: unequal shares
        assert np.allclose([w.weight for w in wins], leg_weights(leg, full.duration_s, n))
    assert cell_windows(WALKS[0], 0.1, walk_windows={"translation-z": 0})[0].start_s == 0
    (rot,) = cell_windows(Cell("rotation", "high", 1200.0), 0.1)
    assert rot.start_s == 0 and rot.duration_s >= 1.0 and rot.weight == 1.0
    with pytest.raises(EvlcError, match="do not fit"):
        cell_windows(WALKS[0], 2.0)


def test_a_shifted_trajectory_is_the_full_walk_there_moving_at_walking_speed():
    """No start from rest: the pose and twist at a window's start are the full walk's at that time."""
    cfg = cell_config(WALKS[1], None, 7)
    full = make_trajectory(cfg.trajectory, cfg.duration_s, np.random.default_rng(5), np.eye(4))
    for w in cell_windows(WALKS[1], 0.1):
        off = int(round(w.start_s * 1e6))
        sh = ShiftedTrajectory(full, off)
        t = np.array([0, 1000, 50_000])
        assert np.allclose(sh.pose(t), full.pose(t + off)) and np.allclose(sh.twist(t), full.twist(t + off))
    mid = ShiftedTrajectory(full, int(4.3e6))  # mid-leg: walking at its speed, not from rest
    assert np.linalg.norm(mid.twist(np.array([0]))[0, 3:]) == pytest.approx(cfg.trajectory.speed_m_s, rel=0.05)
    assert np.linalg.norm(full.twist(np.array([0]))[0, 3:]) < 0.1
    with pytest.raises(EvlcError):
        ShiftedTrajectory(full, -1)


def test_the_generator_started_later_is_where_the_shipped_walk_is():
    cell = WALKS[0]
    full_cfg = cell_config(cell, None, 7)
    start = 6.0
    with SequenceGenerator(cell_config(cell, 0.01, 7), start_s=start, path_duration_s=full_cfg.duration_s) as gen:
        T0, tw0 = gen.trajectory.pose(np.array([0]))[0], gen.trajectory.twist(np.array([0]))[0]
        out = gen.step()
        assert len(out.events) > 0
    with SequenceGenerator(full_cfg) as whole:
        T, tw = whole.trajectory.pose(np.array([int(start * 1e6)]))[0], whole.trajectory.twist(
            np.array([int(start * 1e6)]))[0]
    assert np.allclose(T0, T) and np.allclose(tw0, tw)
    d = np.linalg.norm(T0[:3, 3] - np.array(full_cfg.trajectory.target_m))
    assert d < full_cfg.trajectory.start_distance_m - 5  # metres walked, not the start of the walk
    with pytest.raises(EvlcError, match="cover"):
        SequenceGenerator(cell_config(cell, 0.5, 7), start_s=1.0, path_duration_s=1.2)


def _fake_runs(monkeypatch):
    """synthetic_rates replaced by a rate that grows along the walk (and records its calls)."""
    calls = []

    def fake(cell, duration_s, seed, knobs=None, overrides=(), progress=None, start_s=0.0):
        calls.append((cell.name, start_s, duration_s))
        r = 1.0 + start_s ** 2
        return CellRates(cell.name, duration_s, r, 0.5 * r, 0.5 * r, 0.0, 0.0)

    monkeypatch.setattr(rates_mod, "synthetic_rates", fake)
    return calls


def test_cell_rates_is_the_weighted_mean_and_the_fit_and_the_script_use_it(monkeypatch, tmp_path):
    import evaluate.rates as script

    calls = _fake_runs(monkeypatch)
    cell = WALKS[2]
    wins = cell_windows(cell, 0.1)
    want = sum(w.weight * (1.0 + w.start_s ** 2) for w in wins)
    r = cell_rates(cell, 0.1, 7)
    assert r.total == pytest.approx(want) and r.duration_s == pytest.approx(0.1 * len(wins))
    assert [c[1] for c in calls] == [w.start_s for w in wins]
    assert r.sampling.startswith(f"{len(wins)} x 0.1 s at ") and r.windows == len(wins)
    res = fit({cell: paper_rate(cell)}, {}, CalibrateConfig(iterations=0))
    assert res.rates[cell.name].total == pytest.approx(want)
    out = tmp_path / "fit.yaml"
    write_calibration(res, out, CalibrateConfig(), "test targets", "evlc-sim calibrate --test")
    text = out.read_text()
    assert "walk_windows:" in text and "sampling: 6 x 0.1 s at" in text
    assert "translation-z 6 runs over its leg, time-weighted" in text
    rows = script.measure(0.1, 7, "none")
    row = next(x for x in rows if x["cell"] == cell.name)
    assert row["total"] == pytest.approx(want)
    assert script._runs(row) == f"{len(wins)} x 0.1 over the leg"
    assert script._runs(next(x for x in rows if x["motion"] == "static")) == "0.1"
