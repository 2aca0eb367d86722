"""Synthetic against paper event rates: the 4 motions x 3 sensitivities at 1200 lux, after calibration.

Run ``python -m evaluate.rates [--duration S] [--seed N] [--out DIR] [--results]``. Every cell's shipped
config (``configs/scenarios/<motion>-<sensitivity>-1200.yaml``, with the shipped rate calibration
``configs/calibration/evlc.yaml``) is synthesised in memory for ``--duration`` seconds
(:func:`evlc_sim.evaluation.rates.synthetic_rates`), the rotation cells for at least
``--motion-duration rotation=S`` (default :data:`evlc_sim.evaluation.rates.MOTION_DURATION_S`, shared with
``evlc-sim calibrate``: one whole move-and-hold cycle of the shipped rotation, whose rate over a moment of a
shift or a hold is not the sequence's), the translation-z cells as the time-weighted mean of ``--walk-windows``
runs spread over the walk's leg (:func:`evlc_sim.evaluation.rates.cell_rates`, the fit's estimate of the
whole sequence's rate; its start, 13.5 m from the wall, fires a fraction of it); the script prints the total, LED, scene and noise rates
against the paper's dataset table (events / duration of the row), the ratio, and whether it is within a
factor of 2, and writes ``rates.json`` and ``rates.png``. With ``--results`` it replaces the ``rates``
section of ``docs/results.md`` with this table and the ``rate-calibration`` section with the fit report
that ``evlc-sim calibrate`` stored in the calibration file (knobs, targets, results, ratios at the fit's
shorter runs). ``--calibration none`` measures the uncalibrated model.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from evaluate._report import (
    add_results_args,
    command_line,
    markdown_table,
    run_main,
    write_json,
    write_results_if_asked,
)
from evlc_sim.config import load_yaml
from evlc_sim.errors import EvlcError
from evlc_sim.evaluation.calibrate import KNOB_COLUMNS, knob_rows
from evlc_sim.evaluation.rates import (
    MOTION_DURATION_S,
    PAPER_CELLS,
    WALK_WINDOWS,
    cell_duration,
    cell_rates,
    longer_runs,
    paper_rate,
    parse_motion_durations,
    parse_walk_windows,
)
from evlc_sim.synth.calibrated import calibration_path, check_knobs, load_knobs

#: A cell passes when its synthetic rate is within this factor of the paper's.
FACTOR = 2.0


def measure(duration_s: float, seed: int, calibration: str,
            motion_duration_s: dict[str, float] | None = None, walk_windows: dict[str, int] | None = None
            ) -> list[dict]:
    """One row per cell: the synthetic rates by source (Mev/s), the paper's, the ratio and the verdict.

    Args:
        duration_s: simulated time per cell, s.
        seed: the seed.
        calibration: the rate calibration's name (or ``none``).
        motion_duration_s: shortest simulated time per motion, s (default :data:`MOTION_DURATION_S`).
        walk_windows: runs per leg of the walking motions (default :data:`WALK_WINDOWS`).
    """
    knobs = load_knobs(calibration)
    rows = []
    for c in PAPER_CELLS:
        r = cell_rates(c, cell_duration(c, duration_s, motion_duration_s), seed, knobs, motion_duration_s,
                       walk_windows)
        p = paper_rate(c)
        ratio = r.total / p
        rows.append(r.to_dict() | {"motion": c.motion, "sensitivity": c.sensitivity, "paper_mev_s": p,
                                   "ratio": ratio, "within_factor": 1 / FACTOR <= ratio <= FACTOR})
        print(f"  {c.name}: {r.total:.3f} Mev/s against {p:.3f} ({ratio:.2f}x), {r.wall_s:.0f} s [{r.sampling}]",
              file=sys.stderr, flush=True)
    return rows


def table(rows: list[dict]) -> str:
    """The Markdown table of :func:`measure`'s rows."""
    return markdown_table(
        ["motion", "sens", "runs [s]", "synthetic [Mev/s]", "LED", "scene", "noise", "paper", "ratio", f"within {FACTOR:g}x"],
        [[r["motion"], r["sensitivity"], _runs(r), f"{r['total']:.3f}", f"{r['led']:.3f}", f"{r['scene']:.3f}",
          f"{r['noise']:.3f}", f"{r['paper_mev_s']:.3f}", f"{r['ratio']:.2f}", "yes" if r["within_factor"] else "NO"]
         for r in rows])


def _runs(row: dict) -> str:
    """The table's runs column: the run's length, or the windows of a walk (``6 x 0.1 over the leg``)."""
    n = int(row.get("windows", 1))
    return f"{n} x {row['duration_s'] / n:g} over the leg" if n > 1 else f"{row['duration_s']:g}"


def fit_report(calibration: str) -> str:
    """The fit report the calibration file stores (its knobs and per-cell fit), as Markdown."""
    if calibration == "none":
        return "No rate calibration (`--calibration none`).\n"
    data = load_yaml(calibration_path(calibration))
    fit = data.get("fit") or {}
    cells = fit.get("cells") or {}
    knobs = markdown_table(KNOB_COLUMNS, knob_rows(check_knobs(data["knobs"], str(calibration_path(calibration)))))
    if not cells:
        return knobs + "\nThe calibration file holds no fit report (not fitted yet).\n"
    rows = [[n, f"{c['target_mev_s']:.3f}", f"{c['synthetic_mev_s']:.3f}", f"{c['ratio']:.2f}",
             f"{math.log(c['ratio']):+.2f}", "yes" if c.get("fitted", True) else "no (noise only)"]
            for n, c in cells.items()]
    longer = longer_runs(fit.get("duration_s", 0), fit.get("motion_duration_s") or {}, fit.get("walk_windows") or {})
    head = (f"Targets: {fit.get('targets')}; {fit.get('duration_s')} s per cell"
            f"{f' ({longer})' if longer else ''}, seed {fit.get('seed')} "
            f"(`{calibration_path(calibration).name}`).\n\n")
    return head + knobs + "\n" + markdown_table(["cell", "target [Mev/s]", "fit result", "ratio", "ln residual", "fitted"], rows)


def plot(rows: list[dict], path: Path) -> None:
    """Bars of the synthetic rates by source against the paper's rate per cell (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(11, 4.5))
    bottom = np.zeros(len(rows))
    for key, col in (("led", "tab:green"), ("scene", "tab:blue"), ("noise", "tab:gray")):
        v = np.array([r[key] for r in rows])
        ax.bar(x, v, bottom=bottom, color=col, label=f"synthetic: {key}", width=0.6)
        bottom += v
    p = np.array([r["paper_mev_s"] for r in rows])
    ax.scatter(x, p, color="k", marker="_", s=600, zorder=3, label="paper (dataset table)")
    ax.fill_between(np.repeat(x, 2) + np.tile([-0.4, 0.4], len(x)), np.repeat(p / FACTOR, 2),
                    np.repeat(p * FACTOR, 2), color="k", alpha=0.08, step=None, label=f"paper / {FACTOR:g} .. x {FACTOR:g}")
    ax.set_xticks(x, [f"{r['motion']}\n{r['sensitivity']}" for r in rows], fontsize=8)
    ax.set_yscale("log")
    ax.set(ylabel="event rate [Mev/s]", title="Synthetic against paper event rates at 1200 lux")
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point: measure, print the table, write ``rates.json`` and ``rates.png``."""
    ap = argparse.ArgumentParser(prog="python -m evaluate.rates",
                                 description="Synthetic against paper event rates, 4 motions x 3 sensitivities "
                                             "at 1200 lux, with the shipped rate calibration.")
    ap.add_argument("--duration", type=float, default=0.5, metavar="S",
                    help="simulated time per cell (default: 0.5)")
    ap.add_argument("--seed", type=int, default=7, help="seed (default: 7)")
    ap.add_argument("--motion-duration", action="append", default=[], metavar="MOTION=S",
                    help="shortest simulated time of a motion's cells (repeatable; default: "
                         + ", ".join(f"{m}={d:g}" for m, d in MOTION_DURATION_S.items()) + ")")
    ap.add_argument("--walk-windows", type=int, default=WALK_WINDOWS["translation-z"], metavar="N",
                    help="runs spread over the translation-z leg, time-weighted as its shipped sequence "
                         "(default: %(default)s, as evlc-sim calibrate; 0: one run from the walk's start)")
    ap.add_argument("--calibration", default="evlc", metavar="NAME",
                    help="rate calibration: a shipped name, a YAML file, or none (default: evlc)")
    ap.add_argument("--out", type=Path, default=Path("bench_results/rates"),
                    help="output directory (default: bench_results/rates)")
    add_results_args(ap, "rates")
    args = ap.parse_args(argv)
    if not 0 < args.duration <= 60:
        raise EvlcError(f"--duration must be in (0, 60] s, got {args.duration}")
    least = parse_motion_durations(args.motion_duration)
    walks = parse_walk_windows(args.walk_windows)
    rows = measure(args.duration, args.seed, args.calibration, least, walks)
    md = table(rows)
    print(md)
    bad = [f"{r['motion']}-{r['sensitivity']}" for r in rows if not r["within_factor"]]
    print(f"{len(rows) - len(bad)} of {len(rows)} cells within a factor of {FACTOR:g}"
          + (f"; outside: {', '.join(bad)}" if bad else ""))
    write_json(args.out, "rates.json", {"duration_s": args.duration, "motion_duration_s": least,
                                        "walk_windows": walks, "seed": args.seed,
                                        "calibration": args.calibration, "cells": rows})
    plot(rows, args.out / "rates.png")
    print(f"wrote {args.out / 'rates.png'}")
    longer = longer_runs(args.duration, least, walks)
    note = (f"{args.duration:g} s of each cell's shipped config ({longer or 'no motion longer'}; "
            "column runs: a walk's runs are centred on equal parts of its leg, started there in its shipped "
            "trajectory and weighted by the time its shipped sequence spends in each part), frames off, "
            f"seed {args.seed}, calibration "
            f"`{args.calibration}`; paper = events / duration of the dataset table's row (all its lux levels). "
            "The figure: `bench_results/rates/rates.png`.")
    write_results_if_asked(args, "python -m evaluate.rates", argv, "rates", md, note=note)
    if args.results:
        from evaluate._report import write_results_section

        write_results_section("rate-calibration", fit_report(args.calibration),
                              command_line("evlc-sim calibrate", []), path=args.results_file,
                              note="Written by `evlc-sim calibrate` into the calibration file; copied here by "
                                   "`python -m evaluate.rates --results`.")
    return 0 if not bad else 1


if __name__ == "__main__":
    run_main(main, "evaluate.rates")
