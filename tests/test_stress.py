"""Stress sweeps: a small sweep with the built-in decoder and weakened copies passed as entry points."""

import json
import pickle

import pytest
import yaml

from evlc_sim import EvlcError
from evlc_sim.cli import main
from evlc_sim.config import configs_dir
from evlc_sim.stress import METRICS, failure_point, load_sweep, plan_points, point_seed, sweep_point_seed

SWEEP = {
    "name": "tiny-distance",
    "seed": 1,
    "base": {"duration_s": 0.12, "scene": {"backend": "analytic"}},
    "scoring": {"warmup_us": 30000},
    "axes": [{"key": "static.distance_m", "values": [4, 20]}],
}
DECODERS = ["timemap", "flip=stress_decoders:FlipEveryOther", "drop=stress_decoders:DropHalf",
            "broken=stress_decoders:Broken"]


@pytest.fixture(scope="module")
def sweep_out(tmp_path_factory):
    d = tmp_path_factory.mktemp("stress")
    (d / "tiny.yaml").write_text(yaml.safe_dump(SWEEP))
    args = [str(d / "tiny.yaml"), "--out", str(d / "out"), "--quiet"]
    for spec in DECODERS:
        args += ["--decoder", spec]
    assert main(["stress", *args]) == 0
    return d, args


def test_weakened_decoders_score_worse_in_tables_and_plots(sweep_out):
    d, _ = sweep_out
    out = d / "out"
    summ = json.loads((out / "summary.json").read_text())
    assert summ["points"] == 2 and summ["decoders"] == ["timemap", "flip", "drop", "broken"]
    curves = summ["axes"]["static.distance_m"]["decoders"]
    for i in range(2):
        good, flip, drop = (curves[k]["curves"] for k in ("timemap", "flip", "drop"))
        assert good["id_error_rate"][i] == 0.0 and good["word_rate"][i] == 1.0
        assert flip["id_error_rate"][i] > 0.3  # every other detection carries a wrong ID
        assert drop["word_rate"][i] < 0.75 and drop["id_error_rate"][i] == 0.0
        assert curves["broken"]["curves"]["word_rate"][i] is None
    rec = json.loads((out / "points" / "static.distance_m=4.json").read_text())
    assert "broken on purpose" in rec["decoders"]["broken"]["error"]
    assert rec["decoders"]["timemap"]["summary"]["ber"] is not None
    assert rec["seed"] == point_seed(1, "static.distance_m=4")
    md = (out / "summary.md").read_text()
    assert "| 20 | `flip` |" in md and "`timemap`: never below the threshold" in md
    for key, _, _ in METRICS:
        png = out / "plots" / f"static.distance_m__{key}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "plots" / "static.distance_m.png").stat().st_size > 10_000
    assert not (out / "sequences" / "static.distance_m=4").exists()


def test_rerun_skips_finished_points(sweep_out):
    d, args = sweep_out
    out = d / "out"
    before = {p.name: p.stat().st_mtime_ns for p in (out / "points").glob("*.json")}
    assert main(["stress", *args]) == 0
    assert {p.name: p.stat().st_mtime_ns for p in (out / "points").glob("*.json")} == before


def test_a_failing_point_is_reported_and_skipped(tmp_path, capsys):
    sw = dict(SWEEP, base={"duration_s": 0.05, "scene": {"backend": "analytic"}},
              axes=[{"key": "sensor.width", "values": [1000, 1280]}])
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sw))
    assert main(["stress", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "point sensor.width=1000 failed" in err and "event camera size 1000x720" in err
    summ = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summ["points"] == 1 and summ["failed_points"] == ["sensor.width=1000"]
    assert (tmp_path / "o" / "failed" / "sensor.width=1000.json").is_file()


def test_sweep_config_rejects_unknown_keys(tmp_path, capsys):
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(dict(SWEEP, colour="red")))
    assert main(["stress", str(tmp_path / "a.yaml"), "--out", str(tmp_path / "o")]) == 1
    assert "unknown key colour" in capsys.readouterr().err
    bad_axis = dict(SWEEP, axes=[{"key": "static.distnce_m", "values": [1]}])
    with pytest.raises(EvlcError, match="distnce_m"):
        plan_points(load_sweep_dict(tmp_path, bad_axis), ["timemap"])


def load_sweep_dict(tmp_path, d):
    p = tmp_path / "x.yaml"
    p.write_text(yaml.safe_dump(d))
    return load_sweep(p)


def test_every_shipped_sweep_plans(tmp_path):
    names = sorted(p.stem for p in (configs_dir() / "stress").glob("*.yaml"))
    assert {"distance", "lux", "word_length", "base_period", "jitter", "bandwidth", "rotation"} <= set(names)
    for name in names:
        sweep = load_sweep(name)
        pts = plan_points(sweep, ["timemap"])
        assert len(pts) >= 3 and len({p.name for p in pts}) == len(pts)
        assert pickle.loads(pickle.dumps(pts[-1])) == pts[-1]  # a distributed runner ships points
        assert len({sweep_point_seed(sweep, p) for p in pts}) >= (len(pts) if sweep.seed_mode == "point" else 1)


def test_random_design_and_offsets(tmp_path):
    sw = load_sweep_dict(tmp_path, {
        "design": "random", "samples": 5, "seed": 3, "base": {"scene": {"backend": "analytic"}},
        "axes": [{"key": "lux", "range": [1, 1e5], "scale": "log"},
                 {"key": "sensor.biases.bias_diff_on", "values": [-20, 40], "mode": "add"}]})
    pts = plan_points(sw, ["timemap"])
    again = plan_points(sw, ["timemap"])
    assert [p.values for p in pts] == [p.values for p in again] and len(pts) == 5
    for p in pts:
        lux = dict(p.values)["lux"]
        assert 1 <= lux <= 1e5
        # medium preset: bias_diff_on 60, plus the offset
        assert f"sensor.biases.bias_diff_on={60 + dict(p.values)['sensor.biases.bias_diff_on']}" in p.overrides


def test_failure_point():
    assert failure_point([1, 2, 3, 4], [1.0, 0.9, 0.3, 0.1], 0.5) == 3
    assert failure_point([1, 2], [0.9, 0.8], 0.5) is None
    assert failure_point([1, 2], [0.1, None], 0.5) == "everywhere"
