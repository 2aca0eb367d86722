import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from evlc_sim.events import is_time_sorted, make_events
from evlc_sim.generate import SequenceGenerator, resolve_config
from evlc_sim.readout import Readout, ReadoutConfig


def fifo_reference(t, service, capacity, resume):
    """Per-event Python FIFO: returns (output time or None) per arrival."""
    out, queue, last, dropping = [], [], -1e300, False
    for a in t:
        queue = [o for o in queue if o > a]
        if dropping and len(queue) <= resume:
            dropping = False
        if not dropping and len(queue) >= capacity:
            dropping = True
        if dropping:
            out.append(None)
            continue
        last = max(a, last + service)
        queue.append(last)
        out.append(last)
    return out


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 1000), bw=st.floats(0.5, 50), cap=st.integers(1, 64), split=st.integers(1, 400))
def test_fifo_matches_reference_and_windows(seed, bw, cap, split):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.integers(0, 2000, 400))
    ev = make_events(np.zeros(400), np.zeros(400), t, np.ones(400))
    ref = fifo_reference(t.astype(float), 1 / bw, cap, cap // 2)
    r = Readout(ReadoutConfig(bandwidth_mev_s=bw, fifo_events=cap, resume_frac=0.5), 1)
    a, _ = r.process(ev[:split], np.zeros(split, np.int32), 1e9)
    b, _ = r.process(ev[split:], np.zeros(400 - split, np.int32), 1e9)
    got = np.concatenate([a, b])
    expect = [int(np.floor(o)) for o in ref if o is not None]
    assert got["t"].tolist() == expect
    assert r.stats.dropped_fifo == sum(o is None for o in ref)
    assert is_time_sorted(got)


def _static(sens, extra):
    g = SequenceGenerator(resolve_config("static", sens, 1200, 0.1, 0, overrides=extra))
    ev = np.concatenate([g.step().events for _ in range(10)])
    return g, ev


def test_readout_limit_below_offered_rate_drops_and_counts():
    g0, ev0 = _static("high", [])
    g1, ev1 = _static("high", ["readout.bandwidth_mev_s=1", "readout.fifo_events=256"])
    s = g1.readout.stats
    assert s.offered == len(ev0)
    assert s.dropped_fifo > 0 and s.late > 0 and s.drop_spans_us
    assert len(ev1) == s.offered - s.dropped_fifo - s.dropped_erc - s.beyond_end
    assert is_time_sorted(ev1)


def test_readout_limit_above_offered_rate_changes_nothing():
    g0, ev0 = _static("high", [])
    g1, ev1 = _static("high", ["readout.bandwidth_mev_s=1000", "readout.fifo_events=100000"])
    s = g1.readout.stats
    assert s.dropped_fifo == 0 and s.late == 0
    assert len(ev1) == len(ev0) and np.all(np.abs(ev1["t"] - ev0["t"]) <= 1)


def test_erc_limits_rate():
    g, ev = _static("high", ["readout.erc_enabled=true", "readout.erc_target_mev_s=2"])
    s = g.readout.stats
    assert s.dropped_erc > 0
    counts = np.bincount(ev["t"] // 200)
    assert np.percentile(counts, 99) <= 2 * 2 * 200
