"""Trajectory evaluation speed, against a baseline measured in the same run.

Run ``python -m evaluate.bench_trajectory [--n 100000] [--out DIR]``. For every trajectory kind it times
``pose`` and ``twist`` (and both together, ``pose_twist``) at ``n`` times and compares them with the
simplest vectorised pose construction: SciPy ``Rotation.from_rotvec(...).as_matrix()`` plus a translation
for the same number of poses. Writes ``bench_trajectory.json``.
"""

from __future__ import annotations

import argparse

import numpy as np

from evaluate._report import add_results_args, markdown_table, write_json, write_results_if_asked
from evaluate.bench import _best


def results_markdown(rows: dict) -> str:
    """The ``docs/results.md`` table of a run: pose / twist time per kind against the SciPy baseline."""
    head = [f"kind ({rows['n']:,} times)", "pose [ms]", "twist [ms]", "pose_twist [ms]",
            f"pose_twist / baseline ({rows['baseline_rotvec_s'] * 1e3:.1f} ms)"]
    return markdown_table(head, [(k, f"{r['pose_s'] * 1e3:.1f}", f"{r['twist_s'] * 1e3:.1f}",
                                  f"{r['pose_twist_s'] * 1e3:.1f}", f"{r['ratio_to_baseline']:.0f}x")
                                 for k, r in rows["kinds"].items()])


def main(argv: list[str] | None = None) -> int:
    from scipy.spatial.transform import Rotation

    from evlc_sim.calibration import default_calibration
    from evlc_sim.scene.trajectory import TrajectoryConfig, make_trajectory

    ap = argparse.ArgumentParser(prog="python -m evaluate.bench_trajectory", description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=100_000, help="number of times per call (default: 1e5)")
    ap.add_argument("--repeat", type=int, default=5, help="best of this many runs (default: 5)")
    ap.add_argument("--out", default="bench_results", metavar="DIR", help="folder for bench_trajectory.json")
    add_results_args(ap, "bench-trajectory")
    args = ap.parse_args(argv)
    n, repeat = args.n, args.repeat
    bfc = default_calibration().event.body_from_cam
    t_us = np.linspace(0.0, 20e6, n)
    rv = np.random.default_rng(0).normal(0, 0.3, (n, 3))

    def baseline():
        T = np.zeros((n, 4, 4))
        T[:, :3, :3] = Rotation.from_rotvec(rv).as_matrix()
        T[:, :3, 3] = rv
        T[:, 3, 3] = 1

    tb = _best(baseline, repeat)
    rows = {"baseline_rotvec_s": tb, "n": n, "kinds": {}}
    print(f"{n:,} times; baseline (SciPy rotvec -> 4x4): {tb * 1e3:.1f} ms")
    print(f"{'kind':<18}{'pose ms':>10}{'twist ms':>10}{'both ms':>10}{'both / baseline':>18}")
    for kind in ("translation-z", "translation-xyz", "rotation", "dynamic"):
        tr = make_trajectory(TrajectoryConfig(kind=kind), 20.0, np.random.default_rng(0), bfc)
        tp = _best(lambda: tr.pose(t_us), repeat)
        tt = _best(lambda: tr.twist(t_us), repeat)
        tboth = _best(lambda: tr.pose_twist(t_us), repeat)
        rows["kinds"][kind] = {"pose_s": tp, "twist_s": tt, "pose_twist_s": tboth, "ratio_to_baseline": tboth / tb}
        print(f"{kind:<18}{tp * 1e3:>10.1f}{tt * 1e3:>10.1f}{tboth * 1e3:>10.1f}{tboth / tb:>18.1f}")
    write_json(args.out, "bench_trajectory.json", rows)
    write_results_if_asked(args, ap.prog, argv, "bench-trajectory", results_markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
