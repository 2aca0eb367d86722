"""The ``evlc-sim`` command line: thin parsing over the library.

User errors (:class:`EvlcError`) print one line, ``evlc-sim: error: ...``, and exit with status 1;
argparse usage errors exit with 2; success is 0.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from . import __version__
from .errors import EvlcError
from .scene.scenario import SCENARIOS

SENSITIVITIES = ["low", "medium", "high"]
#: The shipped generation profiles (``configs/scene_events/``).
GENERATION_PROFILES = ["default", "accurate"]


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors on one line (``evlc-sim: error: ...``, exit 2), like user errors."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"evlc-sim: error: {self.prog}: {message} (see {self.prog} --help)\n")


def _number(lo: float | None = None, *, low_open: bool = False, hi: float | None = None):
    """An argparse type: a finite float, above ``lo`` (strictly with ``low_open``) and at most ``hi``."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(v) or (lo is not None and (v < lo or (low_open and v == lo))) \
                or (hi is not None and v > hi):
            rng = (f"{'>' if low_open else '>='} {lo:g}" if lo is not None else "finite") \
                + (f" and <= {hi:g}" if hi is not None else "")
            raise argparse.ArgumentTypeError(f"{text!r}: must be a finite number {rng}")
        return v
    return parse


def _add_generate_args(p: argparse.ArgumentParser, *, out_required: bool) -> None:
    p.add_argument("--scenario", choices=list(SCENARIOS), default=None, help="motion scenario (default: static)")
    p.add_argument("--sensitivity", choices=SENSITIVITIES, default=None,
                   help="bias preset of the paper's sensitivity table (default: medium)")
    p.add_argument("--lux", type=float, default=None,
                   help="scene illuminance in lux; the paper's levels are 10, 600, 1200, 30000 (default: 1200)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="length in seconds (default: 2)")
    p.add_argument("--seed", type=int, default=None, help="seed of every random draw (default: 0)")
    p.add_argument("--config", default=None, metavar="FILE", help="YAML config layered over the presets")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override one config value, e.g. --set sensor.latency_us=80 (repeatable)")
    p.add_argument("--out", required=out_required, default=None, metavar="DIR", help="output sequence folder")
    p.add_argument("--overwrite", action="store_true", help="replace an existing sequence folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_cost_args(p)


def _add_cost_args(p: argparse.ArgumentParser) -> None:
    """The generation-cost options (profile, frames) of every command that generates sequences."""
    p.add_argument("--profile", choices=GENERATION_PROFILES, default=None,
                   help="generation profile (scene_events.profile): default = cheapest within the measured "
                        "fidelity bound, accurate = full-resolution renders every 6 px (docs/results.md)")
    p.add_argument("--no-frames", action="store_true",
                   help="no frame camera (frame_camera.enabled=false): no basler0/frames.mp4, so no ArUco "
                        "frame baseline; events only, faster")


def _cost_overrides(args: argparse.Namespace) -> list[str]:
    """The ``--set`` strings of :func:`_add_cost_args`' options."""
    out = [f"scene_events.profile={args.profile}"] if args.profile else []
    return out + (["frame_camera.enabled=false"] if args.no_frames else [])


def _add_run_args(p: argparse.ArgumentParser) -> None:
    """Options of the Dask runner (evlc_sim.runner), shared by the commands that run many units."""
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="worker processes of the local cluster (default: one per core)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786 (see docs/scaleout.md)")
    p.add_argument("--retries", type=int, default=1, metavar="N",
                   help="attempts after the first for a unit that raises (default: 1)")
    p.add_argument("--force", action="store_true", help="redo completed units too")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--pin", action="store_true",
                   help="give each local worker its own cores (Linux); off by default: see docs/scaleout.md")


def _run_options(args: argparse.Namespace):
    from .runner import RunOptions

    return RunOptions(scheduler=args.scheduler, workers=args.workers, retries=args.retries, force=args.force,
                      progress=not args.quiet, pin=args.pin)


def _suite(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from .runner import summary_table
    from .synth.suite import load_suite, plan_suite, run_suite

    suite = load_suite(args.config)
    cost = _cost_overrides(args)
    if cost:
        suite = replace(suite, overrides=(*suite.overrides, *cost))
    if args.list:
        plan = plan_suite(suite, args.scale, args.cells)
        for s in plan:
            print(f"{s.name:<32} {s.config.duration_s:>9.3f} s  seed {s.config.seed}")
        print(f"{len(plan)} sequences, {sum(s.config.duration_s for s in plan):.1f} s in all")
        return 0
    if args.out is None:
        raise EvlcError("give --out DIR (the suite's folder), or --list to print the plan")
    results = run_suite(suite, args.out, args.scale, args.cells, _run_options(args))
    print(summary_table(results, (("duration_s", "dur s"), ("events", "events"))))
    failed = [r.name for r in results if r.status == "failed"]
    if failed:
        raise EvlcError(f"{len(failed)} of {len(results)} sequences failed ({', '.join(failed)}); their errors "
                        f"are above and in {Path(args.out) / '.units' / 'run.json'}; rerun to retry them")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for tests and docs)."""
    ap = _Parser(prog="evlc-sim", description="Event-camera VLC simulation and E-VLC tools.")
    ap.add_argument("--version", action="version", version=f"evlc-sim {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("demo", help="generate the static scenario, localize it and print a report")
    p.add_argument("--out", default="evlc_demo", metavar="DIR", help="output folder (default: ./evlc_demo)")
    p.add_argument("--duration", type=float, default=1.0, metavar="S", help="length in seconds (default: 1)")
    p.add_argument("--seed", type=int, default=0, help="seed (default: 0)")

    p = sub.add_parser("generate", help="synthesise one sequence in the E-VLC layout")
    _add_generate_args(p, out_required=True)
    p.add_argument("--raw", action="store_true",
                   help="also write the events as Prophesee EVT 3.0 (prophesee0/events.raw)")

    p = sub.add_parser("suite", help="generate a suite of sequences (evlc: the E-VLC counterpart) on Dask, resumably",
                       description="Generate every sequence of a suite config on a local Dask cluster (one "
                                   "worker process per core) or on --scheduler ADDRESS; a rerun into the same "
                                   "--out skips completed sequences and redoes the rest. See docs/scaleout.md.")
    p.add_argument("config", metavar="CONFIG", help="suite YAML file, or a shipped suite name (evlc)")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (one sequence folder per sequence)")
    p.add_argument("--scale", type=float, default=1.0, metavar="F",
                   help="multiply every sequence's duration by F, e.g. 0.02 (default: 1)")
    p.add_argument("--cells", default=None, metavar="PATTERNS",
                   help="only these cells: comma-separated shell patterns, e.g. 'static-*,rotation-high-1200'")
    _add_run_args(p)
    p.add_argument("--list", action="store_true", help="print the planned sequences and exit")
    _add_cost_args(p)

    p = sub.add_parser("localize", help="decode LEDs and estimate camera poses on a sequence folder")
    p.add_argument("sequence", metavar="DIR")
    p.add_argument("--method", choices=["baseline", "cmax"], default="baseline",
                   help="baseline: decode on the sensor grid; cmax: Contrast Maximization motion compensation")
    p.add_argument("--warp", choices=["auto", "flow", "rotation"], default="auto",
                   help="CMax motion model (default auto: rotation for rotation sequences, else 2-DOF flow)")
    p.add_argument("--out", default=None, metavar="FILE", help="write per-frame results and summary as JSON")
    p.add_argument("--gate", choices=["paper", "prophesee"], default="paper", help="time-map update rule")
    p.add_argument("--tolerance", type=float, default=0.1, help="interval tolerance as a fraction of p")
    p.add_argument("--num-bits", type=int, default=None,
                   help="word length (default: from the sequence, else detected on the data)")
    p.add_argument("--lookback-us", type=int, default=25000, help="decodes used per evaluation (default 25000)")
    p.add_argument("--ransac", action="store_true", help="RANSAC before SQPnP when >= 6 LEDs are seen")
    p.add_argument("--centres", choices=["events", "decodes"], default="events",
                   help="CMax's LED centres: on the motion-compensated events (default) or the decodes")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("view", help="render event frames with GT boxes and the trajectory to a PNG or MP4")
    p.add_argument("sequence", metavar="DIR")
    p.add_argument("--out", required=True, metavar="FILE", help="output .png (one frame) or .mp4 (video)")
    p.add_argument("--t0-ms", type=float, default=None, metavar="MS", help="start of the span in ms (default: first event)")
    p.add_argument("--t1-ms", type=float, default=None, metavar="MS", help="end of the span in ms (default: last event)")
    p.add_argument("--window-ms", type=float, default=10.0, metavar="MS", help="accumulation window per frame (default: 10)")
    p.add_argument("--fps", type=float, default=30.0,
                   help="video frames per second of sequence time, so it plays in real time (default: 30)")
    p.add_argument("--no-boxes", action="store_true", help="do not draw the GT boxes")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("evaluate", help="the paper's tables and figures on a suite of sequences (or --quick)")
    p.add_argument("suite", nargs="?", default=None, metavar="SUITE_DIR", help="folder of sequence folders")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (tables .md/.json, figures .png)")
    p.add_argument("--quick", action="store_true",
                   help="generate the small quick suite into OUT/suite first (or into SUITE_DIR if given)")
    p.add_argument("--scale", type=float, default=1.0, help="--quick: multiply every sequence's length (default 1)")
    p.add_argument("--seed", type=int, default=0, help="--quick: the suite seed (default 0)")
    p.add_argument("--cells", default=None, metavar="NAMES",
                   help="--quick: only these sequences, comma-separated names or patterns (e.g. 'rotation-*')")
    p.add_argument("--errors", default=None, metavar="PROFILE",
                   help="--quick: error profile of configs/errors/ (ideal, realistic; default: realistic, as "
                        "the paper's cells)")
    p.add_argument("--warp", choices=["auto", "flow", "rotation"], default="auto", help="CMax motion model")
    p.add_argument("--gate", choices=["paper", "prophesee"], default="paper", help="decoder time-map update rule")
    p.add_argument("--quiet", action="store_true", help="no progress lines")

    p = sub.add_parser("compare", help="statistics of two sequence folders side by side (or one against the paper)")
    p.add_argument("a", metavar="A", help="a sequence folder (synthetic or real)")
    p.add_argument("b", nargs="?", default=None, metavar="B", help="another one (default: the paper's numbers)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (compare.md, .json, .png)")
    p.add_argument("--cell", default=None, metavar="MOTION/SENS/LUX",
                   help="A's cell when A is a real recording, e.g. rotation/high/1200")
    p.add_argument("--calibration-a", default=None, metavar="FILE", help="calibration file of A")
    p.add_argument("--calibration-b", default=None, metavar="FILE", help="calibration file of B")
    p.add_argument("--no-localize", action="store_true", help="skip the detection rate and pose error")

    p = sub.add_parser("stress", help="stress-test decoders over a sweep of conditions (docs/stress.md)",
                       description="Run a stress sweep (a YAML file, or the name of a shipped one in "
                                   "configs/stress/) with one or more decoders, all on the same sequences, "
                                   "scored on bit-level ground truth. Finished points are skipped on a rerun.")
    p.add_argument("sweep", metavar="SWEEP", help="sweep YAML file or shipped sweep name (e.g. distance)")
    p.add_argument("--decoder", action="append", default=[], metavar="[LABEL=]SPEC",
                   help="a built-in (timemap, timemap-prophesee), a registered plugin, or module:factory "
                        "(repeatable; default: timemap)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (points/, summary.md, plots/)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("calibrate", help="fit the rate calibration (thresholds, scene contrast) to target event rates",
                       description="Fit the calibration knobs (configs/calibration/, docs/calibration.md) so that "
                                   "short synthetic runs of each cell match target event rates: by default the "
                                   "paper's dataset table (4 motions x 3 sensitivities at 1200 lux), or the rates "
                                   "of recorded sequences (--sequence). Writes the calibration file that "
                                   "configs use by default (rate_calibration: evlc; none for the uncalibrated model).")
    p.add_argument("--sequence", action="append", default=[], metavar="MOTION/SENS/LUX=PATH[,PATH]",
                   help="target a cell with the mean rate of recorded sequences (event files or folders; "
                        "repeatable; default: the paper's rates)")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="calibration file to write (default: the shipped configs/calibration/evlc.yaml)")
    p.add_argument("--json", default=None, metavar="FILE", help="also write the whole fit as JSON")
    p.add_argument("--start", default="evlc", metavar="NAME",
                   help="calibration to start from (its knobs and stored exponents; 'none': every knob 1)")
    p.add_argument("--remeasure", action="store_true", help="measure the exponents even if --start stored some")
    p.add_argument("--duration", type=_number(0, low_open=True, hi=60), default=0.1, metavar="S",
                   help="simulated time per cell run (default: 0.1; longer is closer to the mean and slower)")
    p.add_argument("--motion-duration", action="append", default=[], metavar="MOTION=S",
                   help="shortest run of a motion's cells (repeatable; default: rotation=1, one whole "
                        "move-and-hold cycle, as python -m evaluate.rates)")
    p.add_argument("--walk-windows", type=int, default=None, metavar="N",
                   help="runs spread over the translation-z leg, time-weighted as its shipped sequence spends "
                        "its time (default: 6, as python -m evaluate.rates; 0: one run from the walk's start)")
    p.add_argument("--seed", type=int, default=7, help="seed of every run (default: 7)")
    p.add_argument("--iterations", type=int, default=3, help="largest number of fit steps (default: 3)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")

    p = sub.add_parser("info", help="summarise a sequence folder (synthetic or real E-VLC)")
    p.add_argument("sequence", metavar="DIR")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--calibration", default=None, metavar="FILE",
                   help="calibration (evlc-sim calibration.yaml or Kalibr-like camchain) for a real sequence")

    p = sub.add_parser("convert", help="convert events between Prophesee RAW and the E-VLC HDF5 layout",
                       description="Convert an event file: .raw (EVT 3.0 / 2.0) to .hdf5 or .h5 (E-VLC layout "
                                   "with /ms_to_idx), or the reverse (EVT 3.0 by default). Streams in chunks.")
    p.add_argument("input", metavar="IN", help="a .raw, .hdf5 or .h5 file")
    p.add_argument("--out", required=True, metavar="FILE", help="output file (.hdf5/.h5 or .raw)")
    p.add_argument("--evt", choices=["3.0", "2.0"], default=None,
                   help="RAW encoding of the output (default 3.0), or of an input whose header names none")
    p.add_argument("--width", type=int, default=1280, help="sensor width (default: 1280)")
    p.add_argument("--height", type=int, default=720, help="sensor height (default: 720)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output")
    p.add_argument("--quiet", action="store_true", help="no progress")

    p = sub.add_parser("export", help="export GT/estimated trajectories (TUM), LED map, annotations, calibration",
                       description="Export a sequence for other tools: --tum (GT event-camera trajectory for "
                                   "evo), --estimate-tum (from localize --out JSON), --markers (Prophesee "
                                   "active-marker JSON), --cvat (CVAT XML), --kalibr (Kalibr-like YAML), or "
                                   "--out DIR for all of them.")
    p.add_argument("sequence", metavar="DIR")
    p.add_argument("--out", default=None, metavar="DIR", help="write every export into DIR")
    p.add_argument("--tum", default=None, metavar="FILE", help="GT event-camera trajectory, TUM format")
    p.add_argument("--estimate", default=None, metavar="JSON",
                   help="localize results (default with --out: DIR/localization.json when present)")
    p.add_argument("--estimate-tum", default=None, metavar="FILE", help="estimated trajectory, TUM format")
    p.add_argument("--markers", default=None, metavar="FILE", help="LED map as Prophesee active-marker JSON")
    p.add_argument("--marker-scale", type=_number(0, low_open=True, hi=1e6), default=1.0,
                   help="multiply marker coordinates (1 = metres, 1000 = millimetres as in Prophesee's samples)")
    p.add_argument("--cvat", default=None, metavar="FILE", help="annotations as CVAT-for-video 1.1 XML")
    p.add_argument("--kalibr", default=None, metavar="FILE", help="calibration as Kalibr-like camchain YAML")
    p.add_argument("--calibration", default=None, metavar="FILE", help="calibration to use for a real sequence")
    return ap


def _print_info(s: dict) -> None:
    rows = [
        ("sequence", s["path"]),
        ("kind", "synthetic" if s["synthetic"] else "real / external"),
    ]
    if s.get("scenario"):
        rows.append(("condition", f"{s['scenario']}, {s['sensitivity']} sensitivity, {s['lux']:g} lux, "
                                  f"seed {s['seed']}"))
    rate = f"{s['event_rate_mev_s']:.3f} Mev/s" if s["event_rate_mev_s"] is not None else "-"
    rows += [
        ("duration", f"{s['duration_s']:.3f} s"),
        ("events", f"{s['events']:,} ({rate})"),
        ("LEDs", f"{len(s['leds'])}: {', '.join(map(str, s['leds']))}" if s["leds"] else "none"),
        ("triggers", f"{s['triggers_on']} ON of {s['triggers_total']} edges"),
        ("frames", f"{s['frames']} timestamps" + (", video present" if s["frames_video"] else
                                                   ", no video (generated without frames: no ArUco frame baseline)"
                                                   if s.get("frames_disabled") else ", no video")),
        ("LED boxes", str(s["annotation_boxes"])),
        ("event file", s.get("events_file", "-")
         + (f", {s['events_backwards']:,} out-of-order stamps" if s.get("events_backwards") else "")),
        ("GT poses", str(s["gt_poses"])),
    ]
    for name, label in (("on", "ON per rising edge"), ("off", "OFF per falling edge")):
        d = (s.get("events_per_edge") or {}).get(name)
        if d and d["edges"]:
            leds = ", ".join(f"{k}: {v:g}" for k, v in d["by_led"].items() if v is not None)
            rows.append((label, f"median {d['median']:g} (p10 {d['p10']:g}, p90 {d['p90']:g}, mean {d['mean']:.2f}) "
                                f"at the busiest pixel over {d['edges']:,} edges; by LED {leds}"))
    for n in s["notes"]:
        rows.append(("note", n))
    w = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{w}}  {v}")


def _print_report(summary: dict) -> None:
    dec = summary["leds_decoded"]
    n_map = len(summary["leds_in_map"])
    print(f"LEDs decoded: {len(dec)} of {n_map} ({', '.join(map(str, dec)) or 'none'})")
    amb = summary.get("frames_ambiguous") or 0
    print(f"frames with a pose: {summary['frames_with_pose']} of {summary['frames']}"
          + (f" ({amb} ambiguous: several poses fit the LEDs seen)" if amb else ""))
    if summary["detection_rate"] is not None:
        print(f"detection rate: {summary['detection_rate']:.3f} over {summary['annotation_boxes']} boxes")
    if summary.get("method") == "cmax":
        print(f"motion compensation: CMax {summary['warp']} warp ({summary['warp_reason']}), "
              f"{summary['cmax_ms_per_window']:.1f} ms per window" if summary["cmax_ms_per_window"] is not None
              else f"motion compensation: CMax {summary['warp']} warp")
    if summary.get("x_real_time"):
        print(f"speed: {summary['x_real_time']:.2f}x real time ({summary['events']:,} events)")
    if summary["position_error_median_m"] is not None:
        print(f"position error: median {summary['position_error_median_m']:.4f} m, "
              f"mean {summary['position_error_mean_m']:.4f} m (L1 mean {summary['position_error_l1_mean_m']:.4f} m)")


def _localize(path: str, args: argparse.Namespace | None = None, out: str | None = None,
              progress: bool = False) -> dict:
    from .io.atomic import atomic_write_text, check_output
    from .io.sequence import Sequence
    from .pipeline.localize import localize_config, localize_sequence

    if out:
        check_output(out)
    with Sequence.open(path) as seq:
        if args is not None:
            cfg = localize_config(seq, method=args.method, warp=args.warp, gate=args.gate, tolerance=args.tolerance,
                                  num_bits=args.num_bits, lookback_us=args.lookback_us, ransac=args.ransac,
                                  centres=args.centres)
        else:
            cfg = localize_config(seq)
        res = localize_sequence(seq, cfg, progress=progress)
    if out:
        atomic_write_text(Path(out), json.dumps(res, indent=1) + "\n")
    return res


def _export(args: argparse.Namespace) -> int:
    from contextlib import nullcontext

    from .io.atomic import check_output, staged_dir

    out = Path(args.out) if args.out else None
    given = {"tum": args.tum, "estimate_tum": args.estimate_tum, "markers": args.markers, "cvat": args.cvat,
             "kalibr": args.kalibr}
    if out is None and not any(given.values()):
        raise EvlcError("nothing to export: give --out DIR or at least one of --tum, --estimate-tum, --markers, "
                        "--cvat, --kalibr")
    for k, v in given.items():
        if v:
            check_output(v, option="--" + k.replace("_", "-"))
    with staged_dir(out) if out is not None else nullcontext(None) as stage:
        _export_into(args, stage)
    return 0


def _export_into(args: argparse.Namespace, out: Path | None) -> None:
    """The exports of ``evlc-sim export``; ``out`` is the (staged) --out folder or None."""
    from .io import export as ex
    from .io.atomic import atomic_write_text
    from .io.sequence import Sequence

    def target(given: str | None, name: str) -> Path | None:
        return Path(given) if given else (out / name if out is not None else None)

    def shown(p: Path) -> Path:
        return Path(args.out) / p.name if out is not None and p.parent == out else p

    tum, est_tum = target(args.tum, "gt_event_cam.tum"), target(args.estimate_tum, "estimate_event_cam.tum")
    markers, cvat = target(args.markers, "active_markers.json"), target(args.cvat, "annotation.xml")
    kalibr = target(args.kalibr, "camchain.yaml")
    estimate = Path(args.estimate) if args.estimate else None
    if estimate is None and est_tum is not None and (Path(args.sequence) / "localization.json").is_file():
        estimate = Path(args.sequence) / "localization.json"
    with Sequence.open(args.sequence, calibration=args.calibration) as seq:
        if tum is not None:
            if seq.gt_poses is None and out is not None and not args.tum:
                print("GT trajectory: skipped (no pose file)")
            else:
                print(f"GT trajectory: {ex.export_gt_tum(seq, tum)} poses -> {shown(tum)}")
        if est_tum is not None:
            if estimate is None:
                if args.estimate_tum:
                    raise EvlcError("--estimate-tum needs --estimate RESULTS.json (from evlc-sim localize --out)")
            else:
                res = ex.read_localize_results(estimate)
                t, T, oriented = ex.estimate_poses(res, str(estimate))
                atomic_write_text(est_tum, ex.tum_lines(t, T))
                note = "" if oriented else " (positions only: identity orientation, use evo_ape -r trans_part)"
                print(f"estimated trajectory: {len(t)} poses -> {shown(est_tum)}{note}")
        if markers is not None:
            ex.write_active_markers(markers, seq.led_map, args.marker_scale)
            print(f"LED map: {len(seq.led_map)} LEDs -> {shown(markers)}")
        if cvat is not None:
            print(f"annotations: {ex.export_cvat(seq, cvat)} boxes -> {shown(cvat)}")
        if kalibr is not None:
            ex.write_kalibr(kalibr, seq.calibration)
            print(f"calibration -> {shown(kalibr)}")


def _calibrate(args: argparse.Namespace, argv: list[str] | None) -> int:
    import shlex

    from .config import configs_dir
    from .evaluation import calibrate as cal

    if args.iterations < 0 or args.seed < 0:
        raise EvlcError("--iterations and --seed must be >= 0")
    if args.sequence:
        targets, source = cal.recorded_targets(args.sequence), f"{len(args.sequence)} recorded cell(s)"
    else:
        targets, source = cal.paper_targets(), "the E-VLC paper's dataset table (events / duration per row)"
    out = Path(args.out) if args.out else configs_dir() / "calibration" / "evlc.yaml"
    from .evaluation.rates import parse_motion_durations, parse_walk_windows

    cfg = cal.CalibrateConfig(duration_s=args.duration, motion_duration_s=parse_motion_durations(args.motion_duration),
                              walk_windows=parse_walk_windows(args.walk_windows), seed=args.seed,
                              iterations=args.iterations)
    command = "evlc-sim " + shlex.join(sys.argv[1:] if argv is None else argv)
    res = cal.run_calibrate(targets, source, cfg, out, Path(args.json) if args.json else None, args.start,
                            args.remeasure, command, progress=not args.quiet)
    print(cal.markdown(res))
    bad = [r["cell"] for r in res.rows() if not 0.5 <= r["ratio"] <= 2]
    print(f"wrote {out}: {res.runs} runs, {res.wall_s:.0f} s; "
          + (f"{len(bad)} cell(s) outside a factor of 2: {', '.join(bad)}" if bad else "every cell within a factor of 2"))
    return 0


def _stress(args: argparse.Namespace) -> int:
    from .stress import failure_text, load_sweep, run_sweep

    summ = run_sweep(load_sweep(args.sweep), args.decoder or ["timemap"], args.out, progress=not args.quiet)
    for key, ax in summ["axes"].items():
        for lab, d in ax["decoders"].items():
            print(f"{lab}: {failure_text(key, d['fails_at'])} ({summ['fail_metric']} < {summ['fail_threshold']:g})")
    failed = f", {len(summ['failed_points'])} failed" if summ["failed_points"] else ""
    print(f"wrote {args.out}: {summ['points']} points{failed}; summary.md, summary.json, plots/")
    return 1 if summ["failed_points"] and not summ["points"] else 0


def run(argv: list[str] | None = None) -> int:
    """Parse ``argv`` and run; raises :class:`EvlcError` on user errors."""
    args = build_parser().parse_args(argv)
    if args.command == "info":
        import warnings

        from .io.sequence import Sequence

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # every warning is also a note in the summary
            with Sequence.open(args.sequence, calibration=args.calibration) as seq:
                s = seq.summary()
        print(json.dumps(s, indent=1)) if args.json else _print_info(s)
        return 0
    if args.command == "evaluate":
        from .evaluation.cli import run_evaluate

        return run_evaluate(args)
    if args.command == "compare":
        from .evaluation.compare import compare

        r = compare(args.a, args.b, args.out, cell=args.cell, calibration_a=args.calibration_a,
                    calibration_b=args.calibration_b, localize=not args.no_localize)
        print(r["md"])
        print(f"wrote {args.out}/compare.md, compare.json, compare.png")
        return 0
    if args.command == "calibrate":
        return _calibrate(args, argv)
    if args.command == "convert":
        from .io.convert import convert

        r = convert(args.input, args.out, args.width, args.height, evt=args.evt, overwrite=args.overwrite,
                    progress=not args.quiet)
        extra = "".join(f"; {n}" for n in r["notes"] if "index" not in n and "dtypes" not in n)
        print(f"wrote {args.out}: {r['events']:,} events, {r['triggers']} trigger edges{extra}")
        return 0
    if args.command == "export":
        return _export(args)
    if args.command == "suite":
        return _suite(args)
    if args.command == "stress":
        return _stress(args)
    if args.command == "generate":
        from . import resolve_config, write_sequence

        cfg = resolve_config(args.scenario, args.sensitivity, args.lux, args.duration, args.seed, args.config,
                             _cost_overrides(args) + args.set)
        s = write_sequence(cfg, args.out, overwrite=args.overwrite, progress=not args.quiet, raw=args.raw)
        print(f"wrote {args.out}: {s['events']:,} events in {s['duration_s']:g} s "
              f"({s['event_rate_mev_s']:.3f} Mev/s), {s['annotation_boxes']} LED boxes, "
              f"{s['wall_time_s']:.1f} s wall time")
        return 0
    if args.command == "view":
        from .view import ViewConfig, write_view

        vc = ViewConfig(args.t0_ms, args.t1_ms, args.window_ms, args.fps, boxes=not args.no_boxes)
        r = write_view(args.sequence, args.out, vc, progress=not args.quiet)
        print(f"wrote {r['out']}: {r['frames']} frame{'s' if r['frames'] != 1 else ''} of "
              f"{r['width']}x{r['height']}, {r['t0_us'] / 1e3:g}-{r['t1_us'] / 1e3:g} ms")
        return 0
    if args.command == "localize":
        res = _localize(args.sequence, args, args.out, progress=not args.quiet)
        _print_report(res["summary"])
        if args.out:
            print(f"results: {args.out}")
        return 0
    if args.command == "demo":
        from . import resolve_config, write_sequence
        from .io.sequence import Sequence

        cfg = resolve_config("static", "low", 1200.0, args.duration, args.seed)
        print(f"generating the static scenario (4 LEDs on the AprilGrid board of scenes/wall_markers, tripod at "
              f"{cfg.static.distance_m:g} m, low sensitivity, 1200 lux, {args.duration:g} s) into {args.out}")
        s = write_sequence(cfg, args.out, overwrite=True, progress=True)
        print(f"  {s['events']:,} events ({s['event_rate_mev_s']:.3f} Mev/s) in {s['wall_time_s']:.1f} s")
        with Sequence.open(args.out) as seq:
            _print_info(seq.summary())
        print("localizing (time-map decoder + SQPnP):")
        res = _localize(args.out, out=str(Path(args.out) / "localization.json"))
        _print_report(res["summary"])
        summ = res["summary"]
        ok = len(summ["leds_decoded"]) == len(summ["leds_in_map"]) and summ["position_error_median_m"] is not None \
            and summ["position_error_median_m"] < 0.05
        print("demo: OK" if ok else "demo: FAILED (not every LED decoded, or error >= 5 cm)")
        return 0 if ok else 3
    raise AssertionError(args.command)


def main(argv: list[str] | None = None) -> int:
    """Console entry point: one line on user errors, never a traceback for them."""
    try:
        return run(argv)
    except EvlcError as exc:
        print(f"evlc-sim: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("evlc-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
