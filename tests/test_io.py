import h5py
import numpy as np
import pytest

from evlc_sim import EvlcError
from evlc_sim.events import EVENT_DTYPE, make_events
from evlc_sim.io.atomic import atomic_dir
from evlc_sim.io.cvat import Annotations, read_cvat, write_cvat
from evlc_sim.io.events_h5 import EventsFile, EventsWriter
from evlc_sim.io.sequence import Sequence, read_led_maps
from evlc_sim.io.writer import write_led_map


def random_events(n, seed=0, t_max=3_000_000):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.integers(0, t_max, n))
    return make_events(rng.integers(0, 1280, n), rng.integers(0, 720, n), t, rng.integers(0, 2, n))


def test_writer_reader_round_trip_bit_identical(tmp_path):
    ev = random_events(300_000)
    path = tmp_path / "events.hdf5"
    with EventsWriter(path, 1280, 720, chunk=4096) as w:
        for part in np.array_split(ev, 7):
            w.append(part)
        w.append_triggers(np.array([10, 4177, 8343]), np.array([1, 0, 1], np.uint8))
        w.close(3_000_000)
    with EventsFile(path) as f:
        back = f.read(0, f.n_events)
        assert back.dtype == EVENT_DTYPE
        assert back.tobytes() == ev.tobytes()
        t, kind = f.triggers()
        assert t.tolist() == [10, 4177, 8343] and kind.tolist() == [1, 0, 1]
        # Windows tile the stream exactly.
        parts = [w for _, _, w in f.iter_windows(25_000)]
        assert np.concatenate(parts).tobytes() == ev.tobytes()
        for t0, t1 in [(0, 1), (1234, 567_890), (2_999_000, 3_100_000), (5_000_000, 6_000_000)]:
            win = f.window(t0, t1)
            ref = ev[(ev["t"] >= t0) & (ev["t"] < t1)]
            assert win.tobytes() == ref.tobytes()
    # Plain h5py sees the E-VLC keys and the index invariant holds.
    with h5py.File(path) as h:
        assert set(h["raw_events"]) == {"x", "y", "t", "p"}
        assert set(h["trigger"]) == {"t", "type"}
        t = h["raw_events/t"][()]
        idx = h["ms_to_idx"][()]
        for k in range(0, len(idx), 97):
            i = int(idx[k])
            assert i == len(t) or t[i] >= 1000 * k
            assert i == 0 or t[i - 1] < 1000 * k


def test_writer_refuses_backwards_and_out_of_range(tmp_path):
    with EventsWriter(tmp_path / "e.hdf5", 1280, 720) as w:
        w.append(make_events([1], [1], [100], [1]))
        with pytest.raises(EvlcError, match="back in time"):
            w.append(make_events([1], [1], [99], [1]))
        with pytest.raises(EvlcError, match="outside"):
            w.append(make_events([1280], [1], [200], [1]))


def test_reader_refuses_non_hdf5_and_missing_datasets(tmp_path):
    p = tmp_path / "x.hdf5"
    p.write_bytes(b"not an hdf5 file at all")
    with pytest.raises(EvlcError, match="not a readable HDF5"):
        EventsFile(p)
    with h5py.File(p, "w") as h:
        h["raw_events/x"] = np.zeros(3, np.uint16)
    with pytest.raises(EvlcError, match="missing datasets"):
        EventsFile(p)


def test_cvat_round_trip(tmp_path):
    ann = Annotations(np.array([21, 21, 21, 7]), np.array([0, 1, 3, 2]),
                      np.array([[615.5, 197.87, 624.62, 208.8]] * 4))
    p = tmp_path / "annotation.yaml"
    write_cvat(p, ann, n_frames=5, width=1280, height=720)
    text = p.read_text()
    assert '<track id="0" label="LED-7"' in text and 'outside="1"' in text
    back = read_cvat(p)
    order = np.lexsort((back.frame, back.led_id))
    ref = np.lexsort((ann.frame, ann.led_id))
    assert back.led_id[order].tolist() == ann.led_id[ref].tolist()
    assert back.frame[order].tolist() == ann.frame[ref].tolist()
    assert np.allclose(back.box[order], ann.box[ref], atol=0.005)


def test_led_map_round_trip(tmp_path):
    leds = {21: np.array([-8.967055952338944, 0.8104301314442308, 1.493524872]), 3: np.array([0.0, 1.0, 2.0])}
    (tmp_path / "references").mkdir()
    write_led_map(tmp_path / "references" / "leds.json", leds)
    back = read_led_maps(tmp_path / "references")
    assert set(back) == {3, 21} and np.array_equal(back[21], leds[21])


def test_atomic_dir_leaves_nothing_on_failure(tmp_path):
    out = tmp_path / "seq"
    with pytest.raises(RuntimeError):
        with atomic_dir(out) as tmp:
            (tmp / "partial").write_text("x")
            raise RuntimeError("crash")
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_sequence_reader_on_synthetic(static_sequence):
    with Sequence.open(static_sequence) as seq:
        s = seq.summary()
        assert s["synthetic"] and s["events"] > 0 and len(s["leds"]) == 4
        assert s["triggers_on"] == 36 and s["frames"] == 12 and s["gt_poses"] == 30
        assert s["annotation_boxes"] == 4 * 36
        T = seq.gt_camera_pose(np.array([0, 150_000]))
        assert T.shape == (2, 4, 4) and np.allclose(T[0, :3, :3] @ T[0, :3, :3].T, np.eye(3))
    with pytest.raises(EvlcError, match="not a sequence folder"):
        Sequence.open(static_sequence / "references")


def test_annotation_boxes_contain_projected_leds(static_sequence):
    with Sequence.open(static_sequence) as seq:
        cam = seq.calibration.event
        T = seq.gt_camera_pose(seq.on_triggers_us[:1])[0]
        ann = seq.annotations
        for led_id, pos in seq.led_map.items():
            p_cam = np.linalg.inv(T) @ np.append(pos, 1.0)
            u, v = cam.project(p_cam[None, :3])[0] + 0.5  # CVAT pixel-edge coordinates
            b = ann.box[(ann.led_id == led_id) & (ann.frame == 0)]
            assert len(b) == 1
            xtl, ytl, xbr, ybr = b[0]
            assert xtl < u < xbr and ytl < v < ybr


def _running_max_index_ref(t, k):
    """Slow reference: first index whose running max of t is >= 1000 k."""
    m = -1
    for i, v in enumerate(t):
        m = max(m, int(v))
        if m >= 1000 * k:
            return i
    return len(t)


def test_writer_allow_unsorted_index_on_running_max(tmp_path):
    rng = np.random.default_rng(3)
    ev = random_events(50_000, seed=3, t_max=200_000)
    # Mis-stamp 2 % of the events: up to 3 ms earlier than their place in the stream.
    bad = rng.random(len(ev)) < 0.02
    ev["t"][bad] = np.maximum(ev["t"][bad] - rng.integers(1, 3000, bad.sum()), 0)
    t = ev["t"]
    cm = np.maximum.accumulate(t)
    n_back_ref = int(sum(1 for i in range(1, len(t)) if t[i] < cm[i - 1]))
    path = tmp_path / "e.hdf5"
    with EventsWriter(path, 1280, 720) as w:
        with pytest.raises(EvlcError, match="back in time.*allow_unsorted"):
            w.append(ev)
    with EventsWriter(path, 1280, 720, allow_unsorted=True) as w:
        for part in np.array_split(ev, 5):
            w.append(part)
        w.close()
    with h5py.File(path) as h:
        assert int(h.attrs["n_backwards"]) == n_back_ref > 0
        idx = h["ms_to_idx"][()]
        assert h["raw_events/t"][()].tobytes() == t.tobytes()  # arrival order kept
    for k in list(range(0, 30)) + list(range(30, len(idx), 13)):
        assert int(idx[k]) == _running_max_index_ref(t, k)
    with EventsFile(path) as f:
        assert f.n_backwards == n_back_ref and f.t_last_us == int(t.max())
        for t0, t1 in [(0, 1000), (1234, 56_789), (150_000, 250_000)]:
            i0 = _running_max_index_ref(t, 0) if t0 == 0 else next(i for i in range(len(t)) if cm[i] >= t0)
            i1 = next((i for i in range(len(t)) if cm[i] >= t1), len(t))
            assert f.window(t0, t1).tobytes() == ev[i0:i1].tobytes()
        assert np.concatenate([w for _, _, w in f.iter_windows(7_000)]).tobytes() == ev.tobytes()
