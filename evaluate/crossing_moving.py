"""The ``fast`` crossing mode against ``exact`` on rendered moving scenes: the bound of issue 18.

Run ``python -m evaluate.crossing_moving [--duration 0.1] [--cases rotation:medium dynamic:medium]
[--results]``. Each case generates the same config and seed twice (MuJoCo scene, frame camera off: it
does not touch the events), once per ``sensor.crossing`` mode, and prints the three statistics of
:func:`evlc_sim.sim.crossing_agreement.crossing_agreement` (>= 99.9 % identical in pixel, polarity and
microsecond; no event moved by more than 1 us; per-pixel counts within one event per pixel per second),
and each mode's synthesis time (thread CPU time of the generator's steps: rendering included, so the
ratio says little about the LED kernel). ``tests/test_crossing_fast.py`` checks the static cases.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from evaluate._report import add_results_args, markdown_table, write_json, write_results_if_asked


def generate(scenario: str, sens: str, duration_s: float, crossing: str, seed: int = 1) -> tuple[np.ndarray, float, int]:
    """Events of one rendered sequence (frames off), its steps' CPU time (s) and the sensor width."""
    from evlc_sim import SequenceGenerator, resolve_config

    cfg = resolve_config(scenario, sens, None, duration_s, seed,
                         overrides=[f"sensor.crossing={crossing}", "frame_camera.enabled=false"])
    parts = []
    with SequenceGenerator(cfg) as g:
        c0 = time.process_time()
        while not g.done:
            parts.append(g.step().events)
        cpu = time.process_time() - c0
    return np.concatenate(parts), cpu, cfg.sensor.width


def study(cases: list[tuple[str, str]], duration_s: float) -> dict:
    """Agreement and CPU time of both modes on each (scenario, sensitivity)."""
    from evlc_sim.sim.crossing_agreement import crossing_agreement

    res = {}
    for scen, sens in cases:
        exact, cpu_e, width = generate(scen, sens, duration_s, "exact")
        fast, cpu_f, _ = generate(scen, sens, duration_s, "fast")
        a = crossing_agreement(exact, fast, width, duration_s)
        res[f"{scen}-{sens}"] = {"events_exact": a.n_exact, "events_fast": a.n_fast,
                                 "identical_frac": a.identical_frac, "max_shift_us": a.max_shift_us,
                                 "max_count_diff_per_px": a.max_count_diff, "meets_bound": a.meets_bound,
                                 "cpu_s_exact": cpu_e, "cpu_s_fast": cpu_f, "duration_s": duration_s}
    return res


def rows(res: dict) -> list[list[str]]:
    """Table rows (case, agreement, CPU times)."""
    out = []
    for name, r in res.items():
        out.append([f"{name}, {r['duration_s']:g} s rendered", f"{r['events_exact']:,} / {r['events_fast']:,}",
                    (f"{100 * r['identical_frac']:.4f} % identical, max shift {r['max_shift_us']} us, max count "
                     f"diff {r['max_count_diff_per_px']} /px ({'meets' if r['meets_bound'] else 'misses'} the "
                     "bound)"),
                    f"{r['cpu_s_exact']:.1f} / {r['cpu_s_fast']:.1f}"])
    return out


def main(argv: list[str] | None = None) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    ap = argparse.ArgumentParser(prog="python -m evaluate.crossing_moving", description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=0.1, help="seconds per sequence (default 0.1)")
    ap.add_argument("--cases", nargs="+", default=["rotation:medium", "dynamic:medium"],
                    help="scenario:sensitivity pairs (default rotation:medium dynamic:medium)")
    ap.add_argument("--out", default=None, help="directory for crossing_moving.json")
    add_results_args(ap, "crossing-moving")
    args = ap.parse_args(argv)
    cases = [tuple(c.split(":", 1)) for c in args.cases]
    res = study(cases, args.duration)
    head = ["case", "events exact / fast", "agreement", "CPU s exact / fast (rendering included)"]
    table = markdown_table(head, rows(res))
    print(table)
    if args.out:
        write_json(args.out, "crossing_moving.json", res)
    write_results_if_asked(args, ap.prog, argv, "crossing-moving", table)


if __name__ == "__main__":
    main()
