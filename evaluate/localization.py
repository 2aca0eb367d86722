"""Localization evaluation: the paper's "Baseline" vs "Ours" (CMax compensation), and frames vs events.

Run ``python -m evaluate.localization DIR [DIR ...] [--out OUT] [--warp auto|flow|rotation]`` on any
sequence folders, real or synthetic. For each folder and method it writes the per-frame results
(``OUT/<sequence>.<method>.json``), then a summary table (``OUT/summary.md``, ``OUT/summary.json``: DR,
frames with a pose, L1 location error mean / median, Euclidean median, speed) and a PNG of the location
error over time (``OUT/errors.png``).

The ArUco frame baseline (:mod:`evlc_sim.pipeline.aruco`) runs too when the folder has ``basler0/frames.mp4`` and
the board's world pose in ``references/aruco_board.json`` (``{"T_world_board": 4x4}``, OpenCV board
frame); otherwise the table says why it is missing.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from evaluate._report import add_results_args, write_results_if_asked


def evaluate(paths: list[str], out: Path, warp: str = "auto", progress: bool = True) -> dict[str, Any]:
    """Run every method on every sequence; write the per-frame JSON, the table and the PNG."""
    from evlc_sim.evaluation.runs import run_aruco, run_methods
    from evlc_sim.io.atomic import atomic_write_text
    from evlc_sim.io.sequence import Sequence
    from evlc_sim.pipeline.localize import METHODS

    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    curves: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]] = {}
    for p in paths:
        with Sequence.open(p) as seq:
            curves[seq.name] = {}
            if progress:
                print(f"{seq.name}: {', '.join(METHODS)} ...", flush=True)
            for m, res in run_methods(seq, METHODS, warp, progress=progress).items():
                atomic_write_text(out / f"{seq.name}.{m}.json", json.dumps(res, indent=1) + "\n")
                s = res["summary"]
                rows.append({"sequence": seq.name, "method": m if m == "baseline" else f"cmax ({s['warp']})",
                             "detection_rate": s["detection_rate"], "frames_with_pose": s["frames_with_pose"],
                             "frames": s["frames"], "l1_mean_m": s["error_l1_m"]["mean"],
                             "l1_median_m": s["error_l1_m"]["median"], "l2_median_m": s["error_m"]["median"],
                             "x_real_time": s["x_real_time"], "events": s["events"]})
                f = [r for r in res["frames"] if "error_l1_m" in r]
                curves[seq.name][m] = (np.array([r["t_us"] for r in f]) / 1e6, np.array([r["error_l1_m"] for r in f]))
            fr = run_aruco(seq)
            if isinstance(fr, str):
                rows.append({"sequence": seq.name, "method": "frame (ArUco)", "note": fr})
            elif fr is not None:
                atomic_write_text(out / f"{seq.name}.aruco.json", json.dumps(fr, indent=1) + "\n")
                s = fr["summary"]
                rows.append({"sequence": seq.name, "method": "frame (ArUco)", "detection_rate": None,
                             "frames_with_pose": s["detected_frames"], "frames": s["frames"],
                             "l1_mean_m": s["error_l1_m"]["mean"], "l1_median_m": s["error_l1_m"]["median"],
                             "l2_median_m": s["error_m"]["median"], "x_real_time": None})
                f = [r for r in fr["frames"] if "error_l1_m" in r]
                curves[seq.name]["aruco"] = (np.array([r["t_us"] for r in f]) / 1e6,
                                             np.array([r["error_l1_m"] for r in f]))
    table = _table(rows)
    atomic_write_text(out / "summary.md", table)
    atomic_write_text(out / "summary.json", json.dumps(rows, indent=1) + "\n")
    _plot(curves, out / "errors.png")
    print(table)
    print(f"wrote {out / 'summary.md'}, {out / 'summary.json'}, {out / 'errors.png'} and per-frame JSON")
    return {"rows": rows}


def _fmt(v, nd=3):
    if v is None:
        return "-"
    return f"{v:.{nd}f}" if isinstance(v, float) else str(v)


def _table(rows: list[dict[str, Any]]) -> str:
    head = "| sequence | method | DR | frames with pose | L1 mean [m] | L1 median [m] | L2 median [m] | x real time |"
    lines = [head, "|" + "---|" * 8]
    for r in rows:
        if "note" in r:
            lines.append(f"| {r['sequence']} | {r['method']} | {r['note']} | | | | | |")
            continue
        lines.append(f"| {r['sequence']} | {r['method']} | {_fmt(r['detection_rate'])} | "
                     f"{r['frames_with_pose']} / {r['frames']} | {_fmt(r['l1_mean_m'])} | {_fmt(r['l1_median_m'])} | "
                     f"{_fmt(r['l2_median_m'])} | {_fmt(r['x_real_time'], 2)} |")
    return "\n".join(lines) + "\n"


def _plot(curves, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from evlc_sim.io.atomic import atomic_path

    n = max(len(curves), 1)
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.6 * n), squeeze=False)
    for ax, (name, c) in zip(axes[:, 0], curves.items()):
        for m, (t, e) in c.items():
            if len(t):
                ax.plot(t, e, ".-", ms=3, lw=0.8, label=f"{m} (median {np.median(e):.3f} m)")
        ax.set_title(name)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("L1 location error [m]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evaluate.localization", description=__doc__.split("\n\n")[0])
    ap.add_argument("sequences", nargs="+", metavar="DIR")
    ap.add_argument("--out", default="bench_results/localization", metavar="DIR")
    ap.add_argument("--warp", choices=["auto", "flow", "rotation"], default="auto")
    ap.add_argument("--quiet", action="store_true")
    add_results_args(ap, "localization")
    a = ap.parse_args(argv)
    res = evaluate(a.sequences, Path(a.out), a.warp, progress=not a.quiet)
    write_results_if_asked(a, ap.prog, argv, "localization", _table(res["rows"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
