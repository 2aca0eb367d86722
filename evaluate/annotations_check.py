"""Are the annotation boxes right? LEDs in view per frame, and boxes an independent decoder can fill.

For every scenario at the given sensitivities and lux (default: the five scenarios at Medium and High,
1200 lux, seeds 0 and 7), the generator runs in memory (frames off: they do not change the events) and its
events go window by window through :class:`evaluate.prophesee_rule.PropheseeRuleDecoder`, Prophesee's rule
written apart from the project's decoder. Per sequence it prints:

- ``leds/frame``: the median number of annotated LEDs per ON trigger over the whole sequence, and
  ``worst 2 s``: the smallest median over any 2 s of it (every 2 s window starting at a trigger);
- ``Mev/s``: the sequence's event rate (all events);
- ``hit``: the share of boxes holding a decode of their LED's ID at a pixel inside the box within the
  look-back ``(t_k - lookback, t_k]`` of the box's trigger ``t_k`` (the paper's detection rate, as
  ``evlc-sim localize`` counts it, with the baseline's 25 ms);
- why the other boxes missed: ``no ON`` (no ON event inside the box in the look-back), ``elsewhere`` (the
  ID was decoded within 10 px of the box but not inside it), ``other`` (ON events, no decode near).

Run ``python -m evaluate.annotations_check`` (``--results`` writes the table to ``docs/results.md``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from evaluate._report import add_results_args, markdown_table, write_results_if_asked
from evaluate.prophesee_rule import DECODE_DTYPE, PropheseeRuleDecoder

SCENARIOS = ("static", "translation-z", "translation-xyz", "rotation", "dynamic")


def worst_window_median(counts: np.ndarray, n: int) -> float:
    """The smallest median of ``counts`` (K,) over every run of ``n`` consecutive entries (all of them when
    there are fewer)."""
    if len(counts) <= n:
        return float(np.median(counts)) if len(counts) else float("nan")
    win = np.lib.stride_tricks.sliding_window_view(counts, n)
    return float(np.median(win, axis=1).min())


def _inside(box: np.ndarray, x: np.ndarray, y: np.ndarray, grow: float = 0.0) -> np.ndarray:
    """Which pixels (x, y) lie in the CVAT box (pixel-edge coordinates; column c spans [c, c + 1))."""
    return ((x >= np.floor(box[0] - grow)) & (x < np.ceil(box[2] + grow))
            & (y >= np.floor(box[1] - grow)) & (y < np.ceil(box[3] + grow)))


def check_sequence(cfg, lookback_us: int = 25000) -> dict:
    """Run one config through the generator and the independent decoder.

    Returns:
        ``{"frames", "boxes", "median_leds", "worst_2s_leds", "hit", "no_on", "elsewhere", "other",
        "events", "counts"}``: counts per ON trigger (K,) int64, the box tallies and the number of events.
    """
    from evlc_sim import SequenceGenerator

    with SequenceGenerator(cfg) as gen:
        dec = PropheseeRuleDecoder(cfg.sensor.width, cfg.sensor.height, cfg.protocol.num_bits,
                                    cfg.protocol.base_period_us, 0.1)
        trig = gen.on_triggers_us
        decodes = []
        on_buf = np.zeros(0, dtype=[("x", np.int64), ("y", np.int64), ("t", np.int64)])
        done_k = 0
        tally = {"boxes": 0, "hit": 0, "no_on": 0, "elsewhere": 0, "other": 0, "events": 0}
        while not gen.done:
            out = gen.step()
            ev = out.events
            tally["events"] += len(ev)
            decodes.append(dec.decode(ev))
            on = ev[ev["p"] == 1]
            new = np.zeros(len(on), on_buf.dtype)
            new["x"], new["y"], new["t"] = on["x"], on["y"], on["t"]
            on_buf = np.concatenate([on_buf, new])
            dall = np.concatenate(decodes) if decodes else np.zeros(0, DECODE_DTYPE)
            decodes = [dall]
            ann = gen.annotations()
            k_end = int(np.searchsorted(trig, out.t1_us, side="left"))  # triggers fully before the window end
            for k in range(done_k, k_end):
                tk = int(trig[k])
                sel = np.flatnonzero(ann.frame == k)
                if not len(sel):
                    continue
                d = dall[(dall["t"] > tk - lookback_us) & (dall["t"] <= tk)]
                o = on_buf[(on_buf["t"] > tk - lookback_us) & (on_buf["t"] <= tk)]
                for b in sel:
                    box, led = ann.box[b], int(ann.led_id[b])
                    dd = d[d["id"] == led]
                    tally["boxes"] += 1
                    if _inside(box, dd["x"], dd["y"]).any():
                        tally["hit"] += 1
                    elif not _inside(box, o["x"], o["y"]).any():
                        tally["no_on"] += 1
                    elif _inside(box, dd["x"], dd["y"], grow=10.0).any():
                        tally["elsewhere"] += 1
                    else:
                        tally["other"] += 1
            done_k = max(done_k, k_end)
            if len(trig):
                keep_after = int(trig[min(done_k, len(trig) - 1)]) - lookback_us
                on_buf = on_buf[on_buf["t"] > keep_after]
                decodes = [dall[dall["t"] > keep_after]]
        ann = gen.annotations()
    counts = np.bincount(ann.frame, minlength=len(trig)) if len(ann) else np.zeros(len(trig), np.int64)
    n2 = int(round(2.0 * cfg.trigger_rate_hz))
    return {**tally, "frames": len(trig), "median_leds": float(np.median(counts)) if len(counts) else float("nan"),
            "worst_2s_leds": worst_window_median(counts, n2), "counts": counts}


def results_markdown(rows: list[dict]) -> str:
    """The Markdown table of the run."""
    return markdown_table(
        ["scenario", "sensitivity", "lux", "seed", "s", "Mev/s", "boxes", "leds/frame", "worst 2 s", "hit",
         "no ON", "elsewhere", "other"],
        [[r["scenario"], r["sensitivity"], f"{r['lux']:g}", r["seed"], f"{r['duration_s']:g}",
          f"{r['events'] / r['duration_s'] / 1e6:.3g}", r["boxes"],
          f"{r['median_leds']:g}", f"{r['worst_2s_leds']:g}",
          f"{r['hit'] / r['boxes']:.1%}" if r["boxes"] else "-",
          r["no_on"], r["elsewhere"], r["other"]] for r in rows])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evaluate.annotations_check", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenarios", nargs="+", choices=SCENARIOS, default=list(SCENARIOS))
    ap.add_argument("--sensitivities", nargs="+", choices=["low", "medium", "high"], default=["medium", "high"])
    ap.add_argument("--lux", type=float, default=1200.0)
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 7])
    ap.add_argument("--duration", type=float, default=2.5, metavar="S",
                    help="seconds per sequence (a 2 s window needs at least 2)")
    ap.add_argument("--lookback-us", type=int, default=25000)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="config override for every sequence (repeatable)")
    add_results_args(ap, "annotations-check")
    args = ap.parse_args(argv)
    from evlc_sim import resolve_config

    rows = []
    print(f"{'scenario':>16} {'sens':>6} {'seed':>4} {'boxes':>6} {'leds/fr':>7} {'worst2s':>7} {'hit':>6} "
          f"{'noON':>5} {'elsew':>5} {'other':>5} {'Mev/s':>6} {'wall':>6}")
    for scen in args.scenarios:
        for sens in args.sensitivities:
            for seed in args.seeds:
                cfg = resolve_config(scen, sens, args.lux, args.duration, seed,
                                     overrides=["frame_camera.enabled=false", *args.set])
                w0 = time.perf_counter()
                r = check_sequence(cfg, args.lookback_us)
                r.update(scenario=scen, sensitivity=sens, lux=args.lux, seed=seed, duration_s=args.duration)
                rows.append(r)
                hit = f"{r['hit'] / r['boxes']:.1%}" if r["boxes"] else "-"
                print(f"{scen:>16} {sens:>6} {seed:>4} {r['boxes']:>6} {r['median_leds']:>7g} "
                      f"{r['worst_2s_leds']:>7g} {hit:>6} {r['no_on']:>5} {r['elsewhere']:>5} {r['other']:>5} "
                      f"{r['events'] / args.duration / 1e6:>6.3g} "
                      f"{time.perf_counter() - w0:>5.0f}s", flush=True)
    write_results_if_asked(args, ap.prog, argv, "annotations-check", results_markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
