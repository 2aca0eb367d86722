"""Benchmarks of the localization pipeline, each with a baseline measured in the same run.

Run ``python -m evaluate.bench_pipeline [--quick] [--out DIR]``. It prints a table and writes
``bench_pipeline.json``:

* **decoder**: events/s of the time-map decoder on one core against a plain NumPy pass that reads the
  same four field arrays once, and as a multiple of real time for the paper's event-rate profiles
  (mean rates of its dataset table);
* **CMax**: wall time per 25 ms window of the 2-DOF flow and 3-DOF rotation estimates, for the events
  a 25 ms window holds at each profile's rate (synthetic edge events with a known motion that changes
  slowly from window to window, so the warm start is exercised as in a sequence), against the 25 ms
  real-time budget, with the estimation error;
* **pipeline**: ``localize_sequence`` with and without CMax on a sequence at the busiest profile's rate
  (about 8 Mev/s): the LED events of a moving synthetic sequence plus scene-edge events of world points
  projected along its ground-truth trajectory, as a multiple of real time.

Timings on a shared machine are noisy; every figure is the best of a few repeats, and the pipeline is
also timed by the process's CPU time (one thread), which other jobs on the machine disturb less.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from evaluate._report import add_results_args, fmt, markdown_table, write_json, write_results_if_asked
from evaluate.bench import PROFILES_MEV_S, _best, bench_decoder, decoder_rows, make_stream, print_decoder_rows

WINDOW_US = 25_000


def _edge_window(rng, cam, n, warp, theta):
    """Events of one 25 ms window of static edge features under a known motion (theta per window)."""
    from evlc_sim.geometry import exp_so3

    t = np.sort(rng.integers(0, WINDOW_US, n)).astype(np.int64)
    s = (t - WINDOW_US / 2) / WINDOW_US
    n_feat = 400
    if warp == "flow":
        fx, fy = rng.uniform(60, cam.width - 60, n_feat), rng.uniform(60, cam.height - 60, n_feat)
        k = rng.integers(0, n_feat, n)
        uv = np.stack([fx[k] + s * theta[0], fy[k] + s * theta[1]], 1)
    else:
        B = np.stack([rng.uniform(-0.33, 0.33, n_feat), rng.uniform(-0.18, 0.18, n_feat), np.ones(n_feat)], 1)
        k = rng.integers(0, n_feat, n)
        # bin the rotation per 100 us (the events' own time resolution is 1 us; this is generation only)
        b = np.empty((n, 3))
        bins = (t // 100).astype(np.int64)
        for bn in np.unique(bins):
            m = bins == bn
            R = exp_so3(((bn * 100 + 50) - WINDOW_US / 2) / WINDOW_US * np.asarray(theta))
            b[m] = B[k[m]] @ R  # R^T b_ref
        uv = cam.project(b)
    uv = np.clip(np.round(uv + rng.normal(0, 0.3, uv.shape)), 0, [cam.width - 1, cam.height - 1])
    return uv[:, 0].astype(np.uint16), uv[:, 1].astype(np.uint16), t


def bench_cmax(n_windows: int) -> dict:
    from evlc_sim.calibration import default_calibration
    from evlc_sim.pipeline.cmax import CMaxConfig, ContrastMaximizer

    cam = default_calibration().event
    rng = np.random.default_rng(0)
    out = {}
    for warp, theta0 in (("flow", np.array([-10.0, 6.25])), ("rotation", np.array([0.6, -0.4, 1.2]) * 0.025)):
        out[warp] = {}
        for prof, rate in PROFILES_MEV_S.items():
            n = int(rate * 1e6 * WINDOW_US * 1e-6)
            cm = ContrastMaximizer(cam, CMaxConfig(warp))
            wins = []
            for w in range(n_windows):
                theta = theta0 * (1 + 0.1 * np.sin(w / 3))
                wins.append((theta, _edge_window(rng, cam, max(n, 200), warp, theta)))
            cm.estimate(*wins[0][1], 0, WINDOW_US)  # compile / load
            cm.reset()
            ms, err = [], []
            for theta, (x, y, t) in wins:
                r = cm.estimate(x, y, t, 0, WINDOW_US)
                ms.append(r.wall_ms)
                err.append(float(np.abs(r.theta - theta).max()))
            med = float(np.median(ms))
            out[warp][prof] = {"events_per_window": n, "events_used": min(max(n, 200), cm.cfg.max_events),
                               "ms_per_window_median": med, "ms_per_window_p90": float(np.percentile(ms, 90)),
                               "budget_ms": WINDOW_US / 1000, "x_real_time": (WINDOW_US / 1000) / med,
                               "max_abs_error_median": float(np.median(err)),
                               "error_unit": "px/window" if warp == "flow" else "rad/window"}
    return out


def build_busy_sequence(out: Path, rate_mev_s: float, duration_s: float, seed: int = 0) -> dict:
    """A moving sequence at ``rate_mev_s``: LED events of a rotation sequence plus projected scene edges."""
    import shutil

    from evlc_sim.events import EVENT_DTYPE
    from evlc_sim.io import layout
    from evlc_sim.io.events_h5 import EventsWriter
    from evlc_sim.io.sequence import Sequence
    from evlc_sim.synth.moving import write_moving_sequence

    base = out.with_name(out.name + "-leds")
    write_moving_sequence(base, "rotation", "medium", 1200, duration_s, seed)
    rng = np.random.default_rng(seed)
    with Sequence.open(base) as seq:
        cam = seq.calibration.event
        led = seq.events.read(0, seq.events.n_events)
        trig = seq.triggers
        t_end = int(duration_s * 1e6)
        n_edge = max(int(rate_mev_s * 1e6 * duration_s) - len(led), 0)
        # world points on the wall plane y = 0 around the board (edges of posters, frames, ...)
        n_feat = 3000
        P = np.stack([rng.uniform(-1.4, 1.4, n_feat), np.zeros(n_feat), rng.uniform(0.7, 2.3, n_feat)], 1)
        n_edge = int(n_edge * 1.5)  # some leave the view while the camera turns
        t = np.sort(rng.integers(0, t_end, n_edge)).astype(np.int64)
        k = rng.integers(0, n_feat, n_edge)
        xs = np.empty(n_edge)
        ys = np.empty(n_edge)
        step = 500  # us: camera pose per 0.5 ms block of events
        blocks = t // step
        starts = np.searchsorted(blocks, np.arange(t_end // step + 1))
        T = seq.gt_camera_pose(np.arange(t_end // step + 1) * step + step // 2)
        for b in range(len(starts) - 1):
            i0, i1 = starts[b], starts[b + 1]
            if i1 <= i0:
                continue
            pc = (P[k[i0:i1]] - T[b][:3, 3]) @ T[b][:3, :3]
            uv = cam.project(pc)
            xs[i0:i1], ys[i0:i1] = uv[:, 0], uv[:, 1]
        ok = np.isfinite(xs) & (xs >= 0) & (xs <= cam.width - 1) & (ys >= 0) & (ys <= cam.height - 1)
        edge = np.empty(int(ok.sum()), EVENT_DTYPE)
        edge["x"] = np.round(xs[ok])
        edge["y"] = np.round(ys[ok])
        edge["t"] = t[ok]
        edge["p"] = rng.integers(0, 2, len(edge))
        allev = np.concatenate([led, edge])
        allev = allev[np.argsort(allev["t"], kind="stable")]
    if out.exists():
        shutil.rmtree(out)
    shutil.copytree(base, out)
    shutil.rmtree(base)
    (out / layout.EVENTS).unlink()
    with EventsWriter(out / layout.EVENTS, cam.width, cam.height) as w:
        for part in np.array_split(allev, max(1, len(allev) // 1_000_000)):
            w.append(part)
        w.append_triggers(*trig)
        w.close(t_end)
    return {"events": len(allev), "led_events": len(led), "edge_events": len(edge),
            "rate_mev_s": len(allev) / duration_s / 1e6}


def bench_pipeline(duration_s: float, repeat: int) -> dict:
    from evlc_sim.io.sequence import Sequence
    from evlc_sim.pipeline.localize import LocalizeConfig, decoder_config_for, localize_sequence

    rate = PROFILES_MEV_S["rotation-high (busiest)"]
    res: dict = {}
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "busy"
        res["sequence"] = build_busy_sequence(path, rate, duration_s)
        with Sequence.open(path) as seq:
            for method in ("baseline", "cmax"):
                cfg = LocalizeConfig(decoder=decoder_config_for(seq), method=method, warp="rotation")
                out = [None]
                cpu = [np.inf]

                def run():
                    c0 = time.process_time()
                    out[0] = localize_sequence(seq, cfg)
                    cpu[0] = min(cpu[0], time.process_time() - c0)

                wall = _best(run, repeat)
                s = out[0]["summary"]
                res[method] = {"wall_s": wall, "x_real_time": duration_s / wall, "cpu_s": cpu[0],
                               "x_real_time_cpu": duration_s / cpu[0],
                               "events_mev_s": s["events"] / wall / 1e6,
                               "cmax_ms_per_window": s["cmax_ms_per_window"],
                               "detection_rate": s["detection_rate"], "error_m_median": s["error_m"]["median"],
                               "frames_with_pose": s["frames_with_pose"], "frames": s["frames"]}
    return res


def results_markdown(results: dict) -> str:
    """The ``docs/results.md`` table of a run: decoder, CMax per window and profile, the whole pipeline."""
    rows = decoder_rows(results["decoder"])
    for warp, profs in results["cmax"].items():
        for prof, r in profs.items():
            rows.append([(f"CMax {warp}, 25 ms window of {prof} ({r['events_per_window']:,} events, "
                          f"{r['events_used']:,} used)"), f"{r['ms_per_window_median']:.1f} ms",
                         (f"{r['x_real_time']:.1f}x real time; "
                          f"error {r['max_abs_error_median']:.2g} {r['error_unit']}")])
    p = results["pipeline"]
    q = p["sequence"]
    for m in ("baseline", "cmax"):
        r = p[m]
        rows.append([f"whole pipeline, {m}, busy rotation sequence ({q['rate_mev_s']:.2f} Mev/s)",
                     f"{r['x_real_time']:.2f}x real time ({r['x_real_time_cpu']:.2f}x by CPU time)",
                     (f"DR {fmt(r['detection_rate'], '.2f')}, median position error "
                      f"{fmt(r['error_m_median'])} m")])
    return markdown_table(["figure", "value", "baseline in the same run"], rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evaluate.bench_pipeline", description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small sizes")
    ap.add_argument("--out", default="bench_results", metavar="DIR", help="folder for bench_pipeline.json")
    add_results_args(ap, "bench-pipeline")
    args = ap.parse_args(argv)
    n = 2_000_000 if args.quick else 20_000_000
    repeat = 2 if args.quick else 3
    print(f"building a {n / 1e6:.0f} M-event stream ...", flush=True)
    ev = make_stream(n)
    results = {
        "machine": {"python": platform.python_version(), "cpu_count": os.cpu_count(), "platform": platform.platform()},
        "decoder": bench_decoder(ev, repeat),
    }
    print("CMax windows ...", flush=True)
    results["cmax"] = bench_cmax(8 if args.quick else 20)
    print("pipeline on a busy sequence ...", flush=True)
    results["pipeline"] = bench_pipeline(0.5 if args.quick else 3.0, 1 if args.quick else 3)
    print_decoder_rows(results["decoder"], 52)
    for warp, profs in results["cmax"].items():
        for prof, r in profs.items():
            print(f"{'CMax ' + warp + ', ' + prof:<52}{r['ms_per_window_median']:>10.1f} ms  "
                  f"per 25 ms window ({r['events_per_window']:,} events, {r['events_used']:,} used), "
                  f"{r['x_real_time']:.1f}x real time, error {r['max_abs_error_median']:.3g} {r['error_unit']}")
    p = results["pipeline"]
    print(f"{'busy sequence':<52}{p['sequence']['rate_mev_s']:>10.2f} Mev/s "
          f"({p['sequence']['edge_events']:,} edge + {p['sequence']['led_events']:,} LED events)")
    for m in ("baseline", "cmax"):
        r = p[m]
        print(f"{'pipeline ' + m:<52}{r['x_real_time']:>12.2f} x  real time wall, {r['x_real_time_cpu']:.2f}x by CPU time "
              f"({r['events_mev_s']:.1f} Mev/s processed); "
              f"DR {r['detection_rate']:.3f}, median error {r['error_m_median']}")
    print()
    write_json(args.out, "bench_pipeline.json", results)
    write_results_if_asked(args, ap.prog, argv, "bench-pipeline", results_markdown(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
