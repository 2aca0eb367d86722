"""Prophesee RAW codecs: round trips, slow reference decoders, independent readers, corrupt files."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference import evt2_decode_reference, evt3_decode_reference

from evlc_sim import EvlcError
from evlc_sim.events import EVENT_DTYPE, make_events
from evlc_sim.io.raw import RawFile, RawWriter, parse_header

WRAP_US = 1 << 24


def led_like_events(rng, n, t_max):
    """Sorted events with runs that share t, y and p (so the EVT 3.0 writer uses vectors)."""
    t = np.sort(rng.integers(0, t_max, n))
    x = rng.integers(0, 1280, n)
    y = rng.integers(0, 720, n)
    p = rng.integers(0, 2, n)
    # Blobs: groups of 2..20 events at one time on one row with increasing x.
    i = 0
    while i < n - 20:
        k = int(rng.integers(2, 20))
        x0 = int(rng.integers(0, 1200))
        t[i:i + k], y[i:i + k], p[i:i + k] = t[i], y[i], p[i]
        x[i:i + k] = x0 + np.sort(rng.choice(60, k, replace=False))
        i += k + int(rng.integers(0, 30))
    return make_events(x, y, t, p)


def write_raw(path, ev, evt="3.0", triggers=None, parts=3):
    with RawWriter(path, evt=evt, triggers=triggers) as w:
        for part in np.array_split(ev, parts):
            w.append(part)


def raw_words(path, evt):
    _, off = parse_header(path)
    return np.frombuffer(path.read_bytes()[off:], "<u2" if evt == "3.0" else "<u4")


@pytest.mark.parametrize("evt", ["3.0", "2.0"])
def test_round_trip_across_wraps_with_triggers(tmp_path, evt):
    rng = np.random.default_rng(1)
    ev = led_like_events(rng, 60_000, int(2.3 * WRAP_US))  # two 16.7 s wraps
    trig_t = np.arange(1000, int(2.3 * WRAP_US), 4167)
    trig_k = (np.arange(len(trig_t)) % 2 == 0).astype(np.uint8)
    path = tmp_path / "a.raw"
    write_raw(path, ev, evt, (trig_t, trig_k))
    with RawFile(path) as f:
        assert f.evt == evt and f.n_events == len(ev) and f.n_backwards == 0
        back = f.read(0, f.n_events)
        assert back.dtype == EVENT_DTYPE and back.tobytes() == ev.tobytes()
        t, k = f.triggers()
        assert np.array_equal(t, trig_t) and np.array_equal(k, trig_k)
        # Windows and random access agree with the array.
        assert np.concatenate([w for _, _, w in f.iter_windows(1_000_000)]).tobytes() == ev.tobytes()
        for t0, t1 in [(0, 10), (WRAP_US - 5000, WRAP_US + 5000), (30_000_000, 40_000_000)]:
            ref = ev[(ev["t"] >= t0) & (ev["t"] < t1)]
            assert f.window(t0, t1).tobytes() == ref.tobytes()
        for i0, i1 in [(0, 1), (12_345, 40_000), (59_990, 70_000)]:
            assert f.read(i0, i1).tobytes() == ev[i0:i1].tobytes()
    # The stored index is reused and gives the same answers.
    with RawFile(path) as f2:
        assert any("index read from" in n for n in f2.notes)
        assert f2.read(0, f2.n_events).tobytes() == ev.tobytes()
    # The slow reference decoder agrees word for word.
    ref = evt3_decode_reference if evt == "3.0" else evt2_decode_reference
    evs, trig = ref(raw_words(path, evt))
    assert np.array_equal(np.array(evs), np.stack([ev[k].astype(np.int64) for k in "xytp"], axis=1))
    assert [(a, b) for a, b, _ in trig] == list(zip(trig_t.tolist(), trig_k.tolist()))
    if evt == "3.0":
        assert np.any((raw_words(path, evt) >> 12) == 0x4)  # vectors were written


def test_independent_reader_evt3(tmp_path):
    """The ``evt3`` package (a Rust EVT 3.0 decoder) reads our files identically, triggers included."""
    evt3 = pytest.importorskip("evt3")
    rng = np.random.default_rng(2)
    ev = led_like_events(rng, 50_000, int(1.5 * WRAP_US))
    trig_t = np.arange(0, int(1.5 * WRAP_US), 8333)
    trig_k = (np.arange(len(trig_t)) % 2 == 0).astype(np.uint8)
    path = tmp_path / "b.raw"
    write_raw(path, ev, "3.0", (trig_t, trig_k))
    e, tr = evt3.decode_file_with_triggers(str(path))
    assert (e.sensor_width, e.sensor_height) == (1280, 720)
    for k, v in (("x", e.x), ("y", e.y), ("t", e.t), ("p", e.p)):
        assert np.array_equal(np.asarray(v).astype(np.int64), ev[k].astype(np.int64)), k
    assert np.array_equal(np.asarray(tr.timestamp).astype(np.int64), trig_t)
    assert np.array_equal(np.asarray(tr.value).astype(np.int64), trig_k)


def test_independent_reader_evt2(tmp_path):
    """expelliarmus reads our EVT 2.0 files identically (its EVT 3.0 time decoding differs, see README)."""
    expelliarmus = pytest.importorskip("expelliarmus")
    rng = np.random.default_rng(3)
    ev = led_like_events(rng, 30_000, 30_000_000)
    path = tmp_path / "c.raw"
    write_raw(path, ev, "2.0")
    arr = expelliarmus.Wizard(encoding="evt2", fpath=str(path)).read()
    for k in "xytp":
        assert np.array_equal(arr[k].astype(np.int64), ev[k].astype(np.int64)), k


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(0, 400), span=st.sampled_from([50, 5000, 3 * WRAP_US]),
       evt=st.sampled_from(["3.0", "2.0"]), back=st.booleans())
@pytest.mark.kernel_reference
def test_round_trip_property(tmp_path_factory, seed, n, span, evt, back):
    rng = np.random.default_rng(seed)
    ev = led_like_events(rng, n, span)
    if back and n:  # out-of-order stamps: some events up to 50 ms early
        bad = rng.random(n) < 0.1
        ev["t"][bad] = np.maximum(ev["t"][bad] - rng.integers(0, 50_000, bad.sum()), 0)
    path = tmp_path_factory.mktemp("raw") / "p.raw"
    write_raw(path, ev, evt, parts=2)
    with RawFile(path) as f:
        assert f.read(0, f.n_events).tobytes() == ev.tobytes()
        cm = np.maximum.accumulate(ev["t"]) if n else ev["t"]
        assert f.n_backwards == int(np.sum(ev["t"][1:] < cm[:-1]))
        if n:
            assert f.t_last_us == int(ev["t"].max())


def test_reader_refuses_and_reports(tmp_path):
    p = tmp_path / "e.raw"
    p.write_bytes(b"")
    with pytest.raises(EvlcError, match="empty"):
        RawFile(p)
    p.write_bytes(b"% evt 4.0\n% end\n\x00\x80")
    with pytest.raises(EvlcError, match="not supported"):
        RawFile(p)
    p.write_bytes(b"% date today\n% end\n" + b"\x00" * 64)
    with pytest.raises(EvlcError, match="names no encoding"):
        RawFile(p)
    p.write_bytes(b"% evt 3.0\n% format EVT3;height=480;width=640\n% end\n\x00\x80")
    with pytest.raises(EvlcError, match="640x480"):
        RawFile(p)
    # 0x2000-words with no TIME_HIGH: not an EVT 3.0 stream.
    p.write_bytes(b"% evt 3.0\n% end\n" + np.full(100, 0x2005, "<u2").tobytes())
    with pytest.raises(EvlcError, match="no TIME_HIGH"):
        RawFile(p)
    # Out-of-range coordinates are dropped and counted; a trailing half word is reported.
    words = np.array([0x8000, 0x6010, 0x0000 | 700, 0x2000 | 5, 0x0000 | 719, 0x2000 | 1279, 0x2000 | 1300], "<u2")
    p.write_bytes(b"% evt 3.0\n% end\n" + words.tobytes() + b"\x01")
    with RawFile(p) as f:
        assert f.n_events == 2 and f.n_bad_xy == 1
        assert f.read(0, 2)["x"].tolist() == [5, 1279] and f.read(0, 2)["t"].tolist() == [16, 16]
        assert any("outside" in n for n in f.notes) and any("trailing" in n for n in f.notes)


def test_writer_refuses_bad_events(tmp_path):
    with pytest.raises(EvlcError, match="outside"):
        with RawWriter(tmp_path / "w.raw") as w:
            w.append(make_events([1280], [0], [5], [1]))
    assert not (tmp_path / "w.raw").exists() and list(tmp_path.iterdir()) == []
    with pytest.raises(EvlcError, match="goes back"):
        with RawWriter(tmp_path / "w.raw") as w:
            w.append(make_events([1, 2], [0, 0], [5_000_000, 1_000], [1, 1]))
    with pytest.raises(EvlcError, match="dtype"):
        with RawWriter(tmp_path / "w.raw") as w:
            w.append(np.zeros(3))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.kernel_reference
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), evt=st.sampled_from(["3.0", "2.0"]))
def test_arbitrary_word_streams_match_the_reference(tmp_path_factory, data, evt):
    """Any word stream (every type, wraps, garbage) decodes like the slow reference, and never crashes."""
    if evt == "3.0":
        types = st.sampled_from([0x0, 0x1, 0x2, 0x3, 0x4, 0x5, 0x6, 0x7, 0x8, 0x9, 0xA, 0xB, 0xC, 0xD, 0xE, 0xF])
        words = data.draw(st.lists(st.tuples(types, st.integers(0, 0xFFF)), max_size=300))
        arr = np.array([(a << 12) | b for a, b in words], "<u2")
    else:
        types = st.sampled_from([0x0, 0x1, 0x8, 0xA, 0x3, 0xE])
        words = data.draw(st.lists(st.tuples(types, st.integers(0, (1 << 28) - 1)), max_size=300))
        arr = np.array([(a << 28) | b for a, b in words], "<u4")
    path = tmp_path_factory.mktemp("words") / "w.raw"
    path.write_bytes(f"% evt {evt}\n% end\n".encode() + arr.tobytes())
    ref = evt3_decode_reference if evt == "3.0" else evt2_decode_reference
    evs, trig = ref(arr)
    try:
        f = RawFile(path)
    except EvlcError as exc:
        assert "no TIME_HIGH" in str(exc) and not evs
        return
    with f:
        got = f.read(0, f.n_events)
        assert [tuple(int(v) for v in e) for e in got[["x", "y", "t", "p"]].tolist()] == evs
        t, k = f.triggers()
        assert list(zip(t.tolist(), k.tolist())) == [(a, b) for a, b, _ in trig]
