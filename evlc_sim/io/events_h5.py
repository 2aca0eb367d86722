"""``prophesee0/events.hdf5``: the E-VLC event file, written in chunks and read in time windows.

Layout (the real release's, plus two extras)::

    /raw_events/x   uint16 (N,)  column, 0..width-1     } 1-D, chunked, shuffle + gzip,
    /raw_events/y   uint16 (N,)  row, 0..height-1       } maxshape (None,)
    /raw_events/t   int64  (N,)  microseconds           }
    /raw_events/p   uint8  (N,)  polarity, 1 = ON       }
    /trigger/t      int64  (M,)  trigger edge times in microseconds
    /trigger/type   uint8  (M,)  1 = ON (rising), 0 = OFF
    /ms_to_idx      uint64 (K,)  extra: first event index with t >= k * 1000 (DSEC convention)

Index invariant: ``t[ms_to_idx[k]] >= 1000 k`` and ``t[ms_to_idx[k] - 1] < 1000 k``. Root attributes:
``width``, ``height``, ``t_unit = "us"``, ``writer = "evlc-sim <version>"``.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from ..errors import EvlcError
from ..events import EVENT_DTYPE

FIELDS = ("x", "y", "t", "p")
_FIELD_DTYPES = {"x": np.uint16, "y": np.uint16, "t": np.int64, "p": np.uint8}
DEFAULT_CHUNK = 1 << 17


class EventsWriter:
    """Append time-sorted events to a new ``events.hdf5`` with bounded memory.

    Args:
        path: file to create (normally inside a temporary sequence folder).
        width, height: sensor resolution (stored as attributes, checked on append).
        chunk: HDF5 chunk length in events.
        gzip_level: gzip level (1..9); the shuffle filter is always on.
    """

    def __init__(self, path: Path, width: int, height: int, *, chunk: int = DEFAULT_CHUNK,
                 gzip_level: int = 4, writer: str = "evlc-sim") -> None:
        self.path = Path(path)
        self.width, self.height = width, height
        self._f = h5py.File(self.path, "w")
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
        self._last_t = np.iinfo(np.int64).min
        self._ms_index: list[np.ndarray] = []
        self._next_ms = 0

    def append(self, ev: np.ndarray) -> None:
        """Append (N,) :data:`EVENT_DTYPE` events; they must not go back in time.

        Raises:
            EvlcError: for a wrong dtype, coordinates out of range or timestamps going backwards.
        """
        if ev.dtype != EVENT_DTYPE:
            raise EvlcError(f"events to write have dtype {ev.dtype}, expected {EVENT_DTYPE}")
        if len(ev) == 0:
            return
        t = ev["t"]
        if t[0] < self._last_t or np.any(t[1:] < t[:-1]):
            raise EvlcError(f"{self.path}: events to append go back in time (at t = {int(t[0])} us)")
        if t[0] < 0:
            raise EvlcError(f"{self.path}: negative timestamp {int(t[0])} us")
        if int(ev["x"].max()) >= self.width or int(ev["y"].max()) >= self.height:
            raise EvlcError(f"{self.path}: event coordinates outside {self.width}x{self.height}")
        n0, n1 = self.n, self.n + len(ev)
        for k in FIELDS:
            ds = self._ds[k]
            ds.resize((n1,))
            ds[n0:n1] = ev[k]
        last_ms = int(t[-1]) // 1000
        if last_ms >= self._next_ms:
            ms = np.arange(self._next_ms, last_ms + 1, dtype=np.int64)
            self._ms_index.append(n0 + np.searchsorted(t, ms * 1000, side="left").astype(np.uint64))
            self._next_ms = last_ms + 1
        self.n = n1
        self._last_t = int(t[-1])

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
        end_ms = (max(t_end_us or 0, self._last_t + 1 if self.n else 0) + 999) // 1000
        if end_ms >= self._next_ms:
            self._ms_index.append(np.full(end_ms - self._next_ms + 1, self.n, dtype=np.uint64))
        idx = np.concatenate(self._ms_index) if self._ms_index else np.zeros(1, np.uint64)
        ds = self._f.create_dataset("ms_to_idx", data=idx, compression="gzip", shuffle=True)
        ds.attrs["meaning"] = "first event index with t >= 1000 * k us"
        self._f.close()
        self._f = None

    def __enter__(self) -> "EventsWriter":
        return self

    def __exit__(self, *exc) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None


class EventsFile:
    """Read an ``events.hdf5`` (synthetic or real) in time windows.

    Args:
        path: the file.
        width, height: expected resolution (coordinates are checked against it).

    Raises:
        EvlcError: if the file is missing, not HDF5, or lacks the ``/raw_events`` datasets.
    """

    def __init__(self, path: str | Path, width: int = 1280, height: int = 720) -> None:
        self.path = Path(path)
        self.width, self.height = width, height
        if not self.path.is_file():
            raise EvlcError(f"{self.path}: no such event file")
        try:
            self._f = h5py.File(self.path, "r")
        except OSError as exc:
            raise EvlcError(f"{self.path}: not a readable HDF5 file ({exc}); is the file complete?") from None
        missing = [k for k in FIELDS if f"raw_events/{k}" not in self._f]
        if missing:
            self._f.close()
            raise EvlcError(f"{self.path}: missing datasets {', '.join('/raw_events/' + k for k in missing)}")
        self._ds = {k: self._f[f"raw_events/{k}"] for k in FIELDS}
        lens = {k: d.shape[0] for k, d in self._ds.items()}
        if len(set(lens.values())) != 1:
            self._f.close()
            raise EvlcError(f"{self.path}: /raw_events datasets have different lengths {lens}")
        self.n_events = lens["t"]
        self._ms = self._f["ms_to_idx"][()] if "ms_to_idx" in self._f else None

    def close(self) -> None:
        """Close the file."""
        self._f.close()

    def __enter__(self) -> "EventsFile":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def t_first_us(self) -> int | None:
        """Timestamp of the first event, or None for an empty file."""
        return int(self._ds["t"][0]) if self.n_events else None

    @property
    def t_last_us(self) -> int | None:
        """Timestamp of the last event, or None for an empty file."""
        return int(self._ds["t"][self.n_events - 1]) if self.n_events else None

    def read(self, i0: int, i1: int) -> np.ndarray:
        """Events with indices ``[i0, i1)`` as an :data:`EVENT_DTYPE` array."""
        i0, i1 = max(i0, 0), min(i1, self.n_events)
        out = np.empty(max(i1 - i0, 0), dtype=EVENT_DTYPE)
        if i1 > i0:
            for k in FIELDS:
                out[k] = self._ds[k][i0:i1]
        return out

    def index_at(self, t_us: int) -> int:
        """Index of the first event with ``t >= t_us``."""
        if self.n_events == 0:
            return 0
        t_ds = self._ds["t"]
        if self._ms is not None and len(self._ms) > 0:
            k = int(t_us) // 1000
            if k < 0:
                return 0
            if k + 1 < len(self._ms):
                lo, hi = int(self._ms[k]), int(self._ms[k + 1])
            elif k < len(self._ms):
                lo, hi = int(self._ms[k]), self.n_events
            else:
                lo, hi = int(self._ms[-1]), self.n_events
            lo, hi = min(lo, self.n_events), min(hi, self.n_events)
            if hi > lo:
                return lo + int(np.searchsorted(t_ds[lo:hi], t_us, side="left"))
            return lo
        lo, hi = 0, self.n_events  # binary search with point reads
        while hi - lo > 65536:
            mid = (lo + hi) // 2
            if int(t_ds[mid]) < t_us:
                lo = mid + 1
            else:
                hi = mid
        return lo + int(np.searchsorted(t_ds[lo:hi], t_us, side="left"))

    def window(self, t0_us: int, t1_us: int) -> np.ndarray:
        """Events with ``t0_us <= t < t1_us``."""
        return self.read(self.index_at(t0_us), self.index_at(t1_us))

    def iter_windows(self, window_us: int, t0_us: int | None = None, t1_us: int | None = None,
                     ) -> Iterator[tuple[int, int, np.ndarray]]:
        """Yield ``(t0, t1, events)`` for consecutive windows of ``window_us`` covering the file.

        Memory is bounded by the largest window; indices are found once per window.
        """
        if window_us <= 0:
            raise EvlcError(f"window length must be positive, got {window_us} us")
        if self.n_events == 0:
            return
        start = (self.t_first_us if t0_us is None else t0_us)
        stop = (self.t_last_us + 1 if t1_us is None else t1_us)
        i0 = self.index_at(start)
        a = start
        while a < stop:
            b = min(a + window_us, stop)
            i1 = self.index_at(b)
            yield a, b, self.read(i0, i1)
            i0, a = i1, b

    def triggers(self) -> tuple[np.ndarray, np.ndarray]:
        """All trigger edges: (M,) int64 times in us and (M,) uint8 types (1 = ON); empty if absent."""
        if "trigger/t" not in self._f:
            return np.zeros(0, np.int64), np.zeros(0, np.uint8)
        t = np.asarray(self._f["trigger/t"][()]).astype(np.int64)
        kind = (np.asarray(self._f["trigger/type"][()]).astype(np.uint8)
                if "trigger/type" in self._f else np.ones(len(t), np.uint8))
        return t, kind

