"""Stress sweeps: any decoders scored on bit-level ground truth over a grid or a random design of conditions.

A sweep (:class:`SweepConfig`, from YAML) names a base condition (scenario, sensitivity and any config keys)
and axes over config keys. :func:`plan_points` turns it into points (:class:`PointConfig`), each a
complete, picklable description of one condition with its decoders; :func:`run_point` is a pure
function of a point, its seed and an output folder: it generates the sequence (through the real generator
and writer), runs every decoder on the same events, scores each with :mod:`evlc_sim.pipeline.scoring` and
writes ``points/<name>.json`` atomically. :func:`run_sweep` is the sequential loop over
:func:`run_point` (a finished point is skipped on a rerun; a failing point is reported and skipped), and
:func:`summarize` writes the tables and plots. A distributed runner calls :func:`plan_points`,
:func:`point_seed` and :func:`run_point` itself, then :func:`summarize`.

Axis keys: any dotted key of :class:`~evlc_sim.synth.config.SequenceConfig` (``static.distance_m``,
``lux``, ``sensor.biases.bias_diff_on``, ``transmitters.jitter_us``, ``readout.bandwidth_mev_s``,
``protocol.num_bits``, ...), ``sensitivity`` (a preset name), and ``motion.<field>`` for a field of
:class:`~evlc_sim.scene.trajectory.TrajectoryConfig` when ``motion.kind`` moves the camera in front of the
analytic wall. An axis ``mode`` of ``add`` or ``scale`` applies the value to the base value (bias offsets,
speed factors on tuples). See ``docs/stress.md``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import shutil
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .config import from_dict, load_yaml, to_dict, write_yaml
from .errors import EvlcError
from .io.atomic import atomic_write_text
from .pipeline.decoders import split_spec
from .pipeline.scoring import ScoringConfig

#: Metrics of the tables and plots: (summary key, label, lower is better).
METRICS: tuple[tuple[str, str, bool], ...] = (
    ("detection_rate", "detection rate (paper)", False),
    ("word_rate", "words decoded / in view", False),
    ("id_error_rate", "ID error rate", True),
    ("false_per_s", "false detections / s", True),
    ("ber", "bit error rate", True),
    ("latency_us.median", "latency from word end (us, median)", True),
    ("pixels_per_word", "pixels per decoded word", False),
    ("error_m.median", "position error (m, median)", True),
)


@dataclass(frozen=True)
class AxisConfig:
    """One swept config key.

    Attributes:
        key: dotted config key (see the module docstring).
        values: the values (grid), or the choices of a random design.
        range: ``[lo, hi]`` instead of ``values``: ``n`` grid values, or uniform draws in a random design.
        n: grid values over ``range``.
        scale: "linear" or "log" spacing / sampling over ``range`` (also the plot's x scale).
        integer: round values from ``range`` to integers.
        mode: "set" the value, "add" it to the base value, or "scale" the base value by it (a tuple
            element-wise).
        label: axis label of the plots (default: the key).
    """

    key: str
    values: tuple[Any, ...] = ()
    range: tuple[float, float] | None = None
    n: int = 0
    scale: Literal["linear", "log"] = "linear"
    integer: bool = False
    mode: Literal["set", "add", "scale"] = "set"
    label: str = ""

    def __post_init__(self) -> None:
        if bool(self.values) == (self.range is not None):
            raise ValueError(f"axis {self.key}: give either values or range")
        if self.range is not None and self.scale == "log" and min(self.range) <= 0:
            raise ValueError(f"axis {self.key}: a log range needs positive bounds")

    def grid(self) -> list[Any]:
        if self.values:
            return list(self.values)
        if self.n < 1:
            raise EvlcError(f"sweep axis {self.key}: a grid over range needs n >= 1")
        lo, hi = self.range  # type: ignore[misc]
        v = np.geomspace(lo, hi, self.n) if self.scale == "log" else np.linspace(lo, hi, self.n)
        return [int(round(x)) if self.integer else float(x) for x in v]

    def draw(self, rng: np.random.Generator) -> Any:
        if self.values:
            return self.values[int(rng.integers(len(self.values)))]
        lo, hi = self.range  # type: ignore[misc]
        x = math.exp(rng.uniform(math.log(lo), math.log(hi))) if self.scale == "log" else rng.uniform(lo, hi)
        return int(round(x)) if self.integer else float(x)


@dataclass(frozen=True)
class MotionConfig:
    """Camera motion in front of the analytic wall.

    Attributes:
        kind: "none" (the tripod), or a hand-held trajectory: "rotation", "translation-xyz", "translation-z".
        trajectory: fields of :class:`~evlc_sim.scene.trajectory.TrajectoryConfig` to override.
    """

    kind: Literal["none", "rotation", "translation-xyz", "translation-z"] = "none"
    trajectory: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SweepConfig:
    """A stress sweep.

    Attributes:
        name: the sweep's name (titles of tables and plots).
        seed: sweep seed; each point's seed is derived from it and the point's name (:func:`point_seed`).
        seed_mode: "point" (a seed per point name) or "repeat" (a seed per repeat only: every point of a
            repeat shares its random draws, common random numbers along the axes).
        scenario: the base scenario preset.
        sensitivity: the base sensitivity preset.
        base: config values layered over the presets (nested mappings or dotted keys), e.g.
            ``{duration_s: 0.3, scene: {backend: analytic}}``.
        axes: the swept keys.
        design: "grid" (every combination) or "random" (``samples`` seeded draws).
        samples: points of a random design.
        repeats: each point again with another seed.
        motion: camera motion in front of the analytic wall.
        scoring: scoring parameters.
        fail_metric: summary metric that defines failure (default: the paper's detection rate).
        fail_threshold: a point fails when ``fail_metric`` is below this.
        keep_sequences: keep every point's sequence folder (``sequences/<name>``).
    """

    name: str = "sweep"
    seed: int = 0
    seed_mode: Literal["point", "repeat"] = "point"
    scenario: str = "static"
    sensitivity: str = "medium"
    base: dict[str, Any] = field(default_factory=dict)
    axes: tuple[AxisConfig, ...] = ()
    design: Literal["grid", "random"] = "grid"
    samples: int = 20
    repeats: int = 1
    motion: MotionConfig = field(default_factory=MotionConfig)
    scoring: ScoringConfig = field(default_factory=ScoringConfig)
    fail_metric: str = "detection_rate"
    fail_threshold: float = 0.5
    keep_sequences: bool = False

    def __post_init__(self) -> None:
        if not self.axes:
            raise ValueError("a sweep needs at least one axis")
        if self.repeats < 1 or self.samples < 1:
            raise ValueError("repeats and samples must be >= 1")
        if len({a.key for a in self.axes}) != len(self.axes):
            raise ValueError("each axis key may appear once")
        if self.fail_metric not in [m[0] for m in METRICS]:
            raise ValueError(f"fail_metric must be one of {', '.join(m[0] for m in METRICS)}")


@dataclass(frozen=True)
class PointConfig:
    """One point of a sweep: everything :func:`run_point` needs (plain, picklable values).

    Attributes:
        name: unique name (file names of its outputs; the seed is derived from it).
        values: ``(axis key, value)`` of the swept axes.
        repeat: repeat index.
        scenario, sensitivity: presets.
        overrides: ``key=value`` config overrides (JSON values), applied in order.
        motion_kind: "none" or the trajectory kind.
        motion: ``(field, value)`` trajectory overrides.
        decoders: decoder specs (:func:`~evlc_sim.pipeline.decoders.load_decoder`).
        scoring: scoring parameters.
        keep_sequence: keep the generated sequence folder.
    """

    name: str
    values: tuple[tuple[str, Any], ...]
    repeat: int
    scenario: str
    sensitivity: str
    overrides: tuple[str, ...]
    motion_kind: str
    motion: tuple[tuple[str, Any], ...]
    decoders: tuple[str, ...]
    scoring: ScoringConfig
    keep_sequence: bool = False


def load_sweep(path: str | Path) -> SweepConfig:
    """Read a sweep YAML file (a path, or the name of a shipped sweep in ``configs/stress/``).

    Raises:
        EvlcError: for a missing file, an unknown key or a bad value.
    """
    p = Path(path)
    if not p.is_file():
        from .config import configs_dir

        shipped = configs_dir() / "stress" / f"{p.stem}.yaml"
        if p.suffix == "" and shipped.is_file():
            p = shipped
        else:
            have = sorted(q.stem for q in (configs_dir() / "stress").glob("*.yaml"))
            raise EvlcError(f"no sweep file {path}; give a YAML path or a shipped sweep ({', '.join(have)})")
    return from_dict(SweepConfig, load_yaml(p))


def point_seed(sweep_seed: int, name: str) -> int:
    """A 32-bit seed derived from the sweep seed and a point's name (stable across runs and machines)."""
    h = hashlib.sha256(f"{int(sweep_seed)}/{name}".encode()).digest()
    return int.from_bytes(h[:4], "little")


def _fmt(v: Any) -> str:
    if isinstance(v, (list, tuple)):
        return "x".join(_fmt(x) for x in v)
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._=,+-]", "_", name)


def _flatten(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and key not in ("motion.trajectory",):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _plain(v: Any) -> Any:
    return [_plain(x) for x in v] if isinstance(v, (list, tuple)) else v


def _apply(mode: str, base: Any, v: Any) -> Any:
    if mode == "set":
        return v
    op = (lambda a: a + v) if mode == "add" else (lambda a: a * v)
    if isinstance(base, (list, tuple)):
        return [op(a) for a in base]
    if isinstance(base, bool) or not isinstance(base, (int, float)):
        raise EvlcError(f"sweep: cannot {mode} {v!r} to the non-numeric base value {base!r}")
    out = op(base)
    return int(round(out)) if isinstance(base, int) and float(out).is_integer() else out


def _get(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not hasattr(obj, part):
            raise EvlcError(f"sweep: config key {dotted!r} does not exist (no {part!r})")
        obj = getattr(obj, part)
    return to_dict(obj) if hasattr(obj, "__dataclass_fields__") else obj


def plan_points(sweep: SweepConfig, decoders: list[str] | tuple[str, ...]) -> list[PointConfig]:
    """Every point of the sweep, validated (each point's config resolves and its trajectory is valid).

    Raises:
        EvlcError: for an unknown config key, a bad value, or a duplicate point name.
    """
    from .scene.trajectory import TrajectoryConfig
    from .synth.config import resolve_config

    if not decoders:
        raise EvlcError("a sweep needs at least one decoder (--decoder NAME or module:factory)")
    base_flat = _flatten(dict(sweep.base))
    base_over = [f"{k}={json.dumps(_plain(v))}" for k, v in base_flat.items()]
    base_cfg = resolve_config(sweep.scenario, sweep.sensitivity, overrides=base_over)
    base_traj = dict(sweep.motion.trajectory)
    for a in sweep.axes:
        if a.key.startswith("motion."):
            if sweep.motion.kind == "none":
                raise EvlcError(f"sweep axis {a.key}: set motion.kind (rotation, translation-xyz, translation-z)")
            f = a.key.split(".", 1)[1]
            if f not in TrajectoryConfig.__dataclass_fields__:
                raise EvlcError(f"sweep axis {a.key}: TrajectoryConfig has no field {f!r}")
    if sweep.design == "grid":
        combos = list(itertools.product(*(a.grid() for a in sweep.axes)))
        names = [",".join(f"{a.key}={_fmt(v)}" for a, v in zip(sweep.axes, c)) for c in combos]
    else:
        rng = np.random.default_rng(sweep.seed)
        combos = [tuple(a.draw(rng) for a in sweep.axes) for _ in range(sweep.samples)]
        names = [f"s{i:04d}" for i in range(len(combos))]
    points = []
    seen: set[str] = set()
    for combo, nm in zip(combos, names):
        for r in range(sweep.repeats):
            name = _safe(nm + (f",r{r}" if sweep.repeats > 1 else ""))
            if name in seen:
                raise EvlcError(f"sweep: two points are both named {name}; make the axis values distinct")
            seen.add(name)
            sens = sweep.sensitivity
            over = list(base_over)
            traj = dict(base_traj)
            for a, v in zip(sweep.axes, combo):
                if a.key == "sensitivity":
                    sens = str(v)
                elif a.key.startswith("motion."):
                    f = a.key.split(".", 1)[1]
                    base_v = traj.get(f, getattr(TrajectoryConfig(), f))
                    traj[f] = _apply(a.mode, base_v, v)
                else:
                    val = _apply(a.mode, _get(base_cfg, a.key) if a.mode != "set" else None, v)
                    over.append(f"{a.key}={json.dumps(_plain(val))}")
            p = PointConfig(name, tuple((a.key, _plain(v)) for a, v in zip(sweep.axes, combo)), r, sweep.scenario,
                            sens, tuple(over), sweep.motion.kind, tuple(sorted((k, _plain(v)) for k, v in traj.items())),
                            tuple(decoders), sweep.scoring, sweep.keep_sequences)
            cfg = point_sequence_config(p, 0)  # validates the keys and values now, not mid-sweep
            if p.motion_kind != "none":
                from_dict(TrajectoryConfig, {"kind": p.motion_kind, **dict(p.motion)})
                if cfg.scene.backend != "analytic":
                    raise EvlcError("sweep: camera motion runs on the analytic wall; set base: "
                                    "{scene: {backend: analytic}}")
            points.append(p)
    return points


def point_sequence_config(point: PointConfig, seed: int):
    """The resolved :class:`~evlc_sim.synth.config.SequenceConfig` of a point with ``seed``."""
    from .synth.config import resolve_config

    return resolve_config(point.scenario, point.sensitivity, seed=seed, overrides=list(point.overrides))


def sweep_point_seed(sweep: SweepConfig, point: PointConfig) -> int:
    """The seed of ``point`` under the sweep's ``seed_mode``."""
    return point_seed(sweep.seed, point.name if sweep.seed_mode == "point" else f"repeat-{point.repeat}")


def run_point(point: PointConfig, seed: int, out_dir: str | Path) -> dict[str, Any]:
    """Generate, decode and score one point; write ``out_dir/points/<name>.json`` atomically.

    Pure in its arguments: the same point, seed and decoders give the same scores (wall times aside).
    Every decoder decodes the same sequence. A decoder that raises is recorded with its error; an error of
    the generation propagates (the caller reports and skips the point).

    Returns:
        The point record: ``name``, ``seed``, ``values``, ``sequence`` (events, rate, boxes), ``decoders``
        (label -> scores) and ``wall_s``.
    """
    from .io.writer import write_sequence
    from .pipeline.decoders import load_decoder
    from .pipeline.scoring import score_decoders
    from .scene.trajectory import TrajectoryConfig
    from .synth.moving import wall_trajectory

    out_dir = Path(out_dir)
    w0 = time.perf_counter()
    cfg = point_sequence_config(point, seed)
    traj = None
    if point.motion_kind != "none":
        tc = from_dict(TrajectoryConfig, {"kind": point.motion_kind, **dict(point.motion)})
        over = {k: getattr(tc, k) for k, _ in point.motion}
        traj = wall_trajectory(point.motion_kind, cfg, over)
    seq_dir = out_dir / "sequences" / point.name
    seq_dir.parent.mkdir(parents=True, exist_ok=True)
    gen = write_sequence(cfg, seq_dir, overwrite=True, trajectory=traj)
    decs = []
    errors: dict[str, str] = {}
    for spec in point.decoders:
        label = split_spec(spec)[0]
        try:
            decs.append(load_decoder(spec))
        except EvlcError as exc:
            errors[label] = str(exc)
    scores = score_decoders(seq_dir, decs, point.scoring)
    scores.update({k: {"error": v} for k, v in errors.items()})
    if not point.keep_sequence:
        shutil.rmtree(seq_dir, ignore_errors=True)
    rec = {
        "name": point.name, "seed": int(seed), "repeat": point.repeat,
        "values": {k: v for k, v in point.values},
        "decoder_specs": list(point.decoders),
        "sequence": {"events": gen["events"], "event_rate_mev_s": gen["event_rate_mev_s"],
                     "annotation_boxes": gen["annotation_boxes"], "duration_s": cfg.duration_s,
                     "readout": gen["readout"]},
        "decoders": {split_spec(s)[0]: scores.get(split_spec(s)[0], {"error": "not run"}) for s in point.decoders},
        "wall_s": round(time.perf_counter() - w0, 3),
    }
    (out_dir / "points").mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / "points" / f"{point.name}.json", json.dumps(rec, indent=1) + "\n")
    return rec


def _finished(out_dir: Path, point: PointConfig, seed: int) -> dict[str, Any] | None:
    p = out_dir / "points" / f"{point.name}.json"
    if not p.is_file():
        return None
    try:
        rec = json.loads(p.read_text())
    except ValueError:
        return None
    if rec.get("seed") != seed or rec.get("decoder_specs") != list(point.decoders):
        return None
    return rec


def run_sweep(sweep: SweepConfig, decoders: list[str], out_dir: str | Path, *, progress: bool = True,
              ) -> dict[str, Any]:
    """Run every point of ``sweep`` in turn, then :func:`summarize`.

    A point whose JSON exists (same seed and decoders) is not run again; a point that raises is reported
    on stderr, recorded in ``failed/<name>.json`` and skipped (a rerun tries it again).

    Returns:
        The summary (also written as ``summary.json``).
    """
    from .progress import RunProgress

    out_dir = Path(out_dir)
    points = plan_points(sweep, decoders)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_yaml(out_dir / "sweep.yaml", {"sweep": to_dict(sweep), "decoders": list(decoders)})
    bar = RunProgress([1.0] * len(points), enabled=progress)
    records: list[dict[str, Any]] = []
    failed: list[dict[str, Any]] = []
    for p in points:
        seed = sweep_point_seed(sweep, p)
        rec = _finished(out_dir, p, seed)
        if rec is not None:
            bar.unit_done(1.0, rec["sequence"]["events"], skipped=True)
        else:
            try:
                rec = run_point(p, seed, out_dir)
                (out_dir / "failed" / f"{p.name}.json").unlink(missing_ok=True)
            except Exception as exc:  # noqa: BLE001 (one point's failure must not lose the sweep)
                msg = f"{type(exc).__name__}: {exc}"
                line = f"evlc-sim stress: point {p.name} failed ({msg}); skipped"
                bar.note(line) if progress else print(line, file=sys.stderr)
                (out_dir / "failed").mkdir(exist_ok=True)
                fail = {"name": p.name, "seed": seed, "error": msg, "traceback": traceback.format_exc()}
                atomic_write_text(out_dir / "failed" / f"{p.name}.json", json.dumps(fail, indent=1) + "\n")
                failed.append(fail)
                bar.unit_done(1.0, 0, failed=True)
                continue
            bar.unit_done(1.0, rec["sequence"]["events"])
        records.append(rec)
    bar.close()
    if progress:
        sys.stderr.write("\n")
    return summarize(sweep, [split_spec(d)[0] for d in decoders], records, failed, out_dir)


def metric_value(summary: dict[str, Any] | None, key: str) -> float | None:
    """A (possibly dotted, e.g. ``latency_us.median``) metric of a decoder's summary, or None."""
    v: Any = summary
    for part in key.split("."):
        if not isinstance(v, dict):
            return None
        v = v.get(part)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _axis_sortable(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


def failure_point(xs: list[Any], ys: list[float | None], threshold: float) -> Any:
    """The first ``x`` (in axis order) where ``y`` falls below ``threshold`` after being at or above it.

    Returns:
        That x; ``"everywhere"`` when no point reaches the threshold; None when none falls below it.
    """
    passed = False
    for x, y in zip(xs, ys):
        if y is not None and y >= threshold:
            passed = True
        elif passed:
            return x
    return "everywhere" if not passed else None


def summarize(sweep: SweepConfig, labels: list[str], records: list[dict[str, Any]],
              failed: list[dict[str, Any]], out_dir: str | Path) -> dict[str, Any]:
    """Write ``summary.json``, ``summary.md`` and ``plots/*.png`` from the point records.

    Per axis, a metric is the mean over the points that share the axis value (the other axes and the
    repeats); the failure point of each decoder (:func:`failure_point` on ``fail_metric``) is in the
    tables and marked on the plots.
    """
    out_dir = Path(out_dir)
    rows = []
    for rec in records:
        for lab in labels:
            d = rec["decoders"].get(lab, {})
            row = {"point": rec["name"], "values": rec["values"], "decoder": lab,
                   "events": rec["sequence"]["events"], "error": d.get("error")}
            for key, _, _ in METRICS:
                row[key] = metric_value(d.get("summary"), key)
            rows.append(row)
    axes: dict[str, Any] = {}
    for a in sweep.axes:
        xs = sorted({json.dumps(r["values"][a.key]) for r in records}, key=lambda s: _axis_sortable(json.loads(s)))
        xs_v = [json.loads(s) for s in xs]
        if a.values and sweep.design == "grid":  # the axis order of the YAML
            order = [json.dumps(_plain(v)) for v in a.values]
            xs_v = [json.loads(s) for s in order if s in xs]
        per_dec: dict[str, Any] = {}
        for lab in labels:
            curves: dict[str, list[float | None]] = {}
            for key, _, _ in METRICS:
                ys = []
                for x in xs_v:
                    v = [r[key] for r in rows if r["decoder"] == lab and r["values"][a.key] == x and r[key] is not None]
                    ys.append(float(np.mean(v)) if v else None)
                curves[key] = ys
            fp = failure_point(xs_v, curves[sweep.fail_metric], sweep.fail_threshold)
            per_dec[lab] = {"curves": curves, "fails_at": fp}
        axes[a.key] = {"x": xs_v, "decoders": per_dec}
    summary = {"sweep": sweep.name, "points": len(records), "failed_points": [f["name"] for f in failed],
               "decoders": labels, "fail_metric": sweep.fail_metric, "fail_threshold": sweep.fail_threshold,
               "axes": axes, "rows": rows}
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=1) + "\n")
    atomic_write_text(out_dir / "summary.md", summary_markdown(summary, sweep))
    write_plots(summary, sweep, out_dir / "plots")
    return summary


def _cell(v: Any, key: str = "") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        if key.startswith("latency") or key == "pixels_per_word":
            return f"{v:.0f}" if key.startswith("latency") else f"{v:.1f}"
        return f"{v:.3g}"
    return str(v)


def failure_text(key: str, fails_at: Any) -> str:
    """``fails_at`` of :func:`failure_point` in words."""
    if fails_at is None:
        return "never below the threshold"
    if fails_at == "everywhere":
        return "below the threshold everywhere"
    return f"fails at {key} = {_fmt(fails_at)}"


def summary_markdown(summary: dict[str, Any], sweep: SweepConfig) -> str:
    """The summary as Markdown: failure points, then one row per axis value and decoder."""
    lines = [f"# Stress sweep `{summary['sweep']}`", ""]
    lines.append(f"{summary['points']} points, decoders: {', '.join(summary['decoders'])}; a decoder fails where "
                 f"`{summary['fail_metric']}` < {summary['fail_threshold']:g}.")
    if summary["failed_points"]:
        lines.append(f"Points that failed to run (see failed/): {', '.join(summary['failed_points'])}.")
    lines.append("")
    for key, ax in summary["axes"].items():
        lines.append(f"## {key}")
        lines.append("")
        for lab, d in ax["decoders"].items():
            lines.append(f"- `{lab}`: {failure_text(key, d['fails_at'])}")
        lines.append("")
        head = [key, "decoder"] + [lab for _, lab, _ in METRICS]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        for i, x in enumerate(ax["x"]):
            for lab, d in ax["decoders"].items():
                cells = [_fmt(x), f"`{lab}`"] + [_cell(d["curves"][k][i], k) for k, _, _ in METRICS]
                lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def _numeric_x(xs: list[Any]) -> tuple[list[float], list[str] | None]:
    if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs):
        return [float(x) for x in xs], None
    return list(range(len(xs))), [_fmt(x) for x in xs]  # type: ignore[list-item]


def write_plots(summary: dict[str, Any], sweep: SweepConfig, folder: Path) -> list[Path]:
    """One PNG per axis and metric (``<axis>__<metric>.png``) and one overview per axis (``<axis>.png``).

    A line per decoder; each decoder's failure point is a dashed vertical line in its colour.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    written = []
    axis_cfg = {a.key: a for a in sweep.axes}
    for key, ax in summary["axes"].items():
        a = axis_cfg[key]
        xs, ticks = _numeric_x(ax["x"])
        pos = [x for x in xs if x > 0]
        logx = ticks is None and (a.scale == "log" or (len(pos) == len(xs) and len(xs) > 2 and max(pos) / min(pos) > 100))

        def draw(axes, metric: str, label: str) -> None:
            n_dec = len(ax["decoders"])
            for i, (lab, d) in enumerate(ax["decoders"].items()):
                ys = [np.nan if v is None else v for v in d["curves"][metric]]
                color = f"C{i}"
                # later decoders drawn thinner on top, so that identical curves stay visible
                axes.plot(xs, ys, "os^Dv"[i % 5] + "-", color=color, label=lab, ms=3 + 2.5 * (n_dec - 1 - i),
                          lw=1 + 1.2 * (n_dec - 1 - i), alpha=0.85)
                fp = d["fails_at"]
                if fp is not None and fp != "everywhere":
                    xf = xs[ax["x"].index(fp)]
                    axes.axvline(xf, color=color, ls="--", lw=1)
            if metric == summary["fail_metric"]:
                axes.axhline(summary["fail_threshold"], color="0.5", ls=":", lw=1)
            vals = [v for d in ax["decoders"].values() for v in d["curves"][metric] if v is not None]
            if vals and min(vals) > 0 and max(vals) / min(vals) > 100:
                axes.set_yscale("log")
            if logx:
                axes.set_xscale("log")
            if ticks is not None:
                axes.set_xticks(xs, ticks, rotation=30, fontsize=7)
            axes.set_xlabel(a.label or key)
            axes.set_ylabel(label)
            axes.grid(alpha=0.3)

        for metric, label, _ in METRICS:
            fig, axes = plt.subplots(figsize=(5, 3.2), dpi=90)
            draw(axes, metric, label)
            axes.legend(fontsize=7)
            axes.set_title(f"{summary['sweep']}: {label}", fontsize=9)
            fig.tight_layout()
            p = folder / f"{_safe(key)}__{_safe(metric)}.png"
            _save(fig, p)
            plt.close(fig)
            written.append(p)
        fig, grid = plt.subplots(2, 4, figsize=(14, 6), dpi=72)
        for g, (metric, label, _) in zip(grid.ravel(), METRICS):
            draw(g, metric, label)
            g.set_title(label, fontsize=9)
            g.set_ylabel("")
        grid.ravel()[0].legend(fontsize=7)
        fig.suptitle(f"stress sweep {summary['sweep']} (dashed: where {summary['fail_metric']} falls below "
                     f"{summary['fail_threshold']:g})", fontsize=10)
        fig.tight_layout()
        p = folder / f"{_safe(key)}.png"
        _save(fig, p)
        plt.close(fig)
        written.append(p)
    return written


def _save(fig, path: Path) -> None:
    from .io.atomic import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
