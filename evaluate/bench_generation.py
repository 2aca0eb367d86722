"""Generation benchmark: simulated seconds per wall second of a full 1280x720 sequence, by stage.

Run ``python -m evaluate.bench_generation [--duration S] [--scenario dynamic] [--sensitivity medium]
[--out DIR]``. It writes one sequence with the real writer (events, frames video, annotations) and reports
simulated seconds per wall second, and the share of the wall time spent in

* **rendering**: MuJoCo keyframes of the event camera (value + depth) and the frame camera's renders;
* **scene samples**: depth-warping the intermediate scene samples (``evlc_sim.scene_events``);
* **events**: the sensor model (LED and scene-edge crossings in one per-pixel state);
* **LED geometry**: LED projection, occlusion test and footprints at every sample;
* **frames**: motion blur, noise and 8-bit quantisation of the Basler frames (rendering excluded);
* **other**: noise model, readout, HDF5 and video writing, annotations.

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

from evaluate._report import write_json


def run(scenario: str, sensitivity: str, lux: float, duration_s: float, seed: int = 0) -> dict:
    """Generate one sequence into a temporary folder; return its summary with the stage breakdown."""
    from evlc_sim.generate import resolve_config, write_sequence

    cfg = resolve_config(scenario, sensitivity, lux, duration_s, seed)
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        s = write_sequence(cfg, Path(d) / "seq")
        wall = time.perf_counter() - t0
    samp = s.get("scene_sampling", {})
    tim = s.get("timing_s", {})
    frame_render = samp.get("frame_render_s", 0.0)
    stages = {
        "rendering": samp.get("render_s", 0.0) + frame_render,
        "scene samples": samp.get("warp_s", 0.0),
        "events": tim.get("sensor_s", 0.0),
        "LED geometry": tim.get("led_geometry_s", 0.0),
        "frames": max(tim.get("frames_s", 0.0) - frame_render, 0.0),
    }
    stages["other"] = max(wall - sum(stages.values()), 0.0)
    return {
        "scenario": scenario, "sensitivity": sensitivity, "lux": lux, "duration_s": duration_s,
        "wall_s": wall, "sim_s_per_wall_s": duration_s / wall, "events": s["events"],
        "event_rate_mev_s": s["event_rate_mev_s"], "events_by_source": s["events_by_source"],
        "keyframes": samp.get("keyframes", 0), "samples": samp.get("samples", 0),
        "warped_pixels": samp.get("warped_pixels", 0), "frames": s["frames"],
        "annotation_boxes": s["annotation_boxes"],
        "stages_s": stages, "stage_share": {k: v / wall for k, v in stages.items()},
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evaluate.bench_generation", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="dynamic")
    ap.add_argument("--sensitivity", default="medium")
    ap.add_argument("--lux", type=float, default=1200.0)
    ap.add_argument("--duration", type=float, default=0.25, metavar="S")
    ap.add_argument("--out", default="bench_results")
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
    print(f"  {'stage':<14} {'wall s':>8} {'share':>7}")
    for k, v in res["stages_s"].items():
        print(f"  {k:<14} {v:>8.2f} {100 * res['stage_share'][k]:>6.1f}%")
    write_json(args.out, "bench_generation.json", {"run": res, "baseline_static": base})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
