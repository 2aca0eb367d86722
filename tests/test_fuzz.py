"""The fuzz harness of issue 19: every damaged input gives one ``evlc-sim: error:`` line and a non-zero exit,
or a result equal to the undamaged one, or one with a note (in ``info``) that says what was repaired.

Each case damages a copy of the small static sequence (:mod:`damage`: the named families of the issue,
random truncations and byte flips of every file, folders and symlinks in place of files) and runs the
commands in-process (``evlc_sim.cli.main``). A fast sample runs in the normal suite; ``pytest -m fuzz``
runs every case through every command.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import damage as D
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

COMMANDS = ("localize", "view", "export", "info")
#: Notes that say nothing about a repair (the index of a scanned file is stored or reused).
_NEUTRAL = ("index built", "index read from", "built in memory", "event scan read from")


def _argv(cmd: str, seq: Path, work: Path) -> list:
    return {"info": ["info", seq, "--json"],
            "localize": ["localize", seq, "--quiet", "--out", work / "loc.json"],
            "view": ["view", seq, "--out", work / "view.png", "--quiet"],
            "export": ["export", seq, "--out", work / "exp"]}[cmd]


def _result(cmd: str, outcome: D.Outcome, work: Path):
    """What a successful command produced, in a form comparable across copies of the sequence."""
    if cmd == "info":
        s = json.loads(outcome.out)
        return {k: v for k, v in s.items() if k not in ("path", "notes")}
    if cmd == "localize":
        res = json.loads((work / "loc.json").read_text())
        keep = ("leds_decoded", "frames_with_pose", "frames", "detection_rate", "position_error_median_m")
        return {"frames": res["frames"], **{k: res["summary"].get(k) for k in keep}}
    if cmd == "view":
        return (work / "view.png").read_bytes()
    return {p.name: p.read_bytes() for p in sorted((work / "exp").iterdir())}


def _notes(seq: Path) -> list[str]:
    o = D.run(["info", seq, "--json"])
    return json.loads(o.out)["notes"] if o.kind == "ok" else []


def _clean(work: Path, cmd: str) -> None:
    for name in ("loc.json", "view.png", "exp"):
        p = work / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()


@pytest.fixture(scope="module")
def baseline(static_sequence, tmp_path_factory):
    """Outputs and notes of every command on an undamaged copy."""
    work = tmp_path_factory.mktemp("fuzz_base")
    seq = D.copy_sequence(static_sequence, work / "seq")
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for cmd in COMMANDS:
            o = D.run(_argv(cmd, seq, work))
            assert o.kind == "ok", o
            out[cmd] = _result(cmd, o, work)
        out["notes"] = _notes(seq)
    return out


def check_case(name: str, mutation: D.Mutation, commands, static_sequence: Path, tmp: Path, base) -> dict[str, str]:
    """Damage a fresh copy with ``mutation``, run ``commands`` on it and judge each outcome.

    Returns:
        {command: "error" | "same" | "noted"}; fails the test on a traceback, a second stderr line, a
        partial output, or an accepted result that differs from the undamaged one without a new note.
    """
    work = tmp / name.replace("/", "_").replace(":", "_")
    work.mkdir()
    seq = D.copy_sequence(static_sequence, work / "seq")
    mutation(seq, np.random.default_rng(abs(hash(name)) % 2**32))
    verdicts = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for cmd in [c for c in COMMANDS if c in commands]:  # info last: it may scan and index the events
            o = D.run(_argv(cmd, seq, work))
            assert o.kind != "bad", f"{name} / {cmd}: {o}"
            if o.kind == "error":
                leftovers = [p.name for p in work.iterdir() if p.name != "seq"]
                assert not leftovers, f"{name} / {cmd}: failed but left {leftovers}"
                verdicts[cmd] = "error"
                continue
            if _result(cmd, o, work) == base[cmd]:
                verdicts[cmd] = "same"
            else:
                new = [n for n in _notes(seq) if n not in base["notes"] and not any(k in n for k in _NEUTRAL)]
                assert new, f"{name} / {cmd}: accepted with a different result and no note saying why"
                verdicts[cmd] = "noted"
            _clean(work, cmd)
    shutil.rmtree(work)
    return verdicts


#: The fast sample: one or two cases of every family of issue 19.
FAST_SEMANTIC = ["pose_nan", "pose_zero", "pose_times_reversed", "pose_times_nan", "pose_empty", "leds_nan",
                 "calib_width_640", "calib_fx_negative", "calib_T_singular", "meta_config_list",
                 "meta_num_bits_string", "times_binary", "times_empty", "video_garbage", "ann_unknown_led",
                 "ev_x_65535", "ev_x_1500", "ev_backwards_5000", "ev_reversed", "ev_bad_ms_to_idx",
                 "ev_t_max_negative"]
FAST_SWAPS = ["dir:prophesee0/events.hdf5", "loop:references/leds.json", "dir:sequence.yaml", "dangling:gt_pose.npz"]


def _fast_cases():
    swaps, byts = D.swap_mutations(), D.byte_mutations(6, seed=19)
    cases = [(n, D.SEMANTIC[n]) for n in FAST_SEMANTIC] + [(n, swaps[n]) for n in FAST_SWAPS]
    return cases + list(byts.items())


def test_fuzz_fast_sample(static_sequence, baseline, tmp_path):
    """Every case through info and one other command (rotating), in well under a minute."""
    seen = {}
    for k, (name, m) in enumerate(_fast_cases()):
        seen[name] = check_case(name, m, ("info", COMMANDS[k % 3]), static_sequence, tmp_path, baseline)
    # The harness does see both refusals and repairs.
    kinds = [v for d in seen.values() for v in d.values()]
    assert kinds.count("error") > 10 and kinds.count("noted") >= 3
    assert seen["ev_bad_ms_to_idx"]["info"] in ("same", "noted")  # rescanned: the right result
    assert seen["calib_width_640"]["info"] == "error"  # sensor size of the events against the calibration


@settings(max_examples=8, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(rel=st.sampled_from(D.FILES), frac=st.floats(0, 1), flips=st.lists(st.integers(0, 2**31), max_size=6))
def test_fuzz_hypothesis_truncate_and_flip(static_sequence, baseline, tmp_path_factory, rel, frac, flips):
    """Hypothesis picks the file, the truncation point and the flipped bytes; info and view judge them."""
    def mutation(folder: Path, rng) -> None:
        p = folder / rel
        buf = bytearray(p.read_bytes())
        for f in flips:
            buf[f % max(len(buf), 1)] ^= 0xFF
        p.write_bytes(bytes(buf[: int(frac * len(buf))]) if frac < 1 else bytes(buf))
    tmp = tmp_path_factory.mktemp("hyp")
    check_case(f"{rel}-{frac:.3f}", mutation, ("view", "info"), static_sequence, tmp, baseline)


@pytest.mark.fuzz
@pytest.mark.parametrize("name", sorted({**D.SEMANTIC, **D.swap_mutations()}))
def test_fuzz_full_named(static_sequence, baseline, tmp_path, name):
    mutation = {**D.SEMANTIC, **D.swap_mutations()}[name]
    check_case(name, mutation, COMMANDS, static_sequence, tmp_path, baseline)


@pytest.mark.fuzz
@pytest.mark.parametrize("k", range(12))
def test_fuzz_full_bytes(static_sequence, baseline, tmp_path, k):
    for name, m in D.byte_mutations(16, seed=1000 + k).items():
        check_case(name, m, COMMANDS, static_sequence, tmp_path, baseline)


# ---------------------------------------------------------------- numeric options
BAD_OPTIONS = [
    *[["localize", "{seq}", "--tolerance", v] for v in ("nan", "inf", "-0.1", "0", "1e300")],
    *[["localize", "{seq}", "--lookback-us", v] for v in ("nan", "-1", "0", "1e300")],
    *[["localize", "{seq}", "--num-bits", v] for v in ("nan", "-1", "0", "40")],
    *[["view", "{seq}", "--out", "{tmp}/v.png", opt, v] for opt in ("--t0-ms", "--t1-ms")
      for v in ("nan", "inf", "-inf", "1e300")],
    *[["view", "{seq}", "--out", "{tmp}/v.mp4", opt, v] for opt in ("--window-ms", "--fps")
      for v in ("nan", "inf", "-1", "0", "1e300")],
    *[["export", "{seq}", "--markers", "{tmp}/m.json", "--marker-scale", v] for v in ("nan", "inf", "-1", "0", "1e300")],
    *[["convert", "{seq}/prophesee0/events.hdf5", "--out", "{tmp}/e.raw", opt, v] for opt in ("--width", "--height")
      for v in ("nan", "-1", "0", "70000")],
    *[["demo", "--out", "{tmp}/demo", opt, v] for opt in ("--duration", "--seed") for v in ("nan", "-1")],
]
#: generate: every one of these must be refused for its value (the --out under a file refuses any other).
BAD_GENERATE = [
    *[["--lux", v] for v in ("nan", "inf", "-1", "0", "1e300")],
    *[["--duration", v] for v in ("nan", "inf", "-inf", "-1", "0", "1e300")],
    *[["--seed", v] for v in ("nan", "-1", "1" + "0" * 30)],
    *[["--set", f"{k}={v}"] for k in ("trigger_rate_hz", "pose_rate_hz") for v in ("nan", ".inf", "-1", "0", "1e300")],
    *[["--set", f"sensor.{k}={v}"] for k in ("latency_us", "tau_at_ref_us") for v in ("nan", "-1", ".inf", "1e300")],
    *[["--set", f"protocol.base_period_us={v}"] for v in ("nan", "0", "-1", "1e300")],
]


def test_bad_numeric_options_one_line_and_nothing_written(static_sequence, tmp_path):
    for args in BAD_OPTIONS:
        argv = [a.format(seq=static_sequence, tmp=tmp_path) for a in args]
        o = D.run(argv)
        assert o.kind == "error", f"{args}: {o}"
        assert list(tmp_path.iterdir()) == [], f"{args}: wrote {list(tmp_path.iterdir())}"
    (tmp_path / "file").write_text("")
    for args in BAD_GENERATE:
        o = D.run(["generate", *args, "--out", tmp_path / "file" / "seq", "--quiet"])
        assert o.kind == "error" and "--out" not in o.err, f"{args}: {o}"
    o = D.run(["generate", "--lux", "600", "--out", tmp_path / "file" / "seq", "--quiet"])
    assert o.kind == "error" and "is not a folder" in o.err  # a good value reaches the output check


# ---------------------------------------------------------------- outputs
def test_outputs_checked_before_the_work(static_sequence, tmp_path):
    (tmp_path / "file").write_text("")
    unwritable = Path("/proc/evlc")
    for argv in (["generate", "--duration", "0.05", "--out", tmp_path / "file" / "seq"],
                 ["generate", "--duration", "0.05", "--out", unwritable / "seq"],
                 ["localize", static_sequence, "--quiet", "--out", tmp_path / "file" / "l.json"],
                 ["localize", static_sequence, "--quiet", "--out", unwritable / "l.json"],
                 ["view", static_sequence, "--out", tmp_path / "file" / "v.png"],
                 ["export", static_sequence, "--out", tmp_path / "file" / "exp"],
                 ["export", static_sequence, "--out", tmp_path / "file"],
                 ["export", static_sequence, "--tum", tmp_path],
                 ["convert", static_sequence / "prophesee0/events.hdf5", "--out", tmp_path / "file" / "e.raw"]):
        o = D.run(argv)
        assert o.kind == "error" and ("--out" in o.err or "--tum" in o.err), f"{argv}: {o}"
        assert "Traceback" not in o.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_failed_export_leaves_no_folder_and_folders_follow_the_umask(static_sequence, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    out = tmp_path / "exp"
    o = D.run(["export", static_sequence, "--out", out, "--estimate", bad])
    assert o.kind == "error" and "bad.json" in o.err
    assert list(tmp_path.iterdir()) == [bad]  # nothing half-written, no .tmp- folder
    old = os.umask(0o027)
    try:
        assert D.run(["export", static_sequence, "--out", out]).kind == "ok"
        from evlc_sim.io.atomic import atomic_dir

        with atomic_dir(tmp_path / "seq") as tmp:
            (tmp / "sequence.yaml").write_text("{}\n")
    finally:
        os.umask(old)
    assert (out.stat().st_mode & 0o777) == 0o750 and ((tmp_path / "seq").stat().st_mode & 0o777) == 0o750
    assert sorted(p.name for p in out.iterdir()) == ["active_markers.json", "annotation.xml", "camchain.yaml",
                                                     "gt_event_cam.tum"]
    # An existing folder keeps its other files; the exports are replaced in it.
    (out / "mine.txt").write_text("keep")
    assert D.run(["export", static_sequence, "--out", out]).kind == "ok"
    assert (out / "mine.txt").read_text() == "keep" and not list(tmp_path.glob(".tmp-*"))


# ---------------------------------------------------------------- subprocess: no traceback on stderr
def test_subprocess_damaged_inputs_print_one_line(static_sequence, tmp_path):
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    cases = []
    for name in ("pose_times_nan",):
        seq = D.copy_sequence(static_sequence, tmp_path / name / "seq")
        D.SEMANTIC[name](seq, np.random.default_rng(0))
        cases.append(["view", str(seq), "--out", str(tmp_path / name / "v.png"), "--quiet"])
    cases.append(["generate", "--duration", "nan", "--out", str(tmp_path / "g")])
    for argv in cases:
        r = subprocess.run([sys.executable, "-m", "evlc_sim", *argv], capture_output=True, text=True, env=env,
                           timeout=300)
        lines = r.stderr.strip().splitlines()
        if r.returncode == 0:
            assert "Traceback" not in r.stderr, argv
            continue
        assert r.returncode in (1, 2) and len(lines) == 1 and lines[0].startswith("evlc-sim: error:"), (argv, r.stderr)
