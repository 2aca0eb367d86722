"""The rate calibration: texture contrast, the calibration's config layer, the fit, recorded rates, the CLI."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from evlc_sim.errors import EvlcError
from evlc_sim.evaluation.calibrate import (
    CalibrateConfig,
    fit,
    knobs_at_bound,
    markdown,
    recorded_targets,
    write_calibration,
)
from evlc_sim.evaluation.paper import Cell
from evlc_sim.evaluation.rates import (
    MOTION_DURATION_S,
    PAPER_CELLS,
    CellRates,
    cell_duration,
    paper_rate,
    parse_motion_durations,
    recorded_rate,
    synthetic_rates,
)
from evlc_sim.events import EVENT_DTYPE
from evlc_sim.io.events_h5 import EventsWriter
from evlc_sim.scene.mujoco import MARKER_MATERIALS, MujocoScene, load_model, scale_texture_contrast, scene_path
from evlc_sim.sim.sensor_config import BiasMapping
from evlc_sim.synth.calibrated import KNOBS, load_knobs
from evlc_sim.synth.config import resolve_config

ENV = {**os.environ, "PYTHONWARNINGS": "ignore"}


def _theta(scale: float, bias: int) -> float:
    """A threshold of the factory mapping (:class:`BiasMapping`) at ``bias``, times a threshold scale."""
    m = BiasMapping()
    return m.theta_on_at_zero_log * scale * math.exp(bias / m.diff_code_scale)


def test_texture_contrast_is_a_power_of_each_texel_and_material_colour_towards_the_brightest():
    model, _ = load_model(scene_path("floor_markers"))
    before, mat = model.tex_data.copy(), model.mat_rgba.copy()
    scale_texture_contrast(model, 0.4)
    rgb = np.maximum(mat[:, :3].astype(float), 1 / 255)
    top = rgb.max(axis=0)
    assert np.allclose(model.mat_rgba[:, :3], top * (rgb / top) ** 0.4, rtol=1e-6)
    assert np.array_equal(model.mat_rgba[:, 3], mat[:, 3])
    for i in range(model.ntex):
        nch = int(model.tex_nchannel[i])
        a, n = int(model.tex_adr[i]), int(model.tex_width[i] * model.tex_height[i] * nch)
        t = np.maximum(before[a:a + n].reshape(-1, nch).astype(float), 1.0)
        top = t.max(axis=0)
        want = np.clip(np.rint(top * (t / top) ** 0.4), 1, 255)
        got = model.tex_data[a:a + n].reshape(-1, nch)
        assert np.array_equal(got, want.astype(np.uint8))
        # the brightest texel keeps its value; every log contrast shrinks
        assert np.array_equal(got.max(axis=0), np.rint(top).astype(np.uint8))
    with pytest.raises(EvlcError, match="texture_contrast must be > 0"):
        scale_texture_contrast(model, 0.0)



def _texture(model, name):
    import mujoco

    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXTURE, name)
    nch = int(model.tex_nchannel[i])
    a, n = int(model.tex_adr[i]), int(model.tex_width[i] * model.tex_height[i] * nch)
    return model.tex_data[a:a + n].reshape(-1, nch).astype(float)


def test_surface_contrast_scales_the_room_and_keeps_the_printed_boards():
    import mujoco

    plain = MujocoScene("floor_markers", 16).model
    room = MujocoScene("floor_markers", 16, surface_contrast=0.25).model
    for tex in ("aruco_a1", "aprilgrid"):  # the prints keep their ink and paper exactly
        assert np.array_equal(_texture(room, tex), _texture(plain, tex))
    names = [mujoco.mj_id2name(plain, mujoco.mjtObj.mjOBJ_MATERIAL, j) for j in range(plain.nmat)]
    kept = np.array([nm in MARKER_MATERIALS for nm in names])
    assert kept.sum() >= 3 and (~kept).sum() >= 4
    assert np.array_equal(room.mat_rgba[kept], plain.mat_rgba[kept])
    # the room's log contrast shrinks by the factor, towards the room's brightest material / texel
    rgb = np.maximum(plain.mat_rgba[~kept, :3].astype(float), 1 / 255)
    top = rgb.max(axis=0)
    assert np.allclose(room.mat_rgba[~kept, :3], top * (rgb / top) ** 0.25, rtol=1e-6)
    f0, f1 = np.log(_texture(plain, "floor_tiles")), np.log(_texture(room, "floor_tiles"))
    span0, span1 = np.ptp(f0, axis=0), np.ptp(f1, axis=0)
    assert np.all(span0 > 0.2) and np.allclose(span1, 0.25 * span0, atol=0.02)
    # applied first, then the whole-scene scale on top
    both = MujocoScene("floor_markers", 16, texture_contrast=0.5, surface_contrast=0.25).model
    again, _ = load_model(scene_path("floor_markers"))
    scale_texture_contrast(again, 0.25, MARKER_MATERIALS)
    scale_texture_contrast(again, 0.5)
    assert np.array_equal(both.tex_data, again.tex_data) and np.allclose(both.mat_rgba, again.mat_rgba)
    with pytest.raises(EvlcError, match="surface_contrast must be > 0"):
        scale_texture_contrast(again, -1.0, MARKER_MATERIALS, "scene.surface_contrast")


def test_calibration_layer_sets_the_presets_thresholds_and_the_scenes_contrast(tmp_path):
    knobs = {"threshold_scale.low": 2.0, "threshold_scale.high": 0.5, "texture_contrast.floor_markers": 0.5,
             "texture_contrast.wall_markers": 1.25}
    low = resolve_config("rotation", "low", knobs=knobs)
    assert math.isclose(low.sensor.theta_on_log, _theta(2.0, 60))
    assert math.isclose(low.sensor.theta_off_log, _theta(2.0, 180))
    assert low.scene.texture_contrast == 0.5
    high = resolve_config("translation-z", "high", knobs=knobs)
    assert math.isclose(high.sensor.theta_on_log, _theta(0.5, 45))
    assert high.scene.texture_contrast == 1.25
    medium = resolve_config("dynamic", "medium", knobs=knobs)  # no knob of its own: the model's defaults
    assert math.isclose(medium.sensor.theta_on_log, _theta(1.0, 60))
    assert medium.scene.texture_contrast == 1.0
    # the user's settings win over the calibration
    mine = resolve_config("rotation", "low", overrides=["sensor.mapping.theta_on_at_zero_log=0.2",
                                                       "scene.texture_contrast=2"], knobs=knobs)
    assert math.isclose(mine.sensor.theta_on_log, _theta(0.2 / BiasMapping().theta_on_at_zero_log, 60))
    assert mine.scene.texture_contrast == 2.0
    # a calibration file by path, and none
    f = tmp_path / "cal.yaml"
    f.write_text(yaml.safe_dump({"knobs": {"threshold_scale.medium": 1.5}}))
    cal = resolve_config("static", "medium", overrides=[f"rate_calibration={f}"])
    assert math.isclose(cal.sensor.theta_on_log, _theta(1.5, 60)) and cal.rate_calibration == str(f)
    off = resolve_config("static", "medium", overrides=["rate_calibration=none"])
    assert math.isclose(off.sensor.theta_on_log, _theta(1.0, 60))


@pytest.mark.parametrize("text,needle", [
    ({"knobs": {"threshold_scale.ultra": 1.0}}, "unknown knob 'threshold_scale.ultra'"),
    ({"knobs": {"threshold_scale.low": 3.9}}, "must be a number in 0.5..2 \\(its physical range"),
    ({"knobs": {"texture_contrast.floor_markers": 0.21}}, "must be a number in 0.45..1.3"),
    ({"knobz": {}}, "has no 'knobs:' mapping"),
])
def test_bad_calibration_files_are_refused(tmp_path, text, needle):
    f = tmp_path / "cal.yaml"
    f.write_text(yaml.safe_dump(text))
    with pytest.raises(EvlcError, match=needle):
        load_knobs(str(f))
    with pytest.raises(EvlcError, match="no rate calibration 'nope'"):
        load_knobs("nope")


def test_shipped_calibration_loads():
    knobs = load_knobs("evlc")
    assert set(knobs) <= set(KNOBS) and knobs


def _power_law_model(true_knobs):
    """A cell's rate as a known power law of the knobs (the fit's own local model, to test the numerics)."""
    ex = {"threshold_scale": -0.8, "texture_contrast": 1.4}

    def measure(cell, duration_s, seed, knobs):
        k = {n: knobs.get(n, 1.0) / true_knobs.get(n, 1.0) for n in KNOBS}
        led = paper_rate(cell) * 0.6 * k[f"threshold_scale.{cell.sensitivity}"] ** ex["threshold_scale"]
        scene = 0.0
        if cell.motion != "static":
            sc = {"translation-z": "wall_markers", "rotation": "floor_markers", "dynamic": "objects"}[cell.motion]
            scene = (paper_rate(cell) * 0.4 * k[f"threshold_scale.{cell.sensitivity}"] ** -1.0
                     * k[f"texture_contrast.{sc}"] ** ex["texture_contrast"])
        if cell.motion == "static":
            led /= 0.6
        return CellRates(cell.name, duration_s, led + scene, led, scene, 0.0, 0.0)

    return measure


def test_fit_reaches_the_targets_of_a_known_power_law_in_few_runs():
    cells = [Cell(m, s, 1200.0) for m in ("static", "translation-z", "rotation") for s in ("low", "high")]
    targets = {c: paper_rate(c) for c in cells}
    truth = {"threshold_scale.low": 1.8, "threshold_scale.high": 0.6, "texture_contrast.wall_markers": 1.2,
             "texture_contrast.floor_markers": 0.55}
    seen = []
    res = fit(targets, {}, CalibrateConfig(iterations=4, tolerance=1.05), measure=_power_law_model(truth),
              checkpoint=lambda r: seen.append(dict(r.knobs)))
    assert len(seen) >= 4 and seen[-1] == res.knobs  # start, two secants, every step: a file after each
    for r in res.rows():
        assert abs(r["ln_residual"]) < math.log(1.05), r
    for k, v in truth.items():
        assert math.isclose(res.knobs[k], v, rel_tol=0.1), (k, res.knobs[k], v)
    assert res.runs <= 6 + 6 + 4 + 4 * 6
    # a re-run from the fit's knobs and exponents needs one round only
    again = fit(targets, res.knobs, CalibrateConfig(iterations=4, tolerance=1.05), res.exponents,
                measure=_power_law_model(truth))
    assert again.runs == len(cells)


def test_fit_runs_each_cell_as_long_as_the_rates_script_does(tmp_path):
    """The fit's objective is the figure ``python -m evaluate.rates`` prints: the rotation over its whole
    move-and-hold cycle, the other motions over ``duration_s`` (one shared definition)."""
    import evaluate.rates as script

    assert MOTION_DURATION_S["rotation"] >= 1.0
    seen: dict[str, set[float]] = {}
    model = _power_law_model({"threshold_scale.high": 0.8, "texture_contrast.floor_markers": 0.7})

    def measure(cell, duration_s, seed, knobs):
        seen.setdefault(cell.motion, set()).add(duration_s)
        return model(cell, duration_s, seed, knobs)

    cells = [c for c in PAPER_CELLS if c.sensitivity == "high"]
    res = fit({c: paper_rate(c) for c in cells}, {}, CalibrateConfig(duration_s=0.1, iterations=2), measure=measure)
    assert seen["rotation"] == {MOTION_DURATION_S["rotation"]}
    assert seen["static"] == seen["translation-z"] == seen["dynamic"] == {0.1}
    out = tmp_path / "fit.yaml"
    write_calibration(res, out, CalibrateConfig(), "test targets", "evlc-sim calibrate --test")
    assert yaml.safe_load(out.read_text())["fit"]["motion_duration_s"] == dict(MOTION_DURATION_S)
    assert "0.1 s per cell (rotation 1 s; translation-z 6 runs over its leg, time-weighted)" in out.read_text()
    assert script.MOTION_DURATION_S is MOTION_DURATION_S  # the script's rotation runs are the fit's
    assert cell_duration(Cell("rotation", "low", 1200.0), 2.0) == 2.0  # never shorter than asked
    assert parse_motion_durations(["rotation=0.5"])["rotation"] == 0.5
    for bad in ("rotation", "spin=1", "rotation=99", "rotation=x"):
        with pytest.raises(EvlcError, match="MOTION=SECONDS"):
            parse_motion_durations([bad])


def test_fit_holds_a_knob_at_its_physical_bound_and_reports_it(tmp_path):
    """Targets that need the Low thresholds x4 (outside 0.5..2): the fit stops at 2, says "at bound", and the
    other knobs still fit the cells they can with it held there."""
    cells = [Cell("static", "low", 1200.0), Cell("static", "high", 1200.0), Cell("translation-z", "high", 1200.0)]
    targets = {c: paper_rate(c) for c in cells}
    truth = {"threshold_scale.low": 4.0, "threshold_scale.high": 0.7, "texture_contrast.wall_markers": 1.1}
    res = fit(targets, {}, CalibrateConfig(iterations=6, tolerance=1.05), measure=_power_law_model(truth))
    assert res.knobs["threshold_scale.low"] == KNOBS["threshold_scale.low"].hi == 2.0
    assert knobs_at_bound(res.knobs) == {"threshold_scale.low": "hi"}
    rows = {r["cell"]: r for r in res.rows()}
    assert rows["static-low-1200"]["ratio"] > 1.5  # the gap stays visible, not absorbed
    for n in ("static-high-1200", "translation-z-high-1200"):  # their knobs are free
        assert abs(rows[n]["ln_residual"]) < math.log(1.05), rows[n]
    assert math.isclose(res.knobs["threshold_scale.high"], 0.7, rel_tol=0.05)
    assert all(KNOBS[k].lo <= v <= KNOBS[k].hi for k, v in res.knobs.items())
    assert "yes (hi): a model gap" in markdown(res)
    out = tmp_path / "fit.yaml"
    write_calibration(res, out, CalibrateConfig(), "test targets", "evlc-sim calibrate --test")
    assert yaml.safe_load(out.read_text())["fit"]["at_bound"] == {"threshold_scale.low": "hi"}


def test_fit_file_round_trips_through_the_config_layer(tmp_path):
    cells = [Cell("static", "low", 1200.0)]
    res = fit({cells[0]: 0.2}, {}, CalibrateConfig(iterations=3), measure=_power_law_model({"threshold_scale.low": 2}))
    out = tmp_path / "fit.yaml"
    write_calibration(res, out, CalibrateConfig(), "test targets", "evlc-sim calibrate --test")
    data = yaml.safe_load(out.read_text())
    assert data["fit"]["cells"]["static-low-1200"]["target_mev_s"] == 0.2
    cfg = resolve_config("static", "low", overrides=[f"rate_calibration={out}"])
    assert math.isclose(cfg.sensor.theta_on_log, _theta(res.knobs["threshold_scale.low"], 60),
                        rel_tol=1e-5)


def test_recorded_rate_streams_an_event_file_and_a_folder(tmp_path):
    rng = np.random.default_rng(0)
    n = 30_000
    ev = np.zeros(n, dtype=EVENT_DTYPE)
    ev["t"] = np.sort(rng.integers(1_000, 2_501_000, n))
    ev["x"], ev["y"], ev["p"] = rng.integers(0, 1280, n), rng.integers(0, 720, n), rng.integers(0, 2, n)
    (tmp_path / "prophesee0").mkdir()
    h5 = tmp_path / "prophesee0" / "events.hdf5"
    with EventsWriter(h5, 1280, 720) as w:
        w.append(ev)
    want = n / ((ev["t"][-1] - ev["t"][0]) / 1e6) / 1e6
    assert math.isclose(recorded_rate(h5, window_us=50_000), want)
    assert math.isclose(recorded_rate(tmp_path), want)
    t = recorded_targets([f"rotation/high/1200={h5},{tmp_path}"])
    assert math.isclose(t[Cell("rotation", "high", 1200.0)], want)
    with pytest.raises(EvlcError, match="no prophesee0/events.hdf5"):
        recorded_rate(tmp_path / "prophesee0")
    with pytest.raises(EvlcError, match="MOTION/SENSITIVITY/LUX=PATH"):
        recorded_targets(["rotation/high/1200"])


def test_synthetic_rates_split_by_source_and_thresholds_lower_the_led_rate():
    cell = Cell("static", "low", 1200.0)
    base = synthetic_rates(cell, 0.02, 3, {"threshold_scale.low": 1.0})
    hi = synthetic_rates(cell, 0.02, 3, {"threshold_scale.low": 2.0})
    for r in (base, hi):
        assert math.isclose(r.total, r.led + r.scene + r.noise) and r.led > 0 and r.scene == 0
    assert hi.led < 0.8 * base.led


def test_cli_calibrate_errors_are_one_line(tmp_path):
    for args, needle in ((["--sequence", "rotation/high/1200"], "MOTION/SENSITIVITY/LUX=PATH"),
                         (["--sequence", f"rotation/high/1200={tmp_path / 'none.hdf5'}"], "no such event file"),
                         (["--start", "nope"], "no rate calibration 'nope'")):
        r = subprocess.run([sys.executable, "-m", "evlc_sim", "calibrate", *args, "--out", str(tmp_path / "c.yaml")],
                           capture_output=True, text=True, env=ENV, timeout=600)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 1 and len(lines) == 1 and lines[0].startswith("evlc-sim: error:") and needle in lines[0]
    assert not (tmp_path / "c.yaml").exists()
