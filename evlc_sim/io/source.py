"""What every event reader shares: the millisecond index and windowed access on top of ``read``.

:class:`MsIndexBuilder` builds the index from timestamps in arrival order; :class:`EventSource` gives
``index_at``, ``window`` and ``iter_windows`` to any reader that implements ``read(i0, i1)`` and
``_t_chunk(i0, i1)`` and sets ``n_events``, ``n_backwards``, ``_ms`` and ``_ms_t0``.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ..errors import EvlcError
from ..kernels.evt import running_max_index
from .atomic import atomic_path


def index_path(path: Path) -> Path:
    """Where the index of a foreign event file is kept: beside it, else in the user cache."""
    beside = path.with_name(path.name + ".evlc-index.npz")
    if os.access(path.parent, os.W_OK):
        return beside
    key = hashlib.sha1(str(path.resolve()).encode()).hexdigest()[:16]
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "evlc-sim" / "index"
    return cache / f"{key}.npz"


def cached_index(path: Path, key: list[int], build, notes: list[str], what: str = "index",
                 ) -> dict[str, np.ndarray] | None:
    """Load the stored index of ``path`` if its ``key`` matches (file size, mtime, ...), else ``build()`` it
    and store it (see :func:`index_path`); the outcome is appended to ``notes``. With ``build=None`` only
    look: None when there is no matching stored index."""
    st = path.stat()
    key_arr = np.array([st.st_size, st.st_mtime_ns, *key], np.int64)
    ipath = index_path(path)
    if ipath.is_file():
        try:
            with np.load(ipath) as z:
                if np.array_equal(z["key"], key_arr):
                    notes.append(f"{what} read from {ipath}")
                    return {k: z[k] for k in z.files}
        except (OSError, ValueError, KeyError, EOFError, RuntimeError):
            pass
    if build is None:
        return None
    res = build()
    res["key"] = key_arr
    try:
        ipath.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(ipath) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, **res)
        notes.append(f"{what} built on first use and stored in {ipath}")
    except OSError:
        notes.append(f"{what} built in memory (could not store it beside the file or in the cache)")
    return res


#: Longest time span (ms) an index may cover: 24 hours.
MAX_SPAN_MS = 24 * 3600 * 1000


class MsIndexBuilder:
    """Build ``/ms_to_idx`` incrementally from chunks of timestamps in arrival order.

    Entry ``k`` is the index of the first event whose *running maximum* of ``t`` is ``>= t0_us + 1000 k``.
    For time-sorted events this is DSEC's index (first event with ``t >= 1000 k``); with out-of-order stamps
    a window read stays one contiguous block of the file. Also counts ``n_backwards``, the events whose
    ``t`` is below the running maximum of the events before them.

    Args:
        t0_us: time of entry 0 (0 for evlc-sim files; the first millisecond of the data for real files).
        where: file name for error messages.

    Raises:
        EvlcError: (from :meth:`add`) when the timestamps span more than :data:`MAX_SPAN_MS` (a corrupt
            file or a time unit other than microseconds), which would make the index absurdly large.
    """

    def __init__(self, t0_us: int = 0, where: str = "events") -> None:
        self.t0_us = int(t0_us)
        self.where = where
        self.n = 0
        self.n_backwards = 0
        self.t_max = np.iinfo(np.int64).min
        self._parts: list[np.ndarray] = []
        self._next_ms = 0

    def add(self, t: np.ndarray) -> None:
        """Account for the next (N,) int64 timestamps."""
        if len(t) == 0:
            return
        t = np.ascontiguousarray(t, np.int64)
        t_hi = max(int(t.max()), self.t_max)
        last_ms = (t_hi - self.t0_us) // 1000
        if last_ms > MAX_SPAN_MS or int(t.min()) < self.t0_us - 1000 * MAX_SPAN_MS:
            raise EvlcError(f"{self.where}: timestamps span more than {MAX_SPAN_MS / 3.6e6:.0f} hours (up to "
                            f"{t_hi} us); the file is corrupt or t is not in microseconds")
        out = np.empty(max(last_ms + 1 - self._next_ms, 0), np.uint64)
        t_max, n_back, self._next_ms, k = running_max_index(t, self.t_max, self.t0_us, self._next_ms, self.n, out)
        if k:
            self._parts.append(out[:k])
        self.n_backwards += int(n_back)
        self.n += len(t)
        self.t_max = int(t_max)

    def finish(self, t_end_us: int | None = None) -> np.ndarray:
        """(K,) uint64 index covering the data (and up to ``t_end_us`` if given)."""
        end = max(t_end_us if t_end_us is not None else self.t0_us, self.t_max + 1 if self.n else self.t0_us)
        end_ms = (end - self.t0_us + 999) // 1000
        parts = list(self._parts)
        if end_ms >= self._next_ms:
            parts.append(np.full(end_ms - self._next_ms + 1, self.n, dtype=np.uint64))
        return np.concatenate(parts) if parts else np.zeros(1, np.uint64)


class EventSource:
    """Windowed access over an indexed event stream (base of :class:`EventsFile` and :class:`RawFile`).

    Attributes:
        path: the file.
        n_events: number of (usable) events.
        n_backwards: events stamped below the running maximum of the events before them.
        notes: decisions the reader took about this file, for ``evlc-sim info``.
    """

    path: Path
    n_events: int
    n_backwards: int
    notes: list[str]
    _ms: np.ndarray
    _ms_t0: int

    def read(self, i0: int, i1: int) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _t_chunk(self, i0: int, i1: int) -> np.ndarray:
        return self.read(i0, i1)["t"]

    @property
    def t_first_us(self) -> int | None:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def t_last_us(self) -> int | None:  # pragma: no cover - abstract
        raise NotImplementedError

    def index_at(self, t_us: int) -> int:
        """Index of the first event whose running maximum of ``t`` is ``>= t_us`` (first ``t >= t_us`` for
        time-sorted files)."""
        if self.n_events == 0:
            return 0
        k = (int(t_us) - self._ms_t0) // 1000
        if k < 0:
            return 0
        ms = self._ms
        if k + 1 < len(ms):
            lo, hi = int(ms[k]), int(ms[k + 1])
        elif k < len(ms):
            lo, hi = int(ms[k]), self.n_events
        else:
            lo, hi = int(ms[-1]), self.n_events
        lo, hi = min(lo, self.n_events), min(hi, self.n_events)
        if hi <= lo:
            return lo
        t = self._t_chunk(lo, hi)
        if self.n_backwards:
            t = np.maximum.accumulate(t)
        return lo + int(np.searchsorted(t, t_us, side="left"))

    def verify(self, progress: bool = True) -> None:
        """Read and check every event once if opening did not (see :meth:`EventsFile.verify`)."""

    def _checked(self, t0_us: int, t1_us: int, ev: np.ndarray) -> np.ndarray:
        """``ev``, after checking that a time-sorted file's window holds only its own times (a wrong index)."""
        if self.n_backwards == 0 and len(ev) and (int(ev["t"][0]) < t0_us or int(ev["t"][-1]) >= t1_us):
            raise EvlcError(f"{self.path}: the millisecond index does not match the timestamps (window {t0_us}.."
                            f"{t1_us} us holds t = {int(ev['t'][0])}..{int(ev['t'][-1])}); the file is damaged: "
                            "generate or convert it again")
        return ev

    def window(self, t0_us: int, t1_us: int) -> np.ndarray:
        """Events with ``t0_us <= t < t1_us`` (by running maximum of ``t`` if stamps go backwards)."""
        return self._checked(t0_us, t1_us, self.read(self.index_at(t0_us), self.index_at(t1_us)))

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
            yield a, b, self._checked(a, b, self.read(i0, i1))
            i0, a = i1, b


def open_events(path: str | Path, width: int = 1280, height: int = 720, *, evt: str | None = None) -> EventSource:
    """Open an event file by its suffix: ``.raw`` as a :class:`~evlc_sim.io.raw.RawFile`, ``.hdf5`` or
    ``.h5`` as an :class:`~evlc_sim.io.events_h5.EventsFile`."""
    from .events_h5 import EventsFile
    from .raw import RawFile

    path = Path(path)
    if path.suffix.lower() == ".raw":
        return RawFile(path, width, height, evt=evt)
    if path.suffix.lower() in (".hdf5", ".h5"):
        return EventsFile(path, width, height)
    raise EvlcError(f"{path}: unknown event file type {path.suffix!r}; expected .raw, .hdf5 or .h5")
