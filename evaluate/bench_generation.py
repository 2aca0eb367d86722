"""Generation benchmark: simulated seconds per wall second of a full 1280x720 sequence, by stage.

Run ``python -m evaluate.bench_generation [--duration S] [--scenario dynamic] [--sensitivity medium]
[--out DIR]``. It writes one sequence with the real writer (events, frames video, annotations) and reports
simulated seconds per wall second, the CPU seconds of all threads, and the share of the wall time that
the main thread spends in

* **rendering**: MuJoCo keyframes of the event camera (value + depth, software OpenGL);
* **scene samples**: the changed pixels of each keyframe interval at their samples (depth-based warping,
  ``evlc_sim.scene.sampling``);
* **events**: the sensor model (the pixel-major scene pass of each keyframe interval and the LED pixels of
  every sample interval, one per-pixel state);
* **LED geometry**: LED projection, occlusion test, footprints and annotation boxes of every sample
  interval;
* **waiting for frames**: the frame camera (render, motion blur, noise) runs in a worker thread, ahead;
  this is the main thread's wait for it (the worker's own time is shown apart);
* **other**: noise model, readout, HDF5 and video writing, renderer and sensor set-up.

The baseline measured in the same run is the static scenario at the same sensitivity and length (one
render; LED events only), so the ratio shows what the moving scene costs. Goal of the scenario issue:
>= 0.2x real time for dynamic-medium. Timings are noisy on a shared machine.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

from evaluate._report import add_results_args, markdown_table, write_json, write_results_if_asked


def run(scenario: str, sensitivity: str, lux: float, duration_s: float, seed: int = 0) -> dict:
    """Generate one sequence into a temporary folder; return its summary with the stage breakdown."""
    from evlc_sim import resolve_config, write_sequence

    cfg = resolve_config(scenario, sensitivity, lux, duration_s, seed)
    with tempfile.TemporaryDirectory() as d:
        t0, c0 = time.perf_counter(), time.process_time()
        s = write_sequence(cfg, Path(d) / "seq")
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    samp = s.get("scene_sampling", {})
    tim = s.get("timing_s", {})
    stages = {
        "rendering": samp.get("render_s", 0.0),
        "scene samples": samp.get("warp_s", 0.0),
        "events": tim.get("sensor_s", 0.0),
        "LED geometry": tim.get("led_geometry_s", 0.0),
        "waiting for frames": tim.get("frames_s", 0.0),
    }
    stages["other"] = max(wall - sum(stages.values()), 0.0)
    return {
        "scenario": scenario, "sensitivity": sensitivity, "lux": lux, "duration_s": duration_s,
        "wall_s": wall, "cpu_s_all_threads": cpu, "sim_s_per_wall_s": duration_s / wall,
        "frame_worker_s": samp.get("frame_render_s", 0.0), "events": s["events"],
        "event_rate_mev_s": s["event_rate_mev_s"], "events_by_source": s["events_by_source"],
        "keyframes": samp.get("keyframes", 0), "samples": samp.get("samples", 0),
        "warped_pixels": samp.get("warped_pixels", 0), "frames": s["frames"],
        "annotation_boxes": s["annotation_boxes"],
        "stages_s": stages, "stage_share": {k: v / wall for k, v in stages.items()},
    }


def results_markdown(res: dict, base: dict) -> str:
    """The ``docs/results.md`` table of a run: speed, CPU, what was made, the main thread's shares."""
    name = f"{res['scenario']}-{res['sensitivity']}, {res['lux']:g} lux, {res['duration_s']:g} s"
    rows = [
        [f"generation, {name}",
         f"{res['sim_s_per_wall_s']:.3f} sim s per wall s ({res['wall_s']:.1f} s wall)",
         (f"static-{base['sensitivity']}, same length: {base['sim_s_per_wall_s']:.3f} "
          f"(ratio {res['sim_s_per_wall_s'] / base['sim_s_per_wall_s']:.3f}); goal >= 0.2")],
        ["CPU of all threads",
         f"{res['cpu_s_all_threads']:.1f} s ({res['cpu_s_all_threads'] / res['wall_s']:.2f} cores busy)", ""],
        ["made", (f"{res['keyframes']} keyframes, {res['samples']} scene samples, {res['frames']} frames, "
                  f"{res['events'] / 1e6:.2f} M events ({res['event_rate_mev_s']:.2f} Mev/s)"), ""],
        ["frame-camera worker (render, blur, noise; in parallel)", f"{res['frame_worker_s']:.2f} s", ""],
    ]
    for k, v in res["stages_s"].items():
        rows.append([f"main thread: {k}", f"{v:.2f} s ({100 * res['stage_share'][k]:.0f} % of the wall time)", ""])
    return markdown_table(["figure", "value", "baseline in the same run"], rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evaluate.bench_generation", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="dynamic")
    ap.add_argument("--sensitivity", default="medium")
    ap.add_argument("--lux", type=float, default=1200.0)
    ap.add_argument("--duration", type=float, default=0.25, metavar="S")
    ap.add_argument("--out", default="bench_results")
    add_results_args(ap, "bench-generation")
    args = ap.parse_args(argv)
    # Warm-up (numba compilation, GL context) on a very short sequence, not timed.
    run(args.scenario, args.sensitivity, args.lux, 0.005)
    res = run(args.scenario, args.sensitivity, args.lux, args.duration)
    base = run("static", args.sensitivity, args.lux, args.duration)
    print(f"{args.scenario}-{args.sensitivity}, {args.lux:g} lux, 1280x720, {args.duration:g} s simulated "
          f"({platform.processor() or platform.machine()}, shared machine: noisy)")
    print(f"  {res['sim_s_per_wall_s']:.4f} sim s per wall s ({res['wall_s']:.1f} s wall), "
          f"{res['events']:,} events ({res['event_rate_mev_s']:.2f} Mev/s), {res['keyframes']} keyframes, "
          f"{res['samples']} scene samples, {res['frames']} frames")
    print(f"  baseline static-{args.sensitivity}: {base['sim_s_per_wall_s']:.3f} sim s per wall s "
          f"(ratio {res['sim_s_per_wall_s'] / base['sim_s_per_wall_s']:.3f}); goal >= 0.2")
    print(f"  CPU of all threads {res['cpu_s_all_threads']:.1f} s ({res['cpu_s_all_threads'] / res['wall_s']:.2f} "
          f"cores busy); frame-camera worker (render, blur, noise; in parallel) {res['frame_worker_s']:.2f} s")
    print(f"  {'main thread':<19} {'wall s':>8} {'share':>7}")
    for k, v in res["stages_s"].items():
        print(f"  {k:<19} {v:>8.2f} {100 * res['stage_share'][k]:>6.1f}%")
    write_json(args.out, "bench_generation.json", {"run": res, "baseline_static": base})
    write_results_if_asked(args, ap.prog, argv, "bench-generation", results_markdown(res, base))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
