"""The ``evlc-sim`` command line: thin parsing over the library.

User errors (:class:`EvlcError`) print one line, ``evlc-sim: error: ...``, and exit with status 1;
argparse usage errors exit with 2; success is 0.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import __version__
from .errors import EvlcError

SCENARIOS = ["static"]
SENSITIVITIES = ["low", "medium", "high"]


def _add_generate_args(p: argparse.ArgumentParser, *, out_required: bool) -> None:
    p.add_argument("--scenario", choices=SCENARIOS, default=None, help="motion scenario (default: static)")
    p.add_argument("--sensitivity", choices=SENSITIVITIES, default=None,
                   help="bias preset of the paper's sensitivity table (default: medium)")
    p.add_argument("--lux", type=float, default=None, help="scene illuminance in lux (default: 1200)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="length in seconds (default: 2)")
    p.add_argument("--seed", type=int, default=None, help="seed of every random draw (default: 0)")
    p.add_argument("--config", default=None, metavar="FILE", help="YAML config layered over the presets")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override one config value, e.g. --set sensor.latency_us=80 (repeatable)")
    p.add_argument("--out", required=out_required, default=None, metavar="DIR", help="output sequence folder")
    p.add_argument("--overwrite", action="store_true", help="replace an existing sequence folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for tests and docs)."""
    ap = argparse.ArgumentParser(prog="evlc-sim", description="Event-camera VLC simulation and E-VLC tools.")
    ap.add_argument("--version", action="version", version=f"evlc-sim {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("demo", help="generate the static scenario, localize it and print a report")
    p.add_argument("--out", default="evlc_demo", metavar="DIR", help="output folder (default: ./evlc_demo)")
    p.add_argument("--duration", type=float, default=1.0, metavar="S", help="length in seconds (default: 1)")
    p.add_argument("--seed", type=int, default=0, help="seed (default: 0)")

    p = sub.add_parser("generate", help="synthesise one sequence in the E-VLC layout")
    _add_generate_args(p, out_required=True)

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
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("info", help="summarise a sequence folder")
    p.add_argument("sequence", metavar="DIR")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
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
        ("frames", f"{s['frames']} timestamps" + (", video present" if s["frames_video"] else ", no video")),
        ("LED boxes", str(s["annotation_boxes"])),
        ("GT poses", str(s["gt_poses"])),
    ]
    for n in s["notes"]:
        rows.append(("note", n))
    w = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{w}}  {v}")


def _print_report(summary: dict) -> None:
    dec = summary["leds_decoded"]
    n_map = len(summary["leds_in_map"])
    print(f"LEDs decoded: {len(dec)} of {n_map} ({', '.join(map(str, dec)) or 'none'})")
    print(f"frames with a pose: {summary['frames_with_pose']} of {summary['frames']}")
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
    from .io.atomic import atomic_write_text
    from .io.sequence import Sequence
    from .localize import LocalizeConfig, decoder_config_for, localize_sequence

    with Sequence.open(path) as seq:
        if args is not None:
            dec = decoder_config_for(seq, args.tolerance, args.gate, args.num_bits)
            cfg = LocalizeConfig(decoder=dec, method=args.method, warp=args.warp, lookback_us=args.lookback_us,
                                 ransac=args.ransac)
        else:
            cfg = LocalizeConfig(decoder=decoder_config_for(seq))
        res = localize_sequence(seq, cfg, progress=progress)
    if out:
        atomic_write_text(Path(out), json.dumps(res, indent=1) + "\n")
    return res


def run(argv: list[str] | None = None) -> int:
    """Parse ``argv`` and run; raises :class:`EvlcError` on user errors."""
    args = build_parser().parse_args(argv)
    if args.command == "info":
        from .io.sequence import Sequence

        with Sequence.open(args.sequence) as seq:
            s = seq.summary()
        print(json.dumps(s, indent=1)) if args.json else _print_info(s)
        return 0
    if args.command == "generate":
        from .generate import resolve_config, write_sequence

        cfg = resolve_config(args.scenario, args.sensitivity, args.lux, args.duration, args.seed, args.config,
                             args.set)
        s = write_sequence(cfg, args.out, overwrite=args.overwrite, progress=not args.quiet)
        print(f"wrote {args.out}: {s['events']:,} events in {s['duration_s']:g} s "
              f"({s['event_rate_mev_s']:.3f} Mev/s), {s['annotation_boxes']} LED boxes, "
              f"{s['wall_time_s']:.1f} s wall time")
        return 0
    if args.command == "localize":
        res = _localize(args.sequence, args, args.out, progress=not args.quiet)
        _print_report(res["summary"])
        if args.out:
            print(f"results: {args.out}")
        return 0
    if args.command == "demo":
        from .generate import resolve_config, write_sequence
        from .io.sequence import Sequence

        cfg = resolve_config("static", "low", 1200.0, args.duration, args.seed)
        print(f"generating the static scenario (4 LEDs on a 0.5 m board, tripod at {cfg.static.distance_m:g} m, "
              f"low sensitivity, 1200 lux, {args.duration:g} s) into {args.out}")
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
