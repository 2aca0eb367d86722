"""Damage for the fuzz harness: mutations of every file of a small sequence, and the outcome of a CLI run.

A *mutation* is a function ``(folder, rng) -> None`` that damages a copy of a sequence folder in place. The
named families (:data:`SEMANTIC`) are the cases of issue 19; :func:`byte_mutations` adds random truncations
and flipped bytes of any file; :func:`swap_mutations` directories, symlink loops and dangling links in place
of files. :func:`run` runs ``evlc_sim.cli.main`` in-process and classifies what happened.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import yaml

from evlc_sim.cli import main

Mutation = Callable[[Path, np.random.Generator], None]

#: Every file a reader of a sequence folder opens (the ``gt/`` files are not read by any command).
FILES = ("prophesee0/events.hdf5", "gt_pose.npz", "references/leds.json", "calibration.yaml", "sequence.yaml",
         "annotation.yaml", "basler0/timestamps.txt", "basler0/frames.mp4")


@dataclass
class Outcome:
    """What one CLI run did: ``kind`` is "error" (one EvlcError line, exit 1), "ok" (exit 0), or "bad"
    (a traceback, several lines on stderr, or another exit status), with the captured streams."""

    kind: str
    rc: int | None
    out: str
    err: str

    def __str__(self) -> str:
        return f"{self.kind} (exit {self.rc}): {self.err.strip()[-1500:]}"


def run(argv: list[str]) -> Outcome:
    """Run the CLI in-process and classify the outcome."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse
            rc = exc.code if isinstance(exc.code, int) else 2
        except BaseException:  # noqa: BLE001 - a traceback is what the harness looks for
            return Outcome("bad", None, out.getvalue(), err.getvalue() + traceback.format_exc())
    e = err.getvalue()
    lines = [ln for ln in e.splitlines() if ln.strip() and not ln.startswith("\r")]
    if rc == 0:
        return Outcome("ok", 0, out.getvalue(), e)
    if rc in (1, 2) and len(lines) >= 1 and lines[-1].startswith("evlc-sim: error:") and "Traceback" not in e:
        if rc == 1 and len(lines) == 1:
            return Outcome("error", rc, out.getvalue(), e)
        if rc == 2:  # argparse: usage line + error line
            return Outcome("error", rc, out.getvalue(), e)
    return Outcome("bad", rc, out.getvalue(), e)


def copy_sequence(src: Path, dst: Path) -> Path:
    """A copy of ``src`` without the derived index files, real files only."""
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*.evlc-index.npz", ".tmp-*"))
    return dst


# ---------------------------------------------------------------- helpers
def _npz_rewrite(path: Path, **changes) -> None:
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update(changes)
    for k in [k for k, v in changes.items() if v is None]:
        del arrays[k]
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _poses(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    with np.load(folder / "gt_pose.npz") as z:
        return z["t_us"].copy(), z["T_world_body"].copy()


def _yaml_edit(path: Path, fn) -> None:
    data = yaml.safe_load(path.read_text())
    fn(data)
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def _h5_edit(folder: Path, fn) -> None:
    with h5py.File(folder / "prophesee0/events.hdf5", "a") as f:
        fn(f)


def _h5_replace(f: h5py.File, name: str, data: np.ndarray) -> None:
    old = f[name]
    kw = {"chunks": True, "maxshape": (None,), "compression": "gzip", "shuffle": True} \
        if old.ndim == 1 and np.ndim(data) == 1 and len(data) else {}
    del f[name]
    f.create_dataset(name, data=data, **kw)


def _pose_edit(fn) -> Mutation:
    def m(folder: Path, rng: np.random.Generator) -> None:
        t, T = _poses(folder)
        t, T = fn(t.copy(), T.copy(), rng)
        _npz_rewrite(folder / "gt_pose.npz", t_us=t, T_world_body=T)
    return m


def _calib_edit(cam: str, key: str, value) -> Mutation:
    def m(folder: Path, rng: np.random.Generator) -> None:
        _yaml_edit(folder / "calibration.yaml", lambda d: d[cam].__setitem__(key, value))
    return m


def _leds_edit(fn) -> Mutation:
    def m(folder: Path, rng: np.random.Generator) -> None:
        p = folder / "references/leds.json"
        data = json.loads(p.read_text())
        fn(data["LED"])
        p.write_text(json.dumps(data).replace("NaN", "NaN"))
    return m


def _events_edit(fn) -> Mutation:
    def m(folder: Path, rng: np.random.Generator) -> None:
        def edit(f):
            fn(f, rng)
        _h5_edit(folder, edit)
    return m


def _set_field(field: str, fn) -> Callable:
    def edit(f: h5py.File, rng) -> None:
        d = f[f"raw_events/{field}"]
        v = d[()]
        d[...] = fn(v.copy(), rng)
    return edit


def _text(path: str, content: bytes | str) -> Mutation:
    def m(folder: Path, rng: np.random.Generator) -> None:
        p = folder / path
        p.write_bytes(content if isinstance(content, bytes) else content.encode())
    return m


def _bad_ms_to_idx(f: h5py.File, rng) -> None:
    ms = f["ms_to_idx"][()].astype(np.int64)
    wrong = np.minimum(np.maximum.accumulate(ms + (np.arange(len(ms)) * 37) % 5000), ms[-1]).astype(np.uint64)
    _h5_replace(f, "ms_to_idx", wrong)


def _backwards(n: int, shift: int) -> Callable:
    def fn(t: np.ndarray, rng) -> np.ndarray:
        idx = np.sort(rng.choice(np.arange(1000, len(t) - 1000), n, replace=False))
        t[idx] = np.maximum(t[idx] - shift, 0)
        return t
    return fn


def _ann_edit(fn) -> Mutation:
    def m(folder: Path, rng: np.random.Generator) -> None:
        p = folder / "annotation.yaml"
        p.write_text(fn(p.read_text()))
    return m


#: The families of issue 19 (and neighbours), by name.
SEMANTIC: dict[str, Mutation] = {
    # pose file
    "pose_nan": _pose_edit(lambda t, T, r: (t, np.where(np.arange(len(T))[:, None, None] == 3, np.nan, T))),
    "pose_inf": _pose_edit(lambda t, T, r: (t, np.where(np.arange(len(T))[:, None, None] == 5, np.inf, T))),
    "pose_all_nan": _pose_edit(lambda t, T, r: (t, np.full_like(T, np.nan))),
    "pose_zero": _pose_edit(lambda t, T, r: (t, np.zeros_like(T))),
    "pose_one_zero": _pose_edit(lambda t, T, r: (t, np.where(np.arange(len(T))[:, None, None] == 2, 0.0, T))),
    "pose_times_equal": _pose_edit(lambda t, T, r: (np.where(np.arange(len(t)) == 4, t[3], t), T)),
    "pose_times_reversed": _pose_edit(lambda t, T, r: (t[::-1].copy(), T)),
    "pose_times_nan": _pose_edit(lambda t, T, r: (np.where(np.arange(len(t)) == 2, np.nan, t.astype(float)), T)),
    "pose_times_float": _pose_edit(lambda t, T, r: (t.astype(np.float64), T)),
    "pose_times_negative": _pose_edit(lambda t, T, r: (t - 10**9, T)),
    "pose_wrong_shape": _pose_edit(lambda t, T, r: (t, T[:, :3, :])),
    "pose_length_mismatch": _pose_edit(lambda t, T, r: (t[:-3], T)),
    "pose_strings": _pose_edit(lambda t, T, r: (t.astype(str), T)),
    "pose_not_rigid": _pose_edit(lambda t, T, r: (t, T * np.array([1, 1, 1, 1.0])[None, :, None] * 3.0)),
    "pose_empty": _pose_edit(lambda t, T, r: (t[:0], T[:0])),
    # LED map
    "leds_nan": _leds_edit(lambda d: d.__setitem__(next(iter(d)), [float("nan"), 0.0, 1.0])),
    "leds_inf": _leds_edit(lambda d: d.__setitem__(next(iter(d)), [float("inf"), 0.0, 1.0])),
    "leds_string": _leds_edit(lambda d: d.__setitem__(next(iter(d)), ["a", "b", "c"])),
    "leds_bad_id": _leds_edit(lambda d: d.__setitem__("LED7", [0.0, 0.0, 1.0])),
    "leds_negative_id": _leds_edit(lambda d: d.__setitem__("-4", [0.0, 0.0, 1.0])),
    "leds_empty": _leds_edit(lambda d: d.clear()),
    "leds_not_dict": _text("references/leds.json", '{"LED": [1, 2, 3]}'),
    "leds_list": _text("references/leds.json", "[1, 2, 3]"),
    "leds_duplicate_id": _text("references/leds.json", '{"LED": {"1": [0, 0, 1], "01": [0, 0, 2]}}'),
    # calibration
    "calib_width_640": _calib_edit("event", "width", 640),
    "calib_width_0": _calib_edit("event", "width", 0),
    "calib_width_huge": _calib_edit("event", "width", 10**9),
    "calib_fx_negative": _calib_edit("event", "fx", -100.0),
    "calib_fx_zero": _calib_edit("event", "fx", 0.0),
    "calib_fx_nan": _calib_edit("event", "fx", float("nan")),
    "calib_cx_inf": _calib_edit("event", "cx", float("inf")),
    "calib_dist_nan": _calib_edit("event", "dist", [float("nan"), 0, 0, 0, 0]),
    "calib_dist_short": _calib_edit("event", "dist", [0.1, 0.0]),
    "calib_T_singular": _calib_edit("event", "T_body_cam", [[0.0] * 4] * 4),
    "calib_T_not_rigid": _calib_edit("event", "T_body_cam", [[2.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
    "calib_T_nan": _calib_edit("event", "T_body_cam", [[float("nan")] * 4] * 4),
    "calib_frame_T_singular": _calib_edit("frame", "T_body_cam", [[0.0] * 4] * 4),
    "calib_string_width": _calib_edit("event", "width", "wide"),
    "calib_list": _text("calibration.yaml", "- 1\n- 2\n"),
    # sequence.yaml
    "meta_config_list": lambda f, r: _yaml_edit(f / "sequence.yaml", lambda d: d.__setitem__("config", [1, 2])),
    "meta_num_bits_string": lambda f, r: _yaml_edit(
        f / "sequence.yaml", lambda d: d["config"]["protocol"].__setitem__("num_bits", "eight")),
    "meta_num_bits_zero": lambda f, r: _yaml_edit(
        f / "sequence.yaml", lambda d: d["config"]["protocol"].__setitem__("num_bits", 0)),
    "meta_base_period_nan": lambda f, r: _yaml_edit(
        f / "sequence.yaml", lambda d: d["config"]["protocol"].__setitem__("base_period_us", float("nan"))),
    "meta_protocol_list": lambda f, r: _yaml_edit(
        f / "sequence.yaml", lambda d: d["config"].__setitem__("protocol", [1])),
    "meta_lux_string": lambda f, r: _yaml_edit(f / "sequence.yaml", lambda d: d["config"].__setitem__("lux", "dark")),
    "meta_trajectory_garbage": lambda f, r: _yaml_edit(
        f / "sequence.yaml", lambda d: d["config"].__setitem__("trajectory", {"kind": "dynamic", "room_m": "x"})),
    "meta_scalar": _text("sequence.yaml", "42\n"),
    "meta_empty": _text("sequence.yaml", ""),
    # frame times
    "times_binary": _text("basler0/timestamps.txt", bytes(range(256)) * 4),
    "times_empty": _text("basler0/timestamps.txt", ""),
    "times_backwards": lambda f, r: (f / "basler0/timestamps.txt").write_text(
        "".join(f"{v}\n" for v in (f / "basler0/timestamps.txt").read_text().split()[::-1])),
    "times_negative": _text("basler0/timestamps.txt", "-5\n-3\n"),
    "times_float": _text("basler0/timestamps.txt", "1.5\n2.5\n"),
    "times_huge": _text("basler0/timestamps.txt", "99999999999999999999999\n"),
    # frame video
    "video_empty": _text("basler0/frames.mp4", b""),
    "video_garbage": _text("basler0/frames.mp4", b"\x00garbage" * 1000),
    # annotations
    "ann_unknown_led": _ann_edit(lambda s: re.sub(r'label="LED-(\d+)"', 'label="LED-999"', s, count=1)),
    "ann_nan_box": _ann_edit(lambda s: re.sub(r'xtl="[^"]*"', 'xtl="nan"', s, count=3)),
    "ann_inverted_box": _ann_edit(lambda s: re.sub(r'xbr="[^"]*"', 'xbr="-5"', s, count=3)),
    "ann_negative_frame": _ann_edit(lambda s: re.sub(r'frame="\d+"', 'frame="-7"', s, count=2)),
    "ann_not_xml": _text("annotation.yaml", "frames: [1, 2]\n"),
    "ann_bad_label": _ann_edit(lambda s: re.sub(r'label="LED-(\d+)"', 'label="car"', s, count=1)),
    # events (native evlc-sim file)
    "ev_x_65535": _events_edit(_set_field("x", lambda v, r: np.where(np.arange(len(v)) == 777, 65535, v))),
    "ev_x_1500": _events_edit(_set_field("x", lambda v, r: np.where(np.arange(len(v)) % 97 == 0, 1500, v))),
    "ev_y_720": _events_edit(_set_field("y", lambda v, r: np.where(np.arange(len(v)) == 123, 720, v))),
    "ev_p_7": _events_edit(_set_field("p", lambda v, r: np.where(np.arange(len(v)) == 55, 7, v))),
    "ev_backwards_5000": _events_edit(_set_field("t", _backwards(5000, 3000))),
    "ev_reversed": _events_edit(_set_field("t", lambda v, r: v[::-1].copy())),
    "ev_shuffled": _events_edit(_set_field("t", lambda v, r: r.permutation(v))),
    "ev_negative_t": _events_edit(_set_field("t", lambda v, r: v - 10**6)),
    "ev_bad_ms_to_idx": _events_edit(_bad_ms_to_idx),
    "ev_ms_to_idx_short": _events_edit(lambda f, r: _h5_replace(f, "ms_to_idx", f["ms_to_idx"][()][:10])),
    "ev_ms_to_idx_float": _events_edit(lambda f, r: _h5_replace(f, "ms_to_idx", f["ms_to_idx"][()].astype(float))),
    "ev_t_max_negative": _events_edit(lambda f, r: f.attrs.__setitem__("t_max_us", -5_000_000)),
    "ev_t_max_huge": _events_edit(lambda f, r: f.attrs.__setitem__("t_max_us", 2**62)),
    "ev_t_max_string": _events_edit(lambda f, r: f.attrs.__setitem__("t_max_us", "soon")),
    "ev_n_backwards_negative": _events_edit(lambda f, r: f.attrs.__setitem__("n_backwards", -3)),
    "ev_width_attr_640": _events_edit(lambda f, r: f.attrs.__setitem__("width", 640)),
    "ev_trigger_nan": _events_edit(lambda f, r: _h5_replace(f, "trigger/t", np.full(len(f["trigger/t"]), np.nan))),
    "ev_trigger_reversed": _events_edit(lambda f, r: _h5_replace(f, "trigger/t", f["trigger/t"][()][::-1].copy())),
    "ev_trigger_type_2d": _events_edit(lambda f, r: _h5_replace(f, "trigger/type", np.zeros((3, 3), np.uint8))),
    "ev_trigger_group": _events_edit(lambda f, r: (f.__delitem__("trigger/t"), f.create_group("trigger/t"))),
    "ev_t_float_nan": _events_edit(lambda f, r: _h5_replace(
        f, "raw_events/t", np.where(np.arange(f["raw_events/t"].shape[0]) == 9, np.nan, f["raw_events/t"][()] * 1.0))),
    "ev_x_int8": _events_edit(lambda f, r: _h5_replace(f, "raw_events/x", f["raw_events/x"][()].astype(np.int8))),
    "ev_p_float": _events_edit(lambda f, r: _h5_replace(f, "raw_events/p", f["raw_events/p"][()] * 0.5)),
    "ev_missing_t": _events_edit(lambda f, r: f.__delitem__("raw_events/t")),
    "ev_short_p": _events_edit(lambda f, r: _h5_replace(f, "raw_events/p", f["raw_events/p"][()][:-7])),
}


def byte_mutations(n: int, seed: int) -> dict[str, Mutation]:
    """``n`` random truncations and byte flips, spread over :data:`FILES`."""
    rng = np.random.default_rng(seed)
    out: dict[str, Mutation] = {}
    for k in range(n):
        rel = FILES[k % len(FILES)]
        kind = ("truncate", "flip", "zero_block")[int(rng.integers(0, 3))]
        frac, n_flip, s = float(rng.random()), int(rng.integers(1, 24)), int(rng.integers(0, 2**31))

        def m(folder: Path, r: np.random.Generator, rel=rel, kind=kind, frac=frac, n_flip=n_flip, s=s) -> None:
            p = folder / rel
            buf = bytearray(p.read_bytes())
            g = np.random.default_rng(s)
            if kind == "truncate":
                buf = buf[: int(frac * len(buf))]
            elif kind == "flip":
                for pos in g.integers(0, max(len(buf), 1), n_flip):
                    buf[int(pos)] ^= int(g.integers(1, 256))
            else:
                a = int(frac * len(buf))
                buf[a:a + 64 * n_flip] = bytes(len(buf[a:a + 64 * n_flip]))
            p.write_bytes(bytes(buf))
        out[f"{kind}:{rel}:{k}"] = m
    return out


def swap_mutations() -> dict[str, Mutation]:
    """Each file replaced by a directory, a symlink loop, a dangling symlink, or removed."""
    out: dict[str, Mutation] = {}
    for rel in FILES:
        def as_dir(folder: Path, r, rel=rel) -> None:
            p = folder / rel
            p.unlink()
            p.mkdir()
            (p / "inner").write_text("x")

        def loop(folder: Path, r, rel=rel) -> None:
            p = folder / rel
            p.unlink()
            os.symlink(p.name, p)

        def dangling(folder: Path, r, rel=rel) -> None:
            p = folder / rel
            p.unlink()
            os.symlink("/nonexistent/evlc", p)

        def removed(folder: Path, r, rel=rel) -> None:
            (folder / rel).unlink()

        def unreadable(folder: Path, r, rel=rel) -> None:
            (folder / rel).chmod(0)
        for name, fn in (("dir", as_dir), ("loop", loop), ("dangling", dangling), ("removed", removed)):
            out[f"{name}:{rel}"] = fn
    return out
