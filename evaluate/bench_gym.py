"""Benchmark of the gymnasium environments: replay and live steps per second.

Run ``python -m evaluate.bench_gym [--quick]`` (``python -m evaluate.bench`` runs it too). Figures, each
with a baseline measured in the same run:

* ``Replay-v0``: steps per second through a generated sequence (the static scenario on the analytic wall,
  low sensitivity, 25 ms windows, "no estimate" actions), against reading the same windows with
  :meth:`evlc_sim.Sequence.iter_events` alone (the ratio is the env's overhead: packing, labels, boxes, GT);
* ``Active-v0`` at 320x180 and at 1280x720: steps per second of live episodes (analytic wall, a random
  bounded twist every step), against the bare :class:`evlc_sim.SequenceGenerator` stepped on the same kind
  of twist-integrated trajectory (the ratio is the env's overhead: decoding, packing, boxes, GT).

Steps of 25 ms: ``steps/s x 0.025`` is the multiple of real time.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from evaluate._report import add_results_args, markdown_table, write_json, write_results_if_asked

WINDOW_S = 0.025


def _replay(duration_s: float) -> dict:
    import gymnasium

    import evlc_sim.gym  # noqa: F401
    from evlc_sim import Sequence, resolve_config, write_sequence
    from evlc_sim.gym import pose_action

    with tempfile.TemporaryDirectory(prefix="evlc_bench_gym_") as d:
        path = Path(d) / "wall"
        write_sequence(resolve_config("static", "low", 1200.0, duration_s, 0,
                                      overrides=["scene.backend=analytic"]), path)
        env = gymnasium.make("evlc_sim/Replay-v0", sequence=str(path))
        env.reset(seed=0)
        none = pose_action(None)
        t0 = time.perf_counter()
        env.reset(seed=0)
        n = 0
        while True:
            n += 1
            if env.step(none)[2]:
                break
        t_env = time.perf_counter() - t0
        env.close()
        with Sequence.open(path) as seq:
            t0 = time.perf_counter()
            m = sum(1 for _ in seq.iter_events(int(WINDOW_S * 1e6)))
            t_read = time.perf_counter() - t0
    return {"steps": n, "steps_per_s": n / t_env, "read_windows_per_s": m / t_read,
            "env_vs_read": (n / t_env) / (m / t_read), "x_real_time": n / t_env * WINDOW_S}


def _live(width: int, height: int, steps: int) -> dict:
    import gymnasium

    import evlc_sim.gym  # noqa: F401
    from evlc_sim import SequenceGenerator
    from evlc_sim.gym import TwistTrajectory

    env = gymnasium.make("evlc_sim/Active-v0", width=width, height=height, episode_s=(steps + 1) * WINDOW_S)
    acts = np.random.default_rng(0).uniform(-0.2, 0.2, (steps, 6)).astype(np.float32)
    env.reset(seed=0)
    env.step(acts[0])  # compile and warm
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    t_env = time.perf_counter() - t0
    u = env.unwrapped
    traj = TwistTrajectory(u.start_T_world_cam, u.camera.body_from_cam)
    gen = SequenceGenerator(u.seq_config, traj)
    t0 = time.perf_counter()
    for a in acts:
        traj.set_twist(gen.t_us, a[:3] * u.config.max_angular_rad_s, a[3:] * u.config.max_linear_m_s)
        gen.step(gen.t_us + u.config.window_us)
    t_gen = time.perf_counter() - t0
    gen.close()
    env.close()
    return {"width": width, "height": height, "steps": steps, "steps_per_s": steps / t_env,
            "generator_steps_per_s": steps / t_gen, "env_vs_generator": t_gen / t_env,
            "x_real_time": steps / t_env * WINDOW_S}


def bench_gym(quick: bool = False) -> dict:
    """Replay and live steps per second (see the module docstring)."""
    n = 8 if quick else 40
    return {"replay": _replay(0.3 if quick else 1.0),
            "live_320x180": _live(320, 180, n),
            "live_1280x720": _live(1280, 720, n // 2)}


def gym_rows(res: dict) -> list[list[str]]:
    """``[figure, value, baseline]`` rows of a run (the printed table and ``docs/results.md``)."""
    r = res["replay"]
    rows = [["Replay-v0 steps (25 ms windows)", f"{r['steps_per_s']:.1f} steps/s",
             f"reading the windows alone {r['read_windows_per_s']:.0f} /s, ratio {r['env_vs_read']:.2f}; "
             f"{r['x_real_time']:.2f}x real time"]]
    for key in ("live_320x180", "live_1280x720"):
        s = res[key]
        rows.append([f"Active-v0 steps, {s['width']}x{s['height']}", f"{s['steps_per_s']:.1f} steps/s",
                     f"bare generator {s['generator_steps_per_s']:.1f} /s, "
                     f"ratio {s['env_vs_generator']:.2f}; "
                     f"{s['x_real_time']:.2f}x real time"])
    return rows


def print_gym_rows(res: dict, width: int) -> None:
    """One row per figure, in the table format of ``evaluate.bench``."""
    for fig, value, base in gym_rows(res):
        print(f"{fig:<{width}}{value:>16}  {base}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evaluate.bench_gym", description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short runs (about half a minute)")
    ap.add_argument("--out", default="bench_results", metavar="DIR", help="folder for bench_gym.json")
    add_results_args(ap, "bench-gym")
    args = ap.parse_args(argv)
    res = bench_gym(args.quick)
    print(f"\n{'figure':<44}{'value':>16}  {'baseline / ratio':<40}")
    print_gym_rows(res, 44)
    print()
    write_json(args.out, "bench_gym.json", res)
    write_results_if_asked(args, ap.prog, argv, "bench-gym",
                           markdown_table(["figure", "value", "baseline in the same run"], gym_rows(res)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
