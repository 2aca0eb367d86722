"""A corpus of damaged event files: the loaders raise EvlcError (or read what is usable), never anything else."""

import warnings

import h5py
import numpy as np
import pytest

from evlc_sim import EvlcError
from evlc_sim.cli import main
from evlc_sim.events import make_events
from evlc_sim.io.events_h5 import EventsFile, EventsWriter
from evlc_sim.io.raw import RawFile, RawWriter


def _ev(n=20_000, seed=0):
    rng = np.random.default_rng(seed)
    return make_events(rng.integers(0, 1280, n), rng.integers(0, 720, n), np.sort(rng.integers(0, 2_000_000, n)),
                       rng.integers(0, 2, n))


def _exercise(f):
    """Touch everything a user would: counts, windows, random reads, triggers."""
    n = 0
    for _, _, w in f.iter_windows(100_000):
        n += len(w)
    f.read(0, 100)
    f.window(500_000, 600_000)
    f.triggers()
    return n


def _try(open_fn, path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            with open_fn(path) as f:
                _exercise(f)
        except EvlcError as exc:
            assert str(exc)  # one clear message
            return "refused"
    return "read"


@pytest.fixture(scope="module")
def good_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("good")
    ev = _ev()
    h5 = d / "events.hdf5"
    with EventsWriter(h5, 1280, 720, chunk=2048) as w:
        w.append(ev)
        w.append_triggers(np.arange(0, 2_000_000, 8333), np.ones(241, np.uint8))
        w.close()
    raw = d / "events.raw"
    with RawWriter(raw, triggers=(np.arange(0, 2_000_000, 8333), np.ones(241, np.uint8))) as w:
        w.append(ev)
    return h5.read_bytes(), raw.read_bytes()


@pytest.mark.parametrize("kind", ["hdf5", "raw"])
def test_truncated_and_flipped_files_only_raise_evlc_error(tmp_path, good_files, kind):
    data = good_files[0] if kind == "hdf5" else good_files[1]
    opener = EventsFile if kind == "hdf5" else RawFile
    rng = np.random.default_rng(7 if kind == "hdf5" else 8)
    outcomes = []
    for trial in range(24):
        buf = bytearray(data)
        if trial == 0:  # inside the header (RAW) / the superblock (HDF5)
            buf = buf[:40]
        elif trial % 2 == 0:  # truncated at a random offset
            buf = buf[: int(rng.integers(0, len(buf)))]
        else:  # a burst of flipped bytes somewhere
            for pos in rng.integers(0, len(buf), int(rng.integers(1, 40))):
                buf[pos] ^= int(rng.integers(1, 256))
        p = tmp_path / f"c{trial}.{kind}"
        p.write_bytes(bytes(buf))
        outcomes.append(_try(opener, p))
    assert outcomes[0] == "refused"
    if kind == "hdf5":
        assert outcomes.count("refused") > 6  # the corpus does hit broken files
    # (A RAW file is a word stream: a truncated or damaged one stays decodable up to the damage.)


def test_wrong_dtypes_and_shapes_in_hdf5(tmp_path):
    cases = {
        "strings": {"x": np.array([b"a", b"b"]), "y": np.zeros(2), "t": np.zeros(2), "p": np.zeros(2)},
        "compound": {"x": np.zeros(2, [("a", "i4")]), "y": np.zeros(2), "t": np.zeros(2), "p": np.zeros(2)},
        "2d": {"x": np.zeros((2, 2)), "y": np.zeros(2), "t": np.zeros(2), "p": np.zeros(2)},
        "lengths": {"x": np.zeros(3), "y": np.zeros(2), "t": np.zeros(2), "p": np.zeros(2)},
        "nan_t": {"x": np.zeros(2), "y": np.zeros(2), "t": np.array([0.0, np.nan]), "p": np.zeros(2)},
        "huge_t": {"x": np.zeros(2), "y": np.zeros(2), "t": np.array([0, 2**63 - 1], np.int64), "p": np.zeros(2)},
        "group_not_dataset": None,
    }
    for name, fields in cases.items():
        p = tmp_path / f"{name}.hdf5"
        with h5py.File(p, "w") as h:
            if fields is None:
                h.create_group("raw_events/x")
                for k in "ytp":
                    h[f"raw_events/{k}"] = np.zeros(2)
            else:
                for k, v in fields.items():
                    h[f"raw_events/{k}"] = v
        with pytest.raises(EvlcError):
            with EventsFile(p) as f:
                _exercise(f)
    # A corrupt native index and bad trigger datasets.
    p = tmp_path / "badidx.hdf5"
    with EventsWriter(p, 1280, 720) as w:
        w.append(_ev(100))
        w.close()
    with h5py.File(p, "a") as h:
        del h["ms_to_idx"]
        h["ms_to_idx"] = np.array([5, 3, 10**9], np.uint64)
    # A corrupt index in a file written by evlc-sim is not trusted: the file is scanned like a foreign one.
    with EventsFile(p) as f:
        assert any("/ms_to_idx is not a valid millisecond index" in n and "scanned" in n for n in f.notes)
        assert f.read(0, f.n_events).tobytes() == _ev(100).tobytes()
        assert f.window(0, 2_000_000).tobytes() == _ev(100).tobytes()
    p2 = tmp_path / "badtrig.hdf5"
    with EventsWriter(p2, 1280, 720) as w:
        w.append(_ev(100))
        w.close()
    with h5py.File(p2, "a") as h:
        del h["trigger/type"]
        h["trigger/type"] = np.zeros(7, np.uint8)
    with EventsFile(p2) as f, pytest.raises(EvlcError, match="trigger/type"):
        f.triggers()


def test_empty_files_and_cli_has_no_traceback(tmp_path, capsys):
    (tmp_path / "seq" / "prophesee0").mkdir(parents=True)
    (tmp_path / "seq" / "prophesee0" / "events.hdf5").write_bytes(b"")
    assert main(["info", str(tmp_path / "seq")]) == 1
    err = capsys.readouterr().err
    assert "empty" in err and "Traceback" not in err and err.count("\n") == 1
    (tmp_path / "seq" / "prophesee0" / "events.hdf5").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00" * 100)
    assert main(["info", str(tmp_path / "seq")]) == 1
    assert "not a readable HDF5" in capsys.readouterr().err
    # A valid but empty event file is a sequence with no events.
    with EventsWriter(tmp_path / "seq" / "prophesee0" / "events.hdf5", 1280, 720) as w:
        w.close()
    assert main(["info", str(tmp_path / "seq")]) == 0
    assert "0 (" in capsys.readouterr().out
