"""The IMX636 low-light OFF "tail" of the sensor model.

Run ``python -m evaluate.tail [--out DIR] [--seed N]``. A 1-D patch of pixels is lit by one LED through the
real :class:`evlc_sim.sim.sensor.SensorModel`, at several ambient levels. The photoreceptor time constant of the
model grows as the pixel's illuminance falls, so after a falling edge (the pixel drops to the ambient level)
OFF events come later and more spread out in a dim scene than in a bright one, while after a rising edge
(the pixel is lit by the LED whatever the ambient level) ON latency changes much less.

The LED sends either a square wave (default: 1 ms on, 1 ms off) or the E-VLC interval-protocol waveform
(:class:`evlc_sim.sim.protocol.Transmitter`, base period 200 us, 16-bit words); the script runs both. The
protocol's OFF gaps last only one base period (200 us), which cuts the OFF tail short, so the square wave is
what shows the tail's full length.

Latency of an event is its timestamp minus the most recent LED edge of the matching direction at or before
it (rising for ON, falling for OFF), in microseconds; it includes the model's fixed readout latency
(``SensorConfig.latency_us``). The script prints a table and writes ``tail.json`` and ``tail.png``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from evaluate._report import add_results_args, markdown_table, write_results_if_asked
from evlc_sim.sim.protocol import ProtocolConfig, Transmitter
from evlc_sim.sim.sensor import Biases, SensorConfig, SensorModel

#: Bias offsets of the sensitivity presets (``configs/sensitivity/*.yaml``).
PRESET_BIASES = {
    "low": Biases(bias_diff_off=180, bias_diff_on=60, bias_hpf=120),
    "medium": Biases(bias_diff_off=70, bias_diff_on=60, bias_hpf=60),
    "high": Biases(bias_diff_off=45, bias_diff_on=45, bias_hpf=30),
}

#: Reflectance of the lit surface: scene-referred illuminance = ambient lux * albedo.
ALBEDO = 0.6
#: Number of pixels in the patch (one row).
N_PIXELS = 50
#: LED illuminance added to each pixel when the LED is on, lux (log-spaced across the patch).
LED_LUX_RANGE = (3e3, 1e5)
#: Length of one synthesis window, microseconds.
WINDOW_US = 20_000
#: Transmitted LED ID and its first rising edge, microseconds.
LED_ID = 0xA5C3
PHASE_US = 1000.0
PROTOCOL = ProtocolConfig(200, 16)
#: Square-wave half period (ON time = OFF time), microseconds.
HALF_PERIOD_US = 1000.0
WAVEFORMS = ("square", "protocol")

LUX_LEVELS = (10.0, 600.0, 1200.0)


def led_edges(
    duration_us: float, waveform: str = "square", half_period_us: float = HALF_PERIOD_US
) -> tuple[np.ndarray, np.ndarray, int]:
    """The LED's edges in ``[0, duration_us)``.

    Args:
        duration_us: length of the waveform in microseconds.
        waveform: "square" (first rising edge at ``PHASE_US``, then toggling every ``half_period_us``) or
            "protocol" (interval-protocol word of ``LED_ID`` repeated, first rising edge at ``PHASE_US``).
        half_period_us: square-wave ON (= OFF) time in microseconds.

    Returns:
        ``(t_us, level, level0)``: (M,) float64 increasing edge times in us, (M,) uint8 level after each edge
        (1 = on) and the level at time 0.
    """
    if waveform == "square":
        t = np.arange(PHASE_US, float(duration_us), float(half_period_us))
        lev = np.resize(np.array([1, 0], np.uint8), len(t))
        return t, lev, 0
    if waveform == "protocol":
        tx = Transmitter(led_id=LED_ID, mcu=0, phase_us=PHASE_US)
        t, lev = tx.edges(PROTOCOL, 0.0, float(duration_us))
        return t, lev, tx.level_at(PROTOCOL, 0.0)
    raise ValueError(f"unknown waveform {waveform!r}; choose from {WAVEFORMS}")


def simulate(
    lux: float, sensitivity: str = "medium", seed: int = 0, duration_us: int = 200_000, *,
    waveform: str = "square", half_period_us: float = HALF_PERIOD_US,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the sensor model on the LED patch.

    Args:
        lux: ambient illuminance in lux (the scene-referred illuminance is ``lux * ALBEDO``).
        sensitivity: bias preset, one of ``PRESET_BIASES``.
        seed: seed of the sensor's fixed-pattern mismatch and per-event draws.
        duration_us: simulated time in microseconds.
        waveform: LED waveform, see :func:`led_edges`.
        half_period_us: square-wave ON (= OFF) time in microseconds.

    Returns:
        ``(events, edge_t_us, edge_level)``: time-sorted events (:data:`evlc_sim.events.EVENT_DTYPE`, stamps
        in us) and the LED's edges (float64 times in us, uint8 level after each edge, 1 = on).
    """
    if sensitivity not in PRESET_BIASES:
        raise ValueError(f"unknown sensitivity {sensitivity!r}; choose from {sorted(PRESET_BIASES)}")
    cfg = SensorConfig(width=N_PIXELS, height=1, biases=PRESET_BIASES[sensitivity])
    model = SensorModel(cfg, np.random.default_rng(seed))
    edge_t, edge_lev, level0 = led_edges(duration_us, waveform, half_period_us)
    scene = np.full(N_PIXELS, lux * ALBEDO, dtype=np.float64)
    pix = np.arange(N_PIXELS, dtype=np.int64)
    cw = np.geomspace(*LED_LUX_RANGE, N_PIXELS)
    bounds = np.arange(0, duration_us + WINDOW_US, WINDOW_US, dtype=np.float64)
    bounds[-1] = duration_us
    ev = model.run_single_led(pix, cw, edge_t, edge_lev, scene, bounds, LED_ID, int(level0))
    return ev, edge_t, edge_lev


def _latency(t_ev: np.ndarray, t_edge: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Latency (us) of each stamp after the most recent edge at or before it, and that edge's index.

    Stamps before the first edge get index -1 and are dropped by the callers.
    """
    idx = np.searchsorted(t_edge, t_ev.astype(np.float64), side="right") - 1
    lat = np.where(idx >= 0, t_ev - t_edge[np.maximum(idx, 0)], np.nan)
    return lat, idx


def latencies(
    lux: float, sensitivity: str = "medium", seed: int = 0, duration_us: int = 200_000, *,
    waveform: str = "square", half_period_us: float = HALF_PERIOD_US,
) -> dict[str, np.ndarray]:
    """ON and OFF event latencies for one ambient level.

    Args:
        lux: ambient illuminance in lux.
        sensitivity: bias preset, one of ``PRESET_BIASES``.
        seed: seed of the sensor model.
        duration_us: simulated time in microseconds.
        waveform: LED waveform, see :func:`led_edges`.
        half_period_us: square-wave ON (= OFF) time in microseconds.

    Returns:
        ``{"on", "off", "first_on", "first_off"}``: float64 latencies in microseconds of every ON (OFF) event
        after the latest rising (falling) edge, and of the first ON (OFF) event of each pixel after each edge;
        plus ``"n_rise", "n_fall"``: number of rising / falling edges (0-d arrays).
    """
    ev, et, elev = simulate(lux, sensitivity, seed, duration_us, waveform=waveform,
                            half_period_us=half_period_us)
    rise, fall = et[elev == 1], et[elev == 0]
    res: dict[str, np.ndarray] = {"n_rise": np.array(len(rise)), "n_fall": np.array(len(fall))}
    for name, pol, edges in (("on", 1, rise), ("off", 0, fall)):
        e = ev[ev["p"] == pol]
        lat, idx = _latency(e["t"], edges)
        ok = idx >= 0
        lat, idx, x = lat[ok], idx[ok], e["x"][ok].astype(np.int64)
        res[name] = lat
        # First event of each (pixel, edge): the smallest latency in each group.
        key = idx * N_PIXELS + x
        order = np.lexsort((lat, key))
        first = np.ones(len(order), bool)
        first[1:] = key[order][1:] != key[order][:-1]
        res["first_" + name] = lat[order][first]
    return res


def _pct(a: np.ndarray, q: float) -> float:
    return float(np.percentile(a, q)) if len(a) else float("nan")


def tail_stats(
    lux: float, sensitivity: str = "medium", seed: int = 0, duration_us: int = 200_000, *,
    waveform: str = "square", half_period_us: float = HALF_PERIOD_US,
) -> dict[str, float]:
    """Latency statistics for one ambient level (all times in microseconds).

    Args: as :func:`latencies`.

    Returns:
        The keys of :func:`measure_tail` plus ``first_on_p50_us``, ``first_on_p95_us``, ``first_off_p50_us``,
        ``first_off_p95_us`` (first event per pixel per edge), ``on_per_edge`` and ``off_per_edge`` (mean
        events per pixel per edge).
    """
    return stats_of(latencies(lux, sensitivity, seed, duration_us, waveform=waveform,
                              half_period_us=half_period_us))


def stats_of(lat: dict[str, np.ndarray]) -> dict[str, float]:
    """:func:`tail_stats` of the output of :func:`latencies` (microseconds)."""
    out: dict[str, float] = {}
    for k in ("on", "off", "first_on", "first_off"):
        out[f"{k}_p50_us"] = _pct(lat[k], 50)
        out[f"{k}_p95_us"] = _pct(lat[k], 95)
    out["n_on"] = int(len(lat["on"]))
    out["n_off"] = int(len(lat["off"]))
    out["on_per_edge"] = len(lat["on"]) / max(1, int(lat["n_rise"]) * N_PIXELS)
    out["off_per_edge"] = len(lat["off"]) / max(1, int(lat["n_fall"]) * N_PIXELS)
    return out


def measure_tail(
    lux: float, sensitivity: str = "medium", seed: int = 0, duration_us: int = 200_000, *,
    waveform: str = "square", half_period_us: float = HALF_PERIOD_US,
) -> dict:
    """Median and 95th-percentile ON and OFF latency for one ambient level.

    Args:
        lux: ambient illuminance in lux (scene-referred illuminance ``lux * 0.6``).
        sensitivity: bias preset: "low", "medium" or "high".
        seed: seed of the sensor model.
        duration_us: simulated time in microseconds.
        waveform: "square" (default, ``half_period_us`` on then off) or "protocol" (interval protocol, whose
            200 us OFF gaps truncate the tail).
        half_period_us: square-wave ON (= OFF) time in microseconds.

    Returns:
        ``{"on_p50_us", "on_p95_us", "off_p50_us", "off_p95_us", "n_on", "n_off"}``: latencies in microseconds
        of all ON events after the latest rising edge and all OFF events after the latest falling edge, and
        the event counts.
    """
    s = tail_stats(lux, sensitivity, seed, duration_us, waveform=waveform, half_period_us=half_period_us)
    return {k: s[k] for k in ("on_p50_us", "on_p95_us", "off_p50_us", "off_p95_us", "n_on", "n_off")}


def _figure(all_lat: dict, path: Path) -> None:
    """CDFs of OFF and ON latency per lux level: one row per (waveform, sensitivity), log time axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [(w, s) for w in all_lat for s in all_lat[w]]
    fig, axes = plt.subplots(len(rows), 2, figsize=(12, 3.4 * len(rows)), squeeze=False)
    colors = {10.0: "C0", 600.0: "C1", 1200.0: "C2"}
    for r, (w, s) in enumerate(rows):
        for c, (pol, title) in enumerate((("off", "OFF after falling edge"), ("on", "ON after rising edge"))):
            ax = axes[r][c]
            for lux, lat in all_lat[w][s].items():
                for kind, ls in ((pol, "-"), ("first_" + pol, ":")):
                    a = np.sort(lat[kind])
                    if not len(a):
                        continue
                    lab = f"{lux:g} lux, all (n={len(a)})" if kind == pol else f"{lux:g} lux, first per edge"
                    ax.plot(a, np.arange(1, len(a) + 1) / len(a), ls, color=colors.get(lux), label=lab)
            ax.set_xscale("log")
            ax.set_xlim(30, 3000)
            ax.set_xlabel("latency after edge [us] (includes 50 us fixed latency)")
            ax.set_ylabel("CDF")
            ax.set_title(f"{w} waveform, {s} biases: {title}", fontsize=10)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


COLS = ("on_p50_us", "on_p95_us", "off_p50_us", "off_p95_us", "first_on_p50_us", "first_on_p95_us",
        "first_off_p50_us", "first_off_p95_us", "n_on", "n_off")


def results_markdown(results: dict) -> str:
    """The ``docs/results.md`` table of a run: ON / OFF latency percentiles per waveform, preset and lux."""
    head = ["waveform", "biases", "lux", "ON p50 / p95 [us]", "OFF p50 / p95 [us]", "ON / OFF events"]
    rows = [(w, s, lux, f"{st['on_p50_us']:.0f} / {st['on_p95_us']:.0f}",
             f"{st['off_p50_us']:.0f} / {st['off_p95_us']:.0f}", f"{st['n_on']} / {st['n_off']}")
            for w, by_s in results.items() for s, by_lux in by_s.items() for lux, st in by_lux.items()]
    return markdown_table(head, rows)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point: simulate, print the table, write ``tail.json`` and ``tail.png``."""
    ap = argparse.ArgumentParser(
        prog="python -m evaluate.tail",
        description="Low-light OFF tail of the IMX636 sensor model: ON/OFF latency after LED edges at "
                    "10, 600 and 1200 lux.")
    ap.add_argument("--out", type=Path, default=Path("bench_results/tail"),
                    help="output directory (default: bench_results/tail)")
    ap.add_argument("--seed", type=int, default=0, help="sensor-model seed (default: 0)")
    ap.add_argument("--duration-us", type=int, default=200_000,
                    help="simulated time per run in microseconds (default: 200000)")
    ap.add_argument("--half-period-us", type=float, default=HALF_PERIOD_US,
                    help=f"square-wave ON (= OFF) time in microseconds (default: {HALF_PERIOD_US:g})")
    ap.add_argument("--sensitivity", nargs="+", default=["medium", "low"], choices=sorted(PRESET_BIASES),
                    help="bias presets to run (default: medium low)")
    ap.add_argument("--waveform", nargs="+", default=list(WAVEFORMS), choices=WAVEFORMS,
                    help="LED waveforms to run (default: square protocol)")
    add_results_args(ap, "tail")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    results: dict = {}
    all_lat: dict = {}
    print(f"{'waveform':>8} {'sens':>6} {'lux':>5} " + " ".join(f"{c.replace('_us', ''):>13}" for c in COLS))
    for w in args.waveform:
        results[w], all_lat[w] = {}, {}
        for s in args.sensitivity:
            results[w][s], all_lat[w][s] = {}, {}
            for lux in LUX_LEVELS:
                lat = latencies(lux, s, args.seed, args.duration_us, waveform=w,
                                half_period_us=args.half_period_us)
                st = stats_of(lat)
                all_lat[w][s][lux] = lat
                results[w][s][f"{lux:g}"] = st
                print(f"{w:>8} {s:>6} {lux:>5g} " + " ".join(
                    f"{st[c]:>13d}" if isinstance(st[c], int) else f"{st[c]:>13.1f}" for c in COLS))
    meta = {
        "albedo": ALBEDO, "n_pixels": N_PIXELS, "led_lux_range": list(LED_LUX_RANGE), "led_id": LED_ID,
        "square_half_period_us": args.half_period_us,
        "protocol": {"base_period_us": PROTOCOL.base_period_us, "num_bits": PROTOCOL.num_bits},
        "duration_us": args.duration_us, "seed": args.seed,
        "biases": {s: vars(PRESET_BIASES[s]) for s in args.sensitivity},
        "sensor_summary": {s: SensorConfig(width=N_PIXELS, height=1, biases=PRESET_BIASES[s]).summary()
                           for s in args.sensitivity},
        "latency_note": "event stamp minus the latest rising (ON) / falling (OFF) edge at or before it, us; "
                        "includes SensorConfig.latency_us",
    }
    (args.out / "tail.json").write_text(json.dumps({"meta": meta, "results": results}, indent=2))
    _figure(all_lat, args.out / "tail.png")
    print(f"wrote {args.out / 'tail.json'} and {args.out / 'tail.png'}")
    write_results_if_asked(args, ap.prog, argv, "tail", results_markdown(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
