"""Several events per LED edge (issue 13): bursts at bright LED centres, fewer at a dim LED, still decodable
with Prophesee's rule, and their ground truth in gt/edge_events.json."""

import io
import json
import math
from contextlib import redirect_stdout

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from evlc_sim import Sequence, SequenceGenerator, TimeMapDecoder, resolve_config, write_sequence
from evlc_sim.pipeline.decoder import DecoderConfig
from evlc_sim.synth.edge_events import hist_quantile

_BASE = ["scene.backend=analytic", "static.distance_m=3"]


def _generate(overrides, duration_s=0.06, seed=11):
    """Run the static Medium 1200 lux generator; returns (cfg, events, sources, LED footprints, edges per LED)."""
    cfg = resolve_config("static", "medium", 1200.0, duration_s, seed, overrides=[*_BASE, *overrides])
    ev, src = [], []
    with SequenceGenerator(cfg) as g:
        (pix, led, w), scene_lux, _ = g.led_footprints(0.0)
        while not g.done:
            win = g.step()
            ev.append(win.events.copy())
            src.append(win.source.copy())
        edges = [tx.edges(cfg.protocol, 0.0, float(g.t_end_us)) for tx in g.transmitters]
        ids = [tx.led_id for tx in g.transmitters]
    return cfg, np.concatenate(ev), np.concatenate(src), (pix, led, w, scene_lux), edges, ids


def _centre_on_per_rising_edge(cfg, ev, footprints, edges, j):
    """ON events at LED ``j``'s brightest pixel after each of its rising edges (edges 1 ms or more before
    the end), counted directly: those stamped within [edge + latency, next rising edge + latency)."""
    pix, led, w, scene_lux = footprints
    mine = led == j
    i = int(pix[mine][np.argmax(w[mine])])
    x, y = i % cfg.sensor.width, i // cfg.sensor.width
    t_on = ev["t"][(ev["x"] == x) & (ev["y"] == y) & (ev["p"] == 1)].astype(np.float64) - cfg.sensor.latency_us
    t, lev = edges[j]
    rise = t[lev == 1]
    counts = []
    for a, b in zip(rise[:-1], rise[1:]):
        if b > cfg.duration_s * 1e6 - 1000:
            break
        counts.append(int(np.sum((t_on >= a - 5) & (t_on < b - 5))))
    e_led = float(w[mine].max())
    d_log = math.log((scene_lux[i] + e_led + cfg.sensor.e_dark_lux) / (scene_lux[i] + cfg.sensor.e_dark_lux))
    return np.array(counts), d_log


def _busiest_pixel_median(cfg, ev, src, edges, ids):
    """Per LED, the median over its rising edges of the ON events at the edge's busiest pixel."""
    slack = 6 * cfg.sensor.latency_jitter_us + 1.0
    out = []
    for e, led_id in zip(edges, ids):
        _, peaks = _reference_edge_stats(ev, src, e, led_id, 1, cfg.sensor.latency_us, slack,
                                         cfg.duration_s * 1e6 - 1000, cfg.sensor.width)
        out.append(hist_quantile(peaks, 0.5))
    return np.array(out)


def test_bright_leds_burst_dim_leds_fire_fewer_and_every_led_decodes():
    cfg, ev, src, fp, edges, ids = _generate([])
    s = cfg.sensor
    for j, led_id in enumerate(ids):
        counts, d_log = _centre_on_per_rising_edge(cfg, ev, fp, edges, j)
        assert len(counts) >= 50
        assert d_log > 5.0  # a bright LED centre: log contrast far above the threshold
        assert np.median(counts) >= 2, (led_id, np.bincount(counts))
    bright = _busiest_pixel_median(cfg, ev, src, edges, ids)
    assert np.all(bright >= 2)

    # The oracle: Prophesee's rule (ON events within p of the last blink ignored) decodes every LED.
    dec = TimeMapDecoder(s.width, s.height, DecoderConfig(base_period_us=cfg.protocol.base_period_us,
                                                          num_bits=cfg.protocol.num_bits, gate="prophesee"))
    got = dec.decode(ev)
    decoded = got[got >= 0]
    assert set(ids) <= set(decoded.tolist())
    assert np.mean(np.isin(decoded, ids)) > 0.99

    # A dim LED: at its centre the log contrast is above theta_on + theta_off (so the pixel keeps firing) but
    # below three ON thresholds, so a rising edge gives at most two ON events; its busiest pixel fires
    # fewer ON events per edge than a bright LED's.
    # The LED is dimmed so that d_log sits in the middle of that window for the thresholds in use (a rate
    # calibration scales them) and the blob in use (the lens's defocus widens it): d_log = ln(1 + w / E) with
    # w proportional to the intensity, so the bright run's centres give the scale.
    want = 0.5 * (s.theta_on_log + s.theta_off_log + 3 * s.theta_on_log * 0.95)
    bright_rel = np.median([math.expm1(_centre_on_per_rising_edge(cfg, ev, fp, edges, j)[1]) for j in range(len(ids))])
    cd = cfg.optics.luminous_intensity_cd * math.expm1(want) / bright_rel
    cfg_d, ev_d, src_d, fp_d, edges_d, ids_d = _generate([f"optics.luminous_intensity_cd={cd:.6g}"])
    for j in range(len(ids_d)):
        counts, d_log = _centre_on_per_rising_edge(cfg_d, ev_d, fp_d, edges_d, j)
        assert s.theta_on_log + s.theta_off_log < d_log < 3 * s.theta_on_log * 0.95
        assert np.median(counts) >= 1 and counts.max() <= 2, np.bincount(counts)
    dim = _busiest_pixel_median(cfg_d, ev_d, src_d, edges_d, ids_d)
    assert np.all(dim < bright), (dim, bright)


def test_shorter_refractory_gives_longer_bursts():
    """The refractory bias sets the burst length: a shorter period (higher bias_refr) gives more ON events
    per rising edge at the same LED centre, a much longer one a single event."""
    med = {}
    for refr in (60, 0, -50):
        cfg, ev, _, fp, edges, _ = _generate([f"sensor.biases.bias_refr={refr}"], duration_s=0.03)
        med[refr] = float(np.median(_centre_on_per_rising_edge(cfg, ev, fp, edges, 0)[0]))
    assert med[60] > med[0] >= 2 and med[-50] <= med[0]
    cfg, ev, _, fp, edges, _ = _generate(["sensor.mapping.refractory_us_at_zero=40"], duration_s=0.03)
    assert np.median(_centre_on_per_rising_edge(cfg, ev, fp, edges, 0)[0]) <= 1


def _reference_edge_stats(ev, src, edges, led_id, pol, latency_us, slack_us, t_end_us, width):
    """Per LED and direction, edge by edge: each (pixel, edge) count and each edge's busiest pixel."""
    t, lev = edges
    e = t[lev == pol]
    mine = (src == led_id) & (ev["p"] == pol)
    tp = ev["t"][mine].astype(np.float64) - latency_us + slack_us
    px = ev["y"][mine].astype(np.int64) * width + ev["x"][mine]
    pairs, peaks = [], []
    for k, a in enumerate(e):
        if not 0.0 <= a < t_end_us:
            continue
        b = e[k + 1] if k + 1 < len(e) else np.inf
        _, c = np.unique(px[(tp >= a) & (tp < b)], return_counts=True)
        pairs.extend(c.tolist())
        peaks.append(int(c.max()) if len(c) else 0)
    return np.bincount(pairs, minlength=1), np.bincount(peaks, minlength=1)


def test_edge_events_ground_truth_matches_a_direct_count_and_info_reports_it(tmp_path):
    cfg = resolve_config("static", "medium", 1200.0, 0.05, 4, overrides=_BASE)
    out = tmp_path / "s"
    write_sequence(cfg, out)
    gt = json.loads((out / "gt" / "edge_events.json").read_text())
    with Sequence.open(out) as seq:
        summary = seq.summary()
    with SequenceGenerator(cfg) as g:
        chunks = []
        while not g.done:
            w = g.step()
            chunks.append((w.events.copy(), w.source.copy()))
        txs = g.transmitters
        t_end = float(g.t_end_us)
    ev = np.concatenate([c[0] for c in chunks])
    src = np.concatenate([c[1] for c in chunks])
    slack = 6 * cfg.sensor.latency_jitter_us + 1.0
    pooled = np.zeros(64, np.int64)
    for tx in txs:
        entry = gt["leds"][str(tx.led_id)]
        edges = tx.edges(cfg.protocol, -1e4, t_end + 1e4)
        for pol, name in ((1, "on"), (0, "off")):
            pairs, peaks = _reference_edge_stats(ev, src, edges, tx.led_id, pol, cfg.sensor.latency_us, slack,
                                                 t_end, cfg.sensor.width)
            assert entry[name]["pixel_edge_hist"][1:] == pairs.tolist()[1:]
            assert entry[name]["peak_hist"] == peaks.tolist()
            assert entry["rising_edges" if pol else "falling_edges"] == int(np.sum(peaks))
        assert entry["on"]["peak_median"] >= 2
        h = np.asarray(entry["on"]["peak_hist"])
        pooled[:len(h)] += h
    assert summary["events_per_edge"]["on"]["median"] == hist_quantile(pooled, 0.5)
    from evlc_sim.cli import run

    buf = io.StringIO()
    with redirect_stdout(buf):
        assert run(["info", str(out)]) == 0
    assert "ON per rising edge" in buf.getvalue() and "OFF per falling edge" in buf.getvalue()


@given(st.lists(st.integers(0, 40), min_size=1, max_size=200), st.floats(0.0, 1.0))
def test_hist_quantile_is_the_lower_quantile(values, q):
    assert hist_quantile(np.bincount(values), q) == pytest.approx(float(np.quantile(values, q, method="lower")))


def test_hist_quantile_of_nothing_is_none():
    assert hist_quantile(np.zeros(3, np.int64), 0.5) is None
