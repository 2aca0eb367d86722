import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

ENV = {**os.environ, "PYTHONWARNINGS": "ignore"}


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "evlc_sim", *args], capture_output=True, text=True, cwd=cwd,
                          env=ENV, timeout=600)


@pytest.mark.parametrize("args,needle", [
    (["generate", "--duration", "0.05", "--set", "sensor.bogus=1"], "unknown key sensor.bogus"),
    (["generate", "--duration", "-1"], "duration_s must be positive"),
    (["generate", "--duration", "0.05", "--config", "/nonexistent.yaml"], "cannot read config"),
])
def test_generate_errors_one_line_no_output(tmp_path, args, needle):
    out = tmp_path / "D"
    r = cli(*args, "--out", str(out))
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("evlc-sim: error:") and needle in lines[0]
    assert "Traceback" not in r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_info_and_localize_errors(tmp_path):
    for cmd in (["info", str(tmp_path / "nope")], ["localize", str(tmp_path)]):
        r = cli(*cmd)
        assert r.returncode == 1 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    r = cli("generate")
    assert r.returncode == 2  # argparse usage error


def test_generate_is_reproducible_and_plain_h5py_reads_it(tmp_path):
    outs = []
    for name in ("A", "B"):
        d = tmp_path / name
        r = cli("generate", "--scenario", "static", "--sensitivity", "low", "--lux", "1200", "--duration", "0.2",
                "--seed", "0", "--out", str(d), "--quiet")
        assert r.returncode == 0, r.stderr
        outs.append(d)
    data = []
    for d in outs:
        with h5py.File(d / "prophesee0" / "events.hdf5", "r") as f:
            assert {"x", "y", "t", "p"} <= set(f["raw_events"]) and {"t", "type"} <= set(f["trigger"])
            data.append({k: f[f"raw_events/{k}"][()] for k in "xytp"})
    assert len(data[0]["t"]) > 1000
    for k in "xytp":
        assert np.array_equal(data[0][k], data[1][k])
    r = cli("generate", "--duration", "0.2", "--out", str(outs[0]), "--quiet")
    assert r.returncode == 1 and "already exists" in r.stderr
    r = cli("info", str(outs[0]))
    assert r.returncode == 0 and "events" in r.stdout and "LEDs" in r.stdout


def test_demo_end_to_end(tmp_path):
    r = cli("demo", "--out", str(tmp_path / "demo"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "LEDs decoded: 4 of 4" in r.stdout and "demo: OK" in r.stdout
    assert (tmp_path / "demo" / "sequence.yaml").is_file()


def test_localize_cmax_writes_json_and_bad_options_fail_in_one_line(static_sequence, tmp_path, capsys):
    import json

    from evlc_sim.cli import main

    out = tmp_path / "loc.json"
    assert main(["localize", str(static_sequence), "--method", "cmax", "--warp", "flow", "--out", str(out),
                 "--quiet"]) == 0
    res = json.loads(out.read_text())
    assert res["summary"]["method"] == "cmax" and res["summary"]["warp"] == "flow"
    assert res["config"]["centres"] == "events"
    out2 = tmp_path / "loc_decodes.json"
    assert main(["localize", str(static_sequence), "--method", "cmax", "--warp", "flow", "--centres", "decodes",
                 "--out", str(out2), "--quiet"]) == 0
    res2 = json.loads(out2.read_text())
    assert res2["config"]["centres"] == "decodes"
    assert [f["centres_px"] for f in res2["frames"]] != [f["centres_px"] for f in res["frames"]]
    assert "motion compensation: CMax flow warp" in capsys.readouterr().out
    assert main(["localize", str(static_sequence), "--num-bits", "40", "--quiet"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["evlc-sim: error: num_bits must be 1..32, got 40"]
