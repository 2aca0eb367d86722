import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import ideal_led_events, prophesee_decode

from evlc_sim.events import make_events
from evlc_sim.pipeline.decoder import DecoderConfig, TimeMapDecoder
from evlc_sim.sim.protocol import (
    SYMBOL_START,
    ProtocolConfig,
    Transmitter,
    encode_symbols,
    word_duration_us,
    word_edges,
)


def test_symbols_lsb_first_and_word_duration():
    # The worked example of the reference notes: 146 = 0b10010010 sent LSB first.
    sym = encode_symbols(146, 8)
    assert sym[0] == SYMBOL_START and sym[1:].tolist() == [0, 1, 0, 0, 1, 0, 0, 1]
    cfg = ProtocolConfig(200, 8)
    offsets, period = word_edges(146, cfg)
    rises = np.append(offsets[0::2], period)
    assert (np.diff(rises) // 200).tolist() == [4, 2, 3, 2, 2, 3, 2, 2, 3]
    for n in (8, 16, 32):
        cfg = ProtocolConfig(200, n)
        for led in (0, (1 << n) - 1, 0x5A5A5A5A & ((1 << n) - 1)):
            k = bin(led).count("1")
            assert word_duration_us(led, cfg) == 4 * 200 + 2 * 200 * n + 200 * k


def test_edges_windowing_is_exact_and_levels_alternate():
    cfg = ProtocolConfig(200, 16)
    tx = Transmitter(0xBEEF, 0, phase_us=-1234.5, drift_ppm=35.0, jitter_us=0.7, jitter_key=99)
    t_all, l_all = tx.edges(cfg, 0, 100_000)
    parts = [tx.edges(cfg, a, a + 7_000) for a in range(0, 100_000, 7_000)]
    t_parts = np.concatenate([p[0] for p in parts])
    assert np.array_equal(t_all[t_all < 98_000], t_parts[t_parts < 98_000])
    assert np.all(np.diff(t_all) > 0) and np.all(np.abs(np.diff(l_all.astype(int))) == 1)
    rise, sym = tx.symbol_timeline(cfg, 0, 100_000)
    assert np.array_equal(rise, t_all[l_all == 1])
    bits = [int(s) for s in sym[np.argmax(sym == SYMBOL_START) + 1:][:16]]
    assert sum(b << i for i, b in enumerate(bits)) == 0xBEEF


@settings(max_examples=60, deadline=None)
@given(num_bits=st.integers(8, 32), data=st.data(), phase=st.floats(0, 30_000), gate=st.sampled_from(["paper", "prophesee"]))
def test_any_id_round_trips_through_ideal_events(num_bits, data, phase, gate):
    led = data.draw(st.integers(0, (1 << num_bits) - 1))
    cfg = ProtocolConfig(200, num_bits)
    tx = Transmitter(led, 0, phase_us=phase)
    t, lev = tx.edges(cfg, 0, phase + 3 * word_duration_us(led, cfg) + 1000)
    ev = ideal_led_events(t, lev)
    ids = prophesee_decode(ev, 1280, num_bits, gate=gate)
    got = {i for i in ids if i >= 0}
    assert got == {led}
    fast = TimeMapDecoder(1280, 720, DecoderConfig(200, 0.1, num_bits, gate)).decode(ev)
    assert fast.tolist() == ids


def _noisy_stream(seed, n_pix=6, dur=60_000):
    """ON/OFF events of several LEDs with latency jitter, bursts and spurious events."""
    rng = np.random.default_rng(seed)
    cfg = ProtocolConfig(200, 12)
    parts = []
    for k in range(n_pix):
        tx = Transmitter(int(rng.integers(0, 4096)), 0, float(rng.uniform(0, 5000)))
        t, lev = tx.edges(cfg, 0, dur)
        jitter = rng.normal(0, 8, len(t))
        burst = rng.integers(1, 4, len(t))
        tt = np.repeat(t + 50 + jitter, burst) + np.concatenate([np.arange(b) * 3 for b in burst])
        pp = np.repeat(lev, burst)
        extra = rng.uniform(0, dur, 40)
        tt = np.concatenate([tt, extra])
        pp = np.concatenate([pp, rng.integers(0, 2, 40)])
        parts.append((tt, pp, np.full(len(tt), k % 4), np.full(len(tt), k // 4)))
    t = np.concatenate([p[0] for p in parts])
    order = np.argsort(t, kind="stable")
    ev = make_events(np.concatenate([p[2] for p in parts])[order], np.concatenate([p[3] for p in parts])[order],
                     np.floor(t[order]).astype(np.int64), np.concatenate([p[1] for p in parts])[order])
    return ev[ev["t"] >= 0]


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), gate=st.sampled_from(["paper", "prophesee"]),
       tol=st.sampled_from([0.05, 0.1, 0.2]))
@pytest.mark.kernel_reference
def test_kernel_matches_reference_event_for_event(seed, gate, tol):
    ev = _noisy_stream(seed)
    ref = prophesee_decode(ev, 1280, 12, tolerance=tol, gate=gate)
    got = TimeMapDecoder(1280, 720, DecoderConfig(200, tol, 12, gate)).decode(ev)
    assert got.tolist() == ref


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), cuts=st.lists(st.integers(0, 60_000), max_size=6))
def test_windowed_decoding_equals_whole(seed, cuts):
    ev = _noisy_stream(seed)
    whole = TimeMapDecoder(1280, 720, DecoderConfig(num_bits=12)).decode(ev)
    dec = TimeMapDecoder(1280, 720, DecoderConfig(num_bits=12))
    bounds = np.searchsorted(ev["t"], sorted(cuts))
    parts = [dec.decode(chunk) for chunk in np.split(ev, bounds)]
    assert np.array_equal(np.concatenate(parts), whole)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), cut=st.integers(1_000, 59_000), sx=st.integers(-5, 5), sy=st.integers(0, 3))
def test_moving_live_pixels_keeps_words_in_progress(seed, cut, sx, sy):
    """Re-anchoring by an integer shift mid-stream decodes exactly like the unshifted stream."""
    ev = _noisy_stream(seed)
    ev["x"] += 8
    whole = TimeMapDecoder(64, 16, DecoderConfig(num_bits=12)).decode(ev)
    dec = TimeMapDecoder(64, 16, DecoderConfig(num_bits=12))
    k = int(np.searchsorted(ev["t"], cut))
    first = dec.decode(ev[:k])
    src = dec.active_pixels(cut)
    dst = (src // 64 + sy) * 64 + src % 64 + sx
    dec.move_pixels(src, dst, cut)
    later = ev[k:].copy()
    later["x"] = later["x"].astype(int) + sx
    later["y"] += sy
    assert np.array_equal(np.concatenate([first, dec.decode(later)]), whole)


def test_word_length_is_detected_on_unknown_data():
    from evlc_sim.pipeline.decoder import detect_num_bits

    for n in (8, 12, 16):
        cfg = ProtocolConfig(200, n)
        parts = []
        for k, led in enumerate([3, 0b1011 << (n - 4), (1 << n) - 2]):
            tx = Transmitter(led, 0, phase_us=1000.0 * k)
            t, lev = tx.edges(cfg, 0, 400_000)
            parts.append(ideal_led_events(t, lev, x=k))
        ev = np.concatenate(parts)
        ev = ev[np.argsort(ev["t"], kind="stable")]
        assert detect_num_bits(np.array_split(ev, 20), 1280, 720) == n


@settings(max_examples=30, deadline=None)
@given(
    ids=st.lists(st.integers(0, 2**16 - 1), min_size=1, max_size=12),
    t0=st.floats(-20_000, 20_000),
    span=st.floats(0, 30_000),
    jitter=st.sampled_from([0.0, 0.7, 3.0]),
    seed=st.integers(0, 2**31 - 1),
)
@pytest.mark.kernel_reference
def test_transmitter_bank_equals_each_transmitter(ids, t0, span, jitter, seed):
    from evlc_sim.sim.protocol import TransmitterBank

    cfg = ProtocolConfig()
    rng = np.random.default_rng(seed)
    txs = [Transmitter(i, k // 5, float(rng.uniform(-5000, 5000)), float(rng.normal(0, 50)), jitter, seed)
           for k, i in enumerate(ids)]
    eptr, t, lev = TransmitterBank(txs, cfg).edges(t0, t0 + span)
    for j, tx in enumerate(txs):
        tt, ll = tx.edges(cfg, t0, t0 + span)
        assert np.array_equal(tt, t[eptr[j]:eptr[j + 1]]) and np.array_equal(ll, lev[eptr[j]:eptr[j + 1]])
