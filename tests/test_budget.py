"""The error budget: what a sequence's files report against the world that made its events."""

import json

import numpy as np
import pytest
import yaml

from evlc_sim import EvlcError, SequenceGenerator, resolve_config, write_sequence
from evlc_sim.calibration import Calibration


def _cfg(profile, seed=4, extra=()):
    return resolve_config("static", "medium", 1200.0, 0.05, seed,
                          overrides=["scene.backend=analytic", f"errors.profile={profile}", *extra])


def test_ideal_files_are_the_truth(tmp_path):
    cfg = _cfg("ideal")
    assert cfg.errors.body_offset_m == 0.0 and cfg.errors.profile == "ideal"
    write_sequence(cfg, tmp_path / "s")
    with SequenceGenerator(cfg) as g:
        true_cal = g.calibration.to_dict()
        leds = {str(l.led_id): list(l.position) for l in g.scene.leds}
    assert yaml.safe_load((tmp_path / "s" / "calibration.yaml").read_text()) == true_cal
    assert json.loads((tmp_path / "s" / "references" / "leds.json").read_text())["LED"] == leds
    gt = json.loads((tmp_path / "s" / "gt" / "errors.json").read_text())
    assert gt["profile"] == "ideal" and gt["mocap_clock_offset_us"] == 0.0
    assert all(v == [0.0, 0.0, 0.0] for v in gt["led_map_offsets_m"].values())


def test_realistic_errors_are_drawn_recorded_and_reproducible(tmp_path):
    cfg = _cfg("realistic")
    assert cfg.errors.profile == "realistic" and cfg.errors.body_offset_m > 0
    for name in ("a", "b"):
        write_sequence(cfg, tmp_path / name)
    a, b = (json.loads((tmp_path / n / "gt" / "errors.json").read_text()) for n in ("a", "b"))
    assert a == b  # the same seed draws the same errors
    rep = Calibration.from_dict(yaml.safe_load((tmp_path / "a" / "calibration.yaml").read_text()))
    true = Calibration.from_dict(a["true_calibration"])
    assert rep == Calibration.from_dict(a["reported_calibration"])
    # The body-to-camera offset is a few centimetres, the focal error a fraction of a percent.
    off = true.event.body_from_cam[:3, 3] - rep.event.body_from_cam[:3, 3]
    assert 1e-3 < np.linalg.norm(off) < 0.5
    assert 0 < abs(rep.event.fx / true.event.fx - 1) < 0.05
    led = np.array(list(a["led_map_offsets_m"].values()))
    assert 0 < np.abs(led).max() < 0.05
    assert a["mocap_clock_offset_us"] != 0.0
    # The events do not depend on the files' errors: the world is the same.
    ev_a = (tmp_path / "a" / "prophesee0" / "events.hdf5").read_bytes()
    write_sequence(_cfg("ideal"), tmp_path / "ideal")
    assert ev_a == (tmp_path / "ideal" / "prophesee0" / "events.hdf5").read_bytes()
    other = write_sequence(resolve_config("static", "medium", 1200.0, 0.05, 5, overrides=[
        "scene.backend=analytic", "errors.profile=realistic"]), tmp_path / "c")
    assert other["events"] > 0
    c = json.loads((tmp_path / "c" / "gt" / "errors.json").read_text())
    assert c["mocap_clock_offset_us"] != a["mocap_clock_offset_us"]  # another seed, other errors


def test_mocap_clock_offset_shifts_the_reported_poses():
    """Stamp t of the motion capture holds the body pose at camera time t + offset (jitter off)."""
    from dataclasses import replace

    from evlc_sim.scene.trajectory import TrajectoryConfig, make_trajectory

    cfg = _cfg("custom", extra=["errors.mocap_clock_offset_us=3000", "pose_noise_m=0"])
    with SequenceGenerator(cfg) as g0:
        bfc = g0.calibration.event.body_from_cam
    tcfg = replace(TrajectoryConfig(), kind="rotation", target_m=tuple(cfg.static.board_center_m),
                   distance_m=cfg.static.distance_m)
    traj = make_trajectory(tcfg, cfg.duration_s, np.random.default_rng(1), bfc)
    with SequenceGenerator(cfg, trajectory=traj) as g:
        t, T = g.gt_poses()
        off = g.errors.mocap_offset_us
    assert off != 0.0
    np.testing.assert_allclose(T, traj.pose(t.astype(np.float64) + off), atol=1e-12)
    assert not np.allclose(T, traj.pose(t.astype(np.float64)), atol=1e-9)


def test_unknown_profile_and_bad_sizes_are_refused():
    with pytest.raises(EvlcError, match="errors preset"):
        _cfg("sloppy")
    with pytest.raises((EvlcError, ValueError), match="body_offset_m"):
        _cfg("custom", extra=["errors.body_offset_m=-1"])
