"""``prophesee0/events.hdf5``: the E-VLC event file, written in chunks and read in time windows.

Layout (the real release's, plus two extras)::

    /raw_events/x   uint16 (N,)  column, 0..width-1     } 1-D, chunked, shuffle + gzip,
    /raw_events/y   uint16 (N,)  row, 0..height-1       } maxshape (None,)
    /raw_events/t   int64  (N,)  microseconds           }
    /raw_events/p   uint8  (N,)  polarity, 1 = ON       }
    /trigger/t      int64  (M,)  trigger edge times in microseconds
    /trigger/type   uint8  (M,)  1 = ON (rising), 0 = OFF
    /ms_to_idx      uint64 (K,)  extra: first event index with t >= k * 1000 (DSEC convention)

Index invariant: ``t[ms_to_idx[k]] >= 1000 k`` and ``t[ms_to_idx[k] - 1] < 1000 k``, with ``t`` replaced by
its running maximum when timestamps go backwards (``allow_unsorted``). Root attributes: ``width``,
``height``, ``t_unit = "us"``, ``writer = "evlc-sim <version>"``, ``n_backwards`` (events stamped below the
running maximum) and ``t_max_us``.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import h5py
import numpy as np

from ..errors import EvlcError
from ..events import EVENT_DTYPE
from .source import EventSource, MsIndexBuilder, cached_index

FIELDS = ("x", "y", "t", "p")
_FIELD_DTYPES = {"x": np.uint16, "y": np.uint16, "t": np.int64, "p": np.uint8}
DEFAULT_CHUNK = 1 << 17


class EventsWriter:
    """Append events to a new ``events.hdf5`` with bounded memory.

    Args:
        path: file to create (normally inside a temporary sequence folder).
        width, height: sensor resolution (stored as attributes, checked on append).
        chunk: HDF5 chunk length in events.
        gzip_level: gzip level (1..9); the shuffle filter is always on.
        writer: the ``writer`` root attribute.
        allow_unsorted: store events in arrival order even when a timestamp goes back in time (a readout
            that mis-stamps events under overload, as the IMX636 does). The millisecond index is then built
            on the running maximum of ``t`` and the root attribute ``n_backwards`` counts the events below
            it. When False (default), any backwards timestamp raises.
    """

    def __init__(self, path: Path, width: int, height: int, *, chunk: int = DEFAULT_CHUNK,
                 gzip_level: int = 4, writer: str = "evlc-sim", allow_unsorted: bool = False) -> None:
        self.path = Path(path)
        self.width, self.height = width, height
        self.allow_unsorted = allow_unsorted
        try:
            self._f = h5py.File(self.path, "w")
        except OSError as exc:
            raise EvlcError(f"{self.path}: cannot create the event file ({exc})") from None
        self._f.attrs.update({"width": width, "height": height, "t_unit": "us", "writer": writer})
        g = self._f.create_group("raw_events")
        self._ds = {
            k: g.create_dataset(k, shape=(0,), maxshape=(None,), dtype=_FIELD_DTYPES[k], chunks=(chunk,),
                                compression="gzip", compression_opts=gzip_level, shuffle=True)
            for k in FIELDS
        }
        tg = self._f.create_group("trigger")
        self._trig = {
            "t": tg.create_dataset("t", shape=(0,), maxshape=(None,), dtype=np.int64, chunks=(4096,)),
            "type": tg.create_dataset("type", shape=(0,), maxshape=(None,), dtype=np.uint8, chunks=(4096,)),
        }
        self.n = 0
        self._index = MsIndexBuilder(0, str(self.path))

    @property
    def n_backwards(self) -> int:
        """Events appended so far whose timestamp is below the running maximum."""
        return self._index.n_backwards

    def append(self, ev: np.ndarray) -> None:
        """Append (N,) :data:`EVENT_DTYPE` events (time-sorted unless ``allow_unsorted``).

        Raises:
            EvlcError: for a wrong dtype, coordinates out of range, a negative timestamp, or timestamps
                going backwards when ``allow_unsorted`` is False.
        """
        if ev.dtype != EVENT_DTYPE:
            raise EvlcError(f"events to write have dtype {ev.dtype}, expected {EVENT_DTYPE}")
        if len(ev) == 0:
            return
        t = ev["t"]
        if not self.allow_unsorted and (t[0] < self._index.t_max or np.any(t[1:] < t[:-1])):
            raise EvlcError(f"{self.path}: events to append go back in time (at t = {int(t[0])} us); "
                            "sort them, or pass allow_unsorted=True to store them in arrival order")
        if int(t.min()) < 0:
            raise EvlcError(f"{self.path}: negative timestamp {int(t.min())} us")
        if int(ev["x"].max()) >= self.width or int(ev["y"].max()) >= self.height:
            raise EvlcError(f"{self.path}: event coordinates outside {self.width}x{self.height}")
        n0, n1 = self.n, self.n + len(ev)
        for k in FIELDS:
            ds = self._ds[k]
            ds.resize((n1,))
            ds[n0:n1] = ev[k]
        self._index.add(t)
        self.n = n1

    def append_triggers(self, t_us: np.ndarray, kind: np.ndarray) -> None:
        """Append trigger edges: (M,) int64 times and (M,) uint8 types (1 = ON)."""
        m0 = self._trig["t"].shape[0]
        m1 = m0 + len(t_us)
        for k, v in (("t", t_us), ("type", kind)):
            self._trig[k].resize((m1,))
            self._trig[k][m0:m1] = v

    def close(self, t_end_us: int | None = None) -> None:
        """Write the millisecond index (covering up to ``t_end_us``) and close the file."""
        if self._f is None:
            return
        idx = self._index.finish(t_end_us)
        ds = self._f.create_dataset("ms_to_idx", data=idx, compression="gzip", shuffle=True)
        ds.attrs["meaning"] = "first event index whose running maximum of t is >= 1000 * k us"
        self._f.attrs["n_backwards"] = self._index.n_backwards
        if self.n:
            self._f.attrs["t_max_us"] = self._index.t_max
        self._f.close()
        self._f = None

    def __enter__(self) -> EventsWriter:
        return self

    def __exit__(self, *exc) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None


_H5_ERRORS = (OSError, KeyError, ValueError, TypeError, RuntimeError, UnicodeDecodeError, IndexError)
SCAN_CHUNK = 1 << 22
#: Largest fraction of out-of-range events that is skipped with a warning instead of refusing the file.
MAX_BAD_FRACTION = 0.01
#: Largest fraction of events stamped below the running maximum before a file is refused as not time-ordered.
MAX_BACKWARDS_FRACTION = 0.5


def _damaged(path: Path, what: str, exc: BaseException) -> EvlcError:
    return EvlcError(f"{path}: {what} cannot be read ({type(exc).__name__}: {exc}); the file is truncated or "
                     "corrupt: copy or convert it again")


class EventsFile(EventSource):
    """Read an ``events.hdf5`` (evlc-sim or real E-VLC) in time windows.

    Files written by evlc-sim are read as they are. Any other file (the real release: unknown dtypes, no
    index) is scanned once, in chunks, on first use: the scan builds the millisecond index on the running
    maximum of ``t``, counts backwards timestamps, non-integer timestamps and coordinates outside
    ``width x height``, and decides how to read the file; the result is stored beside the file
    (``events.hdf5.evlc-index.npz``, or in ``~/.cache/evlc-sim/index`` if the folder is read-only) and
    reused while the file is unchanged. Every decision is listed in :attr:`notes`.

    Decisions: float timestamps are rounded to integer microseconds; polarity is ``p > 0``; if x exceeds
    the width but the data fit with x and y exchanged (the release's "x (height)" wording), x and y are
    swapped; events outside the sensor are skipped with a warning if they are at most 1 % of the file,
    else the file is refused; backwards timestamps are kept in file order (windows are contiguous blocks).

    Args:
        path: the file.
        width, height: expected resolution (coordinates are checked against it).
        progress: print a note on stderr while scanning a large foreign file.

    Raises:
        EvlcError: if the file is missing, not HDF5, truncated or corrupt, lacks the ``/raw_events``
            datasets, has non-numeric or mismatched datasets, or has unusable coordinates or timestamps.
    """

    def __init__(self, path: str | Path, width: int = 1280, height: int = 720, *, progress: bool = True) -> None:
        self.path = Path(path)
        self.width, self.height = width, height
        self.notes: list[str] = []
        if not self.path.is_file():
            raise EvlcError(f"{self.path}: no such event file")
        if self.path.stat().st_size == 0:
            raise EvlcError(f"{self.path}: the event file is empty (0 bytes); copy or convert it again")
        try:
            self._f = h5py.File(self.path, "r")
        except _H5_ERRORS as exc:
            raise EvlcError(f"{self.path}: not a readable HDF5 file ({exc}); is the file complete?") from None
        try:
            self._open(progress)
        except EvlcError:
            self._f.close()
            raise
        except _H5_ERRORS as exc:
            self._f.close()
            raise _damaged(self.path, "the file structure", exc) from None

    def _open(self, progress: bool) -> None:
        f = self._f
        missing = [k for k in FIELDS if not isinstance(f.get(f"raw_events/{k}"), h5py.Dataset)]
        if missing:
            raise EvlcError(f"{self.path}: missing datasets {', '.join('/raw_events/' + k for k in missing)}; "
                            "an E-VLC event file has /raw_events/{x,y,t,p}")
        self._ds = {k: f[f"raw_events/{k}"] for k in FIELDS}
        for k, d in self._ds.items():
            if d.ndim != 1 or d.dtype.kind not in "iufb":
                raise EvlcError(f"{self.path}: /raw_events/{k} has dtype {d.dtype} and shape {d.shape}; expected "
                                "a 1-D numeric dataset")
        lens = {k: d.shape[0] for k, d in self._ds.items()}
        if len(set(lens.values())) != 1:
            raise EvlcError(f"{self.path}: /raw_events datasets have different lengths {lens}")
        self.n_events = lens["t"]
        self.dtypes = {k: str(d.dtype) for k, d in self._ds.items()}
        self.swap_xy = False
        self.t_is_float = self._ds["t"].dtype.kind == "f"
        self.n_out_of_range = 0
        writer = f.attrs.get("writer", "")
        writer = writer.decode(errors="replace") if isinstance(writer, bytes) else str(writer)
        self.native = (writer.startswith("evlc-sim") and isinstance(f.get("ms_to_idx"), h5py.Dataset)
                       and all(self._ds[k].dtype == _FIELD_DTYPES[k] for k in FIELDS))
        self.scanned = not self.native
        if self.native:
            w, h = (np.asarray(f.attrs.get(k, -1)).ravel() for k in ("width", "height"))
            if w.dtype.kind not in "iu" or h.dtype.kind not in "iu" or w.size != 1 or h.size != 1:
                raise EvlcError(f"{self.path}: the width and height attributes are not integers; the file is damaged")
            if (int(w[0]), int(h[0])) != (self.width, self.height):
                raise EvlcError(f"{self.path}: the event file was written for a {int(w[0])}x{int(h[0])} sensor, the "
                                f"calibration says {self.width}x{self.height}; give the calibration of this "
                                "recording (calibration.yaml or --calibration FILE)")
            cached = cached_index(self.path, self._scan_key(), None, self.notes, "event scan")
            problem = None if cached is not None else self._native_problem()
            if cached is not None or problem is not None:
                if problem is not None:
                    self.notes.append(f"written by evlc-sim but {problem}; the file was scanned and indexed like "
                                      "a foreign one")
                self.native = False
                self.notes.append("event dtypes as found: " + ", ".join(f"{k} {v}" for k, v in self.dtypes.items()))
                self._scan(progress, cached)
            else:
                self._ms = np.asarray(f["ms_to_idx"][()])
                self._ms_t0 = 0
                self.n_backwards = int(f.attrs.get("n_backwards", 0))
                self._t_max = int(f.attrs["t_max_us"]) if "t_max_us" in f.attrs else None
        else:
            self.notes.append("event dtypes as found: " + ", ".join(f"{k} {v}" for k, v in self.dtypes.items()))
            self._scan(progress)
        self._indexed()

    def _indexed(self) -> None:
        """Reading decisions once the index is known; the count of backwards stamps is noted."""
        self._filter = self.n_out_of_range > 0
        if self.n_backwards:
            msg = (f"{self.n_backwards:,} events have timestamps below an earlier event's (out-of-order "
                   "stamps); kept in file order, windows use the running maximum of t")
            self.notes.append(msg)
            if not self.native:
                warnings.warn(f"{self.path}: {msg}", stacklevel=4)

    def _native_problem(self) -> str | None:
        """What makes the root attributes or ``/ms_to_idx`` of an evlc-sim file inconsistent with its data
        (checked on the attributes, the first and last events and 64 sampled index entries), or None."""
        f, n = self._f, self.n_events
        try:
            ms = np.asarray(f["ms_to_idx"][()])
            n_back = int(f.attrs.get("n_backwards", 0))
            t_max = int(f.attrs["t_max_us"]) if "t_max_us" in f.attrs else None
        except (TypeError, ValueError, OverflowError) as exc:
            return f"a root attribute or /ms_to_idx is not a number ({exc})"
        if ms.ndim != 1 or ms.dtype.kind not in "iu" or len(ms) == 0 or int(ms.min()) < 0 or int(ms.max()) > n \
                or np.any(np.diff(ms.astype(np.int64)) < 0):
            return "/ms_to_idx is not a valid millisecond index"
        if not 0 <= n_back <= n:
            return f"its n_backwards attribute ({n_back}) is impossible"
        if not n:
            return None
        t = self._field("t", 0, 1)[0], self._field("t", n - 1, n)[0]
        if t_max is None or t_max < max(t) or (n_back == 0 and t_max != t[1]) or t[0] < 0:
            return f"its t_max_us attribute ({t_max}) does not match the events (first t {t[0]}, last t {t[1]})"
        if n_back == 0 and t[0] > t[1]:
            return "its timestamps go back in time although n_backwards is 0"
        if len(ms) < t_max // 1000 + 1:
            return f"/ms_to_idx has {len(ms)} entries but the events reach {t_max} us"
        for k in np.unique(np.linspace(0, len(ms) - 1, 64).astype(np.int64)):
            i = int(ms[k])
            if (i < n and self._field("t", i, i + 1)[0] < 1000 * k) or (i > 0 and self._field("t", i - 1, i)[0] >= 1000 * k):
                return f"/ms_to_idx[{k}] = {i} does not point at the first event of millisecond {k}"
        return None

    def verify(self, progress: bool = True) -> None:
        """Read every event once (in chunks) and check it, if that has not been done: an evlc-sim file is then
        indexed like a foreign one (stored beside it and reused), so damaged chunks, coordinates outside the
        sensor and backwards timestamps are found and counted (``evlc-sim info`` calls this)."""
        if self.scanned:
            return
        self.native = False
        self._scan(progress)
        self._indexed()

    # ------------------------------------------------------------------ scan of foreign files
    def _scan_key(self) -> list[int]:
        return [self.n_events, self.width, self.height]

    def _scan(self, progress: bool, res: dict[str, np.ndarray] | None = None) -> None:
        self.scanned = True
        if res is None:
            res = cached_index(self.path, self._scan_key(), lambda: self._scan_file(progress), self.notes,
                               "millisecond index")
        self._ms = res["ms_to_idx"]
        self._ms_t0 = int(res["t0_us"])
        self._t_max = int(res["t_max"]) if self.n_events else None
        self.n_backwards = int(res["n_backwards"])
        W, H = self.width, self.height
        x_max, y_max = int(res["x_max"]), int(res["y_max"])
        n_bad, n_bad_swapped = int(res["n_bad"]), int(res["n_bad_swapped"])
        if self.t_is_float:
            n_frac = int(res["n_fractional_t"])
            self.notes.append("timestamps stored as floating point microseconds; rounded to integers"
                              + (f" ({n_frac:,} had a fractional part)" if n_frac else " (all were integers)"))
        if n_bad and n_bad_swapped < n_bad and y_max >= H:
            self.swap_xy = True
            self.notes.append(f"x/y: max x {x_max} and max y {y_max} only fit {W}x{H} with x and y exchanged, "
                              "so /raw_events/x is read as the row and /raw_events/y as the column")
            n_bad = n_bad_swapped
        elif self.n_events:
            self.notes.append(f"x/y: x is the column, y the row (max x {x_max}, max y {y_max} fit {W}x{H})"
                              if not n_bad else f"x/y: x is the column, y the row (max x {x_max}, max y {y_max})")
        if self.n_events and int(res["t_min"]) < 0:
            raise EvlcError(f"{self.path}: negative timestamps (down to {int(res['t_min'])} us); event times are "
                            "microseconds from the start of the recording: the file is damaged or not an E-VLC file")
        if self.n_backwards > MAX_BACKWARDS_FRACTION * self.n_events:
            raise EvlcError(f"{self.path}: {self.n_backwards:,} of {self.n_events:,} events have a timestamp below an "
                            "earlier event's: the events are not in arrival order (reversed or shuffled?); sort "
                            "them by t, or convert the recording again")
        if n_bad:
            if n_bad > MAX_BAD_FRACTION * self.n_events:
                raise EvlcError(
                    f"{self.path}: {n_bad:,} of {self.n_events:,} events lie outside the {W}x{H} sensor "
                    f"(max x {x_max}, max y {y_max}), also with x and y exchanged; give a calibration file "
                    "with the right resolution, or check that this is an E-VLC event file")
            self.n_out_of_range = n_bad
            msg = f"{n_bad:,} events outside the {W}x{H} sensor are skipped"
            self.notes.append(msg)
            warnings.warn(f"{self.path}: {msg}", stacklevel=4)

    def _scan_file(self, progress: bool) -> dict[str, np.ndarray]:
        n = self.n_events
        W, H = self.width, self.height
        t0 = 0
        if n:
            t_first = self._t_chunk(0, 1)[0]
            t0 = (int(t_first) // 1000) * 1000
        builder = MsIndexBuilder(t0, str(self.path))
        x_max = y_max = 0
        n_bad = n_bad_sw = n_frac = 0
        t_min = np.iinfo(np.int64).max
        show = progress and n > 20 * SCAN_CHUNK
        for i0 in range(0, n, SCAN_CHUNK):
            i1 = min(i0 + SCAN_CHUNK, n)
            if show:
                sys.stderr.write(f"\rindexing {self.path.name} (first use): {100 * i0 / n:5.1f}%")
                sys.stderr.flush()
            traw = self._field("t", i0, i1)
            if self.t_is_float:
                if not np.all(np.isfinite(traw)):
                    raise EvlcError(f"{self.path}: {int(np.sum(~np.isfinite(traw))):,} timestamps are NaN or "
                                    f"infinite (events {i0}..{i1}); the file cannot be used")
                t = np.rint(traw)
                n_frac += int(np.count_nonzero(t != traw))
                if np.abs(t).max() > 2.0 ** 62:
                    raise EvlcError(f"{self.path}: timestamps beyond 2^62 us; the file is corrupt")
                t = t.astype(np.int64)
            else:
                if traw.dtype == np.uint64 and int(traw.max()) > 2 ** 62:
                    raise EvlcError(f"{self.path}: timestamps beyond 2^62 us; the file is corrupt")
                t = traw.astype(np.int64)
            builder.add(t)
            t_min = min(t_min, int(t.min()))
            x = self._field("x", i0, i1).astype(np.int64)
            y = self._field("y", i0, i1).astype(np.int64)
            if len(x):
                x_max, y_max = max(x_max, int(x.max())), max(y_max, int(y.max()))
                n_bad += int(np.count_nonzero((x < 0) | (y < 0) | (x >= W) | (y >= H)))
                n_bad_sw += int(np.count_nonzero((x < 0) | (y < 0) | (y >= W) | (x >= H)))
            self._field("p", i0, i1)  # every chunk must be readable
        if show:
            sys.stderr.write("\r" + " " * 60 + "\r")
        return {"ms_to_idx": builder.finish(), "t0_us": np.int64(t0), "t_max": np.int64(builder.t_max),
                "t_min": np.int64(t_min), "n_backwards": np.int64(builder.n_backwards),
                "x_max": np.int64(x_max), "y_max": np.int64(y_max), "n_bad": np.int64(n_bad),
                "n_bad_swapped": np.int64(n_bad_sw), "n_fractional_t": np.int64(n_frac)}

    # ------------------------------------------------------------------ reading
    def _field(self, k: str, i0: int, i1: int) -> np.ndarray:
        try:
            return self._ds[k][i0:i1]
        except _H5_ERRORS as exc:
            raise _damaged(self.path, f"/raw_events/{k}[{i0}:{i1}]", exc) from None

    def _t_chunk(self, i0: int, i1: int) -> np.ndarray:
        t = self._field("t", i0, i1)
        if self.native:
            return t
        if t.dtype.kind == "f":
            np.rint(t, out=t)
        return t.astype(np.int64, copy=False)

    def close(self) -> None:
        """Close the file."""
        self._f.close()

    def __enter__(self) -> EventsFile:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def t_first_us(self) -> int | None:
        """Timestamp of the first event, or None for an empty file."""
        return int(self._t_chunk(0, 1)[0]) if self.n_events else None

    @property
    def t_last_us(self) -> int | None:
        """Latest timestamp (the maximum, which is the last one unless stamps go backwards), or None."""
        if not self.n_events:
            return None
        if self._t_max is not None:
            return self._t_max
        return int(self._t_chunk(self.n_events - 1, self.n_events)[0])

    def read(self, i0: int, i1: int) -> np.ndarray:
        """Events with indices ``[i0, i1)`` as an :data:`EVENT_DTYPE` array.

        Events outside the sensor (see the class notes) are left out, so the result can be shorter.
        """
        i0, i1 = max(i0, 0), min(i1, self.n_events)
        out = np.empty(max(i1 - i0, 0), dtype=EVENT_DTYPE)
        if i1 <= i0:
            return out
        if self.native:
            for k in FIELDS:
                out[k] = self._field(k, i0, i1)
            self._check_block(out, i0)
            return out
        xs, ys = ("y", "x") if self.swap_xy else ("x", "y")
        x = self._field(xs, i0, i1)
        y = self._field(ys, i0, i1)
        if self._filter:
            keep = (x >= 0) & (y >= 0) & (x < self.width) & (y < self.height)
        out["x"] = x
        out["y"] = y
        t = self._field("t", i0, i1)
        if t.dtype.kind == "f":
            np.rint(t, out=t)
        out["t"] = t
        p = self._field("p", i0, i1)
        out["p"] = p if p.dtype == np.bool_ else p > 0
        return out[keep] if self._filter else out

    def _check_block(self, ev: np.ndarray, i0: int) -> None:
        """The streaming check of an evlc-sim file read without a scan: coordinates inside the sensor,
        polarity 0/1, t >= 0 and, if the file says none go backwards, non-decreasing t in the block."""
        x, y, t, p = ev["x"], ev["y"], ev["t"], ev["p"]
        bad = None
        if int(x.max()) >= self.width or int(y.max()) >= self.height:
            k = int(np.flatnonzero((x >= self.width) | (y >= self.height))[0])
            bad = f"event {i0 + k:,} at x = {int(x[k])}, y = {int(y[k])} lies outside the {self.width}x{self.height} sensor"
        elif int(p.max()) > 1:
            bad = f"event {i0 + int(np.argmax(p > 1)):,} has polarity {int(p.max())} (0 or 1 expected)"
        elif int(t.min()) < 0:
            bad = f"event {i0 + int(np.argmax(t < 0)):,} has a negative timestamp"
        elif self.n_backwards == 0 and len(t) > 1 and np.any(t[1:] < t[:-1]):
            k = int(np.flatnonzero(t[1:] < t[:-1])[0]) + 1
            bad = f"event {i0 + k:,} goes back in time (t = {int(t[k])} after {int(t[k - 1])} us) although the file says none do"
        if bad:
            raise EvlcError(f"{self.path}: {bad}: the file is damaged. Run `evlc-sim info` on its sequence once to scan "
                            "and index it (then such events are skipped or counted, or the file is refused), or "
                            "generate or convert it again")

    def triggers(self) -> tuple[np.ndarray, np.ndarray]:
        """All trigger edges: (M,) int64 times in us and (M,) uint8 types (1 = ON); empty if absent.

        Raises:
            EvlcError: if the trigger datasets are unreadable, non-numeric or of different lengths.
        """
        for k in ("trigger/t", "trigger/type"):
            if k in self._f and not isinstance(self._f.get(k), h5py.Dataset):
                raise EvlcError(f"{self.path}: /{k} is not a dataset; the file is damaged or not an E-VLC event file")
        if not isinstance(self._f.get("trigger/t"), h5py.Dataset):
            return np.zeros(0, np.int64), np.zeros(0, np.uint8)
        try:
            td = self._f["trigger/t"]
            if td.ndim != 1 or td.dtype.kind not in "iuf":
                raise EvlcError(f"{self.path}: /trigger/t has dtype {td.dtype}, shape {td.shape}; expected 1-D numbers")
            traw = np.asarray(td[()])
            if traw.dtype.kind == "f":
                if not np.all(np.isfinite(traw)):
                    raise EvlcError(f"{self.path}: /trigger/t holds NaN or infinite times")
                traw = np.rint(traw)
            t = traw.astype(np.int64)
            if isinstance(self._f.get("trigger/type"), h5py.Dataset):
                kd = self._f["trigger/type"]
                if kd.ndim != 1 or kd.dtype.kind not in "iufb" or kd.shape[0] != len(t):
                    raise EvlcError(f"{self.path}: /trigger/type has dtype {kd.dtype}, shape {kd.shape}; expected "
                                    f"{len(t)} numbers like /trigger/t")
                kind = (np.asarray(kd[()]) > 0).astype(np.uint8)
            else:
                kind = np.ones(len(t), np.uint8)
        except _H5_ERRORS as exc:
            raise _damaged(self.path, "/trigger", exc) from None
        return t, kind
