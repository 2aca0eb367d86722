"""Streaming benchmark: peak memory of reading, decoding and converting a sequence far larger than a window.

Run ``python -m evaluate.stream [--events 200e6] [--dir /tmp/evlc-stream] [--raw] [--keep]``. It writes a
synthetic sequence of ``--events`` events (a generated static-high half second, tiled in time: real LED
structure, written window by window through :class:`EventsWriter`, so the writer itself streams), then runs
each step in its own process and reports that process's peak resident memory (``ru_maxrss``) against the
limit (3 GB):

* ``write``: the fast synthetic writer;
* ``info``: ``evlc-sim info`` on the folder;
* ``decode``: :class:`evlc_sim.pipeline.decoder.TimeMapDecoder` over every 25 ms window of the sequence;
* ``localize``: ``evlc-sim localize`` (decoding, detection and SQPnP at every frame; no GT, so no errors);
* with ``--raw``: ``evlc-sim convert`` to EVT 3.0, and ``evlc-sim info`` on a RAW-only folder (which
  decodes the whole file once to build its index);
* with ``--generate-s S``: the real generator (``evlc-sim generate --raw``, static scenario, high
  sensitivity) for S seconds, whose memory must not grow with the duration.

The folder is deleted at the end unless ``--keep``. Figures go to ``stream.json`` in ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from evaluate._report import add_results_args, markdown_table, write_results_if_asked

LIMIT_GB = 3.0

_WRITE = r"""
import sys, numpy as np
from pathlib import Path
from evlc_sim import SequenceGenerator, resolve_config
from evlc_sim.io.events_h5 import EventsWriter
from evlc_sim.io.writer import write_led_map
n_target, folder = int(float(sys.argv[1])), Path(sys.argv[2])
g = SequenceGenerator(resolve_config("static", "high", 1200, 0.5, 0))
base = np.concatenate([g.step().events for _ in range(int(np.ceil(g.t_end_us / g.cfg.window_us)))])
period = 500_000
(folder / "prophesee0").mkdir(parents=True)
(folder / "references").mkdir()
write_led_map(folder / "references" / "leds.json", {l.led_id: np.asarray(l.position) for l in g.scene.leds})
from evlc_sim.config import write_yaml
write_yaml(folder / "calibration.yaml", g.calibration.to_dict())
n = 0
k = 0
with EventsWriter(folder / "prophesee0" / "events.hdf5", 1280, 720, gzip_level=1, writer="evlc-sim stream") as w:
    while n < n_target:
        part = base[: n_target - n].copy()
        part["t"] += k * period
        w.append(part)
        n += len(part)
        k += 1
    t_end = k * period
    on = np.arange(0, t_end, 1e6 / 120).astype(np.int64)
    t = np.sort(np.concatenate([on, on + 4167]))
    w.append_triggers(t, np.isin(t, on).astype(np.uint8))
    w.close(t_end)
print(f"events {n} duration_s {t_end / 1e6}")
"""

_DECODE = r"""
import sys, time, numpy as np
from evlc_sim.pipeline.decoder import TimeMapDecoder
from evlc_sim.io.sequence import Sequence
t0 = time.perf_counter()
ids = 0
n = 0
with Sequence.open(sys.argv[1]) as seq:
    cam = seq.calibration.event
    dec = TimeMapDecoder(cam.width, cam.height)
    out = np.empty(4_000_000, np.int64)
    for _, _, ev in seq.iter_events(25_000):
        if len(out) < len(ev):
            out = np.empty(len(ev), np.int64)
        r = dec.decode(ev, out[: len(ev)])
        ids += int(np.count_nonzero(r >= 0))
        n += len(ev)
print(f"events {n} decoded_ids {ids} wall_s {time.perf_counter() - t0:.1f}")
"""


def _measure(cmd: list[str]) -> tuple[float, float, str]:
    """Run ``cmd`` in a child; return (peak RSS in GB, wall seconds, last stdout line)."""
    wrapper = ("import resource, subprocess, sys\n"
               "r = subprocess.run(sys.argv[1:], capture_output=True, text=True)\n"
               "sys.stderr.write(r.stderr[-2000:])\n"
               "print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
               "lines = r.stdout.strip().splitlines() or ['']\n"
               "print(next((l for l in lines if l.startswith('events')), lines[-1]))\n")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", wrapper, *cmd], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    lines = r.stdout.strip().splitlines()
    if r.returncode != 0 or len(lines) < 2 or lines[0].split()[0] != "0":
        raise SystemExit(f"step failed: {' '.join(cmd)}\n{r.stdout}\n{r.stderr[-2000:]}")
    return int(lines[0].split()[1]) / 1024 ** 2, wall, lines[1]


def results_markdown(rows: list[tuple[str, float, float, str]], n_events: float) -> str:
    """The ``docs/results.md`` table of a run: peak RSS and wall time of each step against the limit."""
    head = [f"step ({n_events / 1e6:.0f} M events)", "peak RSS", "wall", f"limit {LIMIT_GB:g} GB"]
    return markdown_table(head, [(name, f"{rss:.2f} GB", f"{wall:.0f} s", "ok" if rss < LIMIT_GB else "OVER")
                                 for name, rss, wall, _ in rows])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evaluate.stream", description=__doc__.split("\n\n")[0])
    ap.add_argument("--events", type=float, default=200e6, help="events in the sequence (default: 200e6)")
    ap.add_argument("--dir", default="/tmp/evlc-stream", metavar="DIR", help="scratch folder (deleted after)")
    ap.add_argument("--raw", action="store_true", help="also convert to EVT 3.0 and index the RAW file")
    ap.add_argument("--keep", action="store_true", help="keep the scratch folder")
    ap.add_argument("--generate-s", type=float, default=0.0, metavar="S",
                    help="also run the real generator (static, high sensitivity) for S seconds (default: off)")
    ap.add_argument("--out", default="bench_results", metavar="DIR", help="folder for stream.json")
    add_results_args(ap, "stream-<events>M")
    args = ap.parse_args(argv)
    scratch = Path(args.dir)
    if scratch.exists():
        shutil.rmtree(scratch)
    seq = scratch / "seq"
    cli = [sys.executable, "-m", "evlc_sim"]
    rows = []
    try:
        print(f"writing a {args.events / 1e6:.0f} M-event sequence to {seq} ...", flush=True)
        rss, wall, line = _measure([sys.executable, "-c", _WRITE, str(args.events), str(seq)])
        rows.append(("write (EventsWriter, gzip 1)", rss, wall, line))
        size_gb = (seq / "prophesee0" / "events.hdf5").stat().st_size / 1e9
        print(f"  {line}, {size_gb:.2f} GB on disk, {wall:.0f} s", flush=True)
        steps = [("evlc-sim info", [*cli, "info", str(seq)]),
                 ("decoder over 25 ms windows", [sys.executable, "-c", _DECODE, str(seq)]),
                 ("evlc-sim localize (decode+detect+PnP)", [*cli, "localize", str(seq)])]
        if args.raw:
            raw_seq = scratch / "raw_seq"
            (raw_seq / "prophesee0").mkdir(parents=True)
            shutil.copytree(seq / "references", raw_seq / "references")
            steps += [("evlc-sim convert to EVT 3.0", [*cli, "convert", str(seq / "prophesee0" / "events.hdf5"),
                                                       "--out", str(raw_seq / "prophesee0" / "events.raw"),
                                                       "--quiet"]),
                      ("evlc-sim info on RAW (index build)", [*cli, "info", str(raw_seq)])]
        if args.generate_s > 0:
            steps.append((f"evlc-sim generate (static high, {args.generate_s:g} s)",
                          [*cli, "generate", "--sensitivity", "high", "--duration", str(args.generate_s), "--raw",
                           "--quiet", "--out", str(scratch / "generated")]))
        for name, cmd in steps:
            print(f"{name} ...", flush=True)
            rss, wall, line = _measure(cmd)
            rows.append((name, rss, wall, line))
            print(f"  peak RSS {rss:.2f} GB, {wall:.0f} s", flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(scratch, ignore_errors=True)
    print(f"\n{'step':<40}{'peak RSS':>12}{'limit':>10}{'wall':>9}  result")
    for name, rss, wall, line in rows:
        ok = "ok" if rss < LIMIT_GB else "OVER"
        print(f"{name:<40}{rss:>9.2f} GB{LIMIT_GB:>7.1f} GB{wall:>8.0f}s  {ok}  {line[:60]}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "stream.json").write_text(json.dumps({
        "events": args.events, "limit_gb": LIMIT_GB, "cpu_count": os.cpu_count(),
        "steps": [{"step": n, "peak_rss_gb": r, "wall_s": w, "output": l} for n, r, w, l in rows]}, indent=1) + "\n")
    print(f"\nwrote {out / 'stream.json'}")
    write_results_if_asked(args, ap.prog, argv, f"stream-{args.events / 1e6:.0f}M",
                           results_markdown(rows, args.events))
    return 0 if all(r < LIMIT_GB for _, r, _, _ in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
