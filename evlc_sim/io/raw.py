"""Prophesee RAW files (EVT 3.0 and EVT 2.0): streamed reading with a stored index, and EVT 3.0/2.0 writing.

A RAW file is an ASCII header of ``% key value`` lines (ended by ``% end`` or by the first line that does not
start with ``% ``) followed by little-endian words: 16-bit for EVT 3.0, 32-bit for EVT 2.0. The word codecs
are numba state machines (:mod:`evlc_sim.kernels.evt`).

:class:`RawFile` decodes the file once on first use, in spans of :data:`SPAN_WORDS` words, and stores the
decoder state at every span start, the millisecond index (on the running maximum of ``t``) and the
triggers beside the file (``<name>.raw.evlc-index.npz``). Any window is then decoded from the nearest span
start, so reading is streamed with bounded memory and random access costs at most one span. The reader
follows OpenEB's decoders: words before the first TIME_HIGH are skipped (and CD words before the first
ADDR_Y, whose row is unknown), a TIME_HIGH that drops by
(almost) a full period counts a wrap (EVT 3.0: 2^24 us = 16.777216 s), smaller drops are out-of-order
stamps; events outside the sensor are dropped and counted.

:class:`RawWriter` writes an EVT 3.0 (default) or EVT 2.0 file with the EVK4 header, every intermediate
TIME_HIGH (as the sensor emits them), vectorised runs of pixels that share a timestamp and row, and the
trigger edges (EXT_TRIGGER, channel 0) interleaved in time order.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from pathlib import Path

import numpy as np

from ..errors import EvlcError
from ..events import EVENT_DTYPE
from ..kernels import evt as K
from .atomic import tmp_name
from .source import EventSource, MsIndexBuilder, cached_index

#: Words per decoding span (the unit of random access and of the stored decoder states).
SPAN_WORDS = 1 << 16
MAX_HEADER_BYTES = 1 << 20
INDEX_VERSION = 1
#: Largest backwards step (us) the EVT 3.0 writer stores: a larger drop would read as a 16.7 s wrap.
MAX_BACKWARDS_US = 1_000_000


def _word_dtype(evt: str) -> np.dtype:
    return np.dtype("<u2") if evt == "3.0" else np.dtype("<u4")


def parse_header(path: Path) -> tuple[dict[str, str], int]:
    """Read the ``% key value`` header of a RAW file.

    Returns:
        (header mapping, byte offset of the first data word).

    Raises:
        EvlcError: if the file cannot be read.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(MAX_HEADER_BYTES)
    except OSError as exc:
        raise EvlcError(f"{path}: cannot read ({exc})") from None
    header: dict[str, str] = {}
    pos = 0
    while head.startswith(b"% ", pos):
        nl = head.find(b"\n", pos)
        if nl < 0:
            raise EvlcError(f"{path}: the RAW header is not terminated (file truncated inside the header?)")
        line = head[pos + 2:nl].decode("ascii", errors="replace").strip()
        pos = nl + 1
        if line == "end":
            break
        key, _, value = line.partition(" ")
        header[key] = value.strip()
    return header, pos


def header_evt(header: dict[str, str], path: Path, evt: str | None = None) -> str:
    """The encoding ``"3.0"`` or ``"2.0"`` named by the header (or forced with ``evt``)."""
    if evt is None:
        fmt = header.get("format", "").split(";")[0].strip().upper()
        evt = {"EVT3": "3.0", "EVT2": "2.0", "EVT21": "2.1"}.get(fmt) or header.get("evt")
    if evt is None:
        raise EvlcError(f"{path}: the RAW header names no encoding ('% evt' or '% format'); convert it with the "
                        "encoding given, e.g. `evlc-sim convert FILE.raw --evt 3.0 --out events.hdf5` (or 2.0), "
                        "or add a '% evt 3.0' header line")
    if evt not in ("3.0", "2.0"):
        raise EvlcError(f"{path}: RAW encoding EVT {evt} is not supported (only EVT 3.0 and EVT 2.0)")
    return evt


def header_geometry(header: dict[str, str]) -> tuple[int, int] | None:
    """(width, height) from ``% format ...;width=W;height=H`` or ``% geometry WxH``, or None."""
    fmt = dict(kv.split("=", 1) for kv in header.get("format", "").split(";")[1:] if "=" in kv)
    try:
        if "width" in fmt and "height" in fmt:
            return int(fmt["width"]), int(fmt["height"])
        if "geometry" in header:
            w, h = header["geometry"].lower().split("x")
            return int(w), int(h)
    except ValueError:
        return None
    return None


class RawFile(EventSource):
    """Read a Prophesee RAW file (EVT 3.0 / 2.0) in time windows, like :class:`EventsFile`.

    Args:
        path: the ``.raw`` file.
        width, height: sensor resolution; the header's geometry must agree when it has one.
        evt: force the encoding (``"3.0"`` or ``"2.0"``) when the header does not name it.
        progress: print a note on stderr while indexing a large file.

    Raises:
        EvlcError: for a missing, empty or unreadable file, an unknown encoding, a geometry that does not
            match, or a file with no decodable event stream.
    """

    def __init__(self, path: str | Path, width: int = 1280, height: int = 720, *, evt: str | None = None,
                 progress: bool = True) -> None:
        self.path = Path(path)
        self.notes: list[str] = []
        if not self.path.is_file():
            raise EvlcError(f"{self.path}: no such RAW file")
        size = self.path.stat().st_size
        if size == 0:
            raise EvlcError(f"{self.path}: the RAW file is empty (0 bytes); copy or record it again")
        self.header, self.data_offset = parse_header(self.path)
        self.evt = header_evt(self.header, self.path, evt)
        geo = header_geometry(self.header)
        if geo is not None and geo != (width, height):
            raise EvlcError(f"{self.path}: the RAW header says {geo[0]}x{geo[1]}, the calibration {width}x{height}; "
                            "give a calibration file with the sensor's resolution")
        self.width, self.height = width, height
        self._wdt = _word_dtype(self.evt)
        nbytes = size - self.data_offset
        self.n_words = nbytes // self._wdt.itemsize
        if nbytes % self._wdt.itemsize:
            self.notes.append(f"{nbytes % self._wdt.itemsize} trailing byte(s) after the last whole word ignored "
                              "(truncated file)")
        self._decode = K.decode_evt3 if self.evt == "3.0" else K.decode_evt2
        self._cache: OrderedDict[int, np.ndarray] = OrderedDict()
        self._buf: np.ndarray | None = None
        self._tbuf: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._load_index(progress)
        self.notes.append(f"Prophesee RAW, EVT {self.evt}, {self.n_words:,} words"
                          + (f", plugin {self.header['plugin_name']}" if "plugin_name" in self.header else ""))
        if self.n_bad_xy:
            self.notes.append(f"{self.n_bad_xy:,} events outside the {width}x{height} sensor skipped")
        if self.n_unknown:
            self.notes.append(f"{self.n_unknown:,} words of unknown type ignored (corrupt data?)")
        if self.n_backwards:
            self.notes.append(f"{self.n_backwards:,} events have timestamps below an earlier event's (out-of-order "
                              "stamps); kept in file order, windows use the running maximum of t")
        if self.n_events == 0 and self.n_words > 0 and self._skipped == self.n_words:
            raise EvlcError(f"{self.path}: no TIME_HIGH word in {self.n_words:,} words: not an EVT {self.evt} "
                            "stream (wrong encoding, or a corrupt file)")

    # ------------------------------------------------------------------ decoding
    def _words(self, w0: int, w1: int) -> np.ndarray:
        try:
            with open(self.path, "rb") as fh:
                fh.seek(self.data_offset + w0 * self._wdt.itemsize)
                buf = fh.read((w1 - w0) * self._wdt.itemsize)
        except OSError as exc:
            raise EvlcError(f"{self.path}: cannot read ({exc})") from None
        return np.frombuffer(buf[: len(buf) - len(buf) % self._wdt.itemsize], self._wdt)

    def _decode_words(self, words: np.ndarray, state: np.ndarray, n_expected: int | None = None):
        """Decode up to :data:`SPAN_WORDS` words.

        Returns:
            (events, triggers). With ``n_expected`` (the span's event count, known from the index) the
            events are decoded straight into a new array of that size; without it, into a reused buffer
            (a view, valid until the next call).
        """
        if self._tbuf is None:
            self._tbuf = (np.empty(SPAN_WORDS + 1, np.int64), np.empty(SPAN_WORDS + 1, np.uint8),
                          np.empty(SPAN_WORDS + 1, np.uint8))
        if n_expected is not None:
            out = np.empty(n_expected + 12, EVENT_DTYPE)  # the kernel keeps 12 slots of slack
        else:
            if self._buf is None:
                self._buf = np.empty((12 if self.evt == "3.0" else 1) * SPAN_WORDS + 12, EVENT_DTYPE)
            out = self._buf
        tt, tv, tid = self._tbuf
        pos, n, m = self._decode(words, 0, len(words), state, self.width, self.height, out, tt, tv, tid)
        if pos != len(words) or (n_expected is not None and n != n_expected):
            raise EvlcError(f"{self.path}: the file changed since it was indexed; open it again")
        return out[:n], (tt[:m].copy(), tv[:m].copy(), tid[:m].copy())

    def _span(self, c: int) -> np.ndarray:
        """Decoded events of span ``c`` (cached, a few spans at a time)."""
        if c in self._cache:
            self._cache.move_to_end(c)
            return self._cache[c]
        w0 = int(self._cp_word[c])
        last = c + 1 >= len(self._cp_word)
        w1 = self.n_words if last else int(self._cp_word[c + 1])
        n = (self.n_events if last else int(self._cp_events[c + 1])) - int(self._cp_events[c])
        ev, _ = self._decode_words(self._words(w0, w1), self._cp_state[c].copy(), n)
        self._cache[c] = ev
        if len(self._cache) > 4:
            self._cache.popitem(last=False)
        return ev

    def _load_index(self, progress: bool) -> None:
        res = cached_index(self.path, [INDEX_VERSION, self.width, self.height, SPAN_WORDS, self._wdt.itemsize],
                           lambda: self._build_index(progress), self.notes)
        self._cp_word, self._cp_state, self._cp_events = res["cp_word"], res["cp_state"], res["cp_events"]
        self._ms, self._ms_t0 = res["ms_to_idx"], int(res["t0_us"])
        self.n_events = int(res["n_events"])
        self.n_backwards = int(res["n_backwards"])
        self._t_first, self._t_max = int(res["t_first"]), int(res["t_max"])
        self._trig = (res["trig_t"], res["trig_v"], res["trig_id"])
        self.n_bad_xy, self.n_unknown, self._skipped = (int(v) for v in res["counts"])

    def _build_index(self, progress: bool) -> dict[str, np.ndarray]:
        import sys

        n_spans = max(1, -(-self.n_words // SPAN_WORDS))
        state = K.new_state()
        cp_word = np.arange(n_spans, dtype=np.int64) * SPAN_WORDS
        cp_state = np.zeros((n_spans, K.STATE_LEN), np.int64)
        cp_events = np.zeros(n_spans, np.int64)
        builder: MsIndexBuilder | None = None
        trig: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        n = 0
        t_first = 0
        show = progress and n_spans > 2000
        for c in range(n_spans):
            if show and c % 200 == 0:
                sys.stderr.write(f"\rindexing {self.path.name} (first use): {100 * c / n_spans:5.1f}%")
                sys.stderr.flush()
            cp_state[c] = state
            cp_events[c] = n
            ev, tr = self._decode_words(self._words(c * SPAN_WORDS, min((c + 1) * SPAN_WORDS, self.n_words)), state)
            if len(ev):
                if builder is None:
                    t_first = int(ev["t"][0])
                    builder = MsIndexBuilder((t_first // 1000) * 1000, str(self.path))
                builder.add(ev["t"])
            if len(tr[0]):
                trig.append(tr)
            n += len(ev)
        if show:
            sys.stderr.write("\r" + " " * 60 + "\r")
        if builder is None:
            builder = MsIndexBuilder(0)
        cat = (lambda i, dt: np.concatenate([x[i] for x in trig]) if trig else np.zeros(0, dt))
        bad, unknown, skipped = (state[K.S3_BAD_XY], state[K.S3_UNKNOWN], state[K.S3_SKIPPED]) \
            if self.evt == "3.0" else (state[K.S2_BAD_XY], state[K.S2_UNKNOWN], state[K.S2_SKIPPED])
        return {"cp_word": cp_word, "cp_state": cp_state, "cp_events": cp_events,
                "ms_to_idx": builder.finish(), "t0_us": np.int64(builder.t0_us), "n_events": np.int64(n),
                "n_backwards": np.int64(builder.n_backwards), "t_first": np.int64(t_first),
                "t_max": np.int64(builder.t_max if n else 0),
                "trig_t": cat(0, np.int64), "trig_v": cat(1, np.uint8), "trig_id": cat(2, np.uint8),
                "counts": np.array([bad, unknown, skipped], np.int64)}

    # ------------------------------------------------------------------ EventSource
    def close(self) -> None:
        """Drop the decoded-span cache."""
        self._cache.clear()

    def __enter__(self) -> RawFile:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def t_first_us(self) -> int | None:
        """Timestamp of the first event, or None if there is none."""
        return self._t_first if self.n_events else None

    @property
    def t_last_us(self) -> int | None:
        """Latest timestamp, or None if there is no event."""
        return self._t_max if self.n_events else None

    def read(self, i0: int, i1: int) -> np.ndarray:
        """Events with indices ``[i0, i1)`` as an :data:`EVENT_DTYPE` array."""
        i0, i1 = max(i0, 0), min(i1, self.n_events)
        if i1 <= i0:
            return np.empty(0, EVENT_DTYPE)
        c0 = int(np.searchsorted(self._cp_events, i0, side="right")) - 1
        parts = []
        c = c0
        while c < len(self._cp_events) and self._cp_events[c] < i1:
            ev = self._span(c)
            e0 = int(self._cp_events[c])
            parts.append(ev[max(i0 - e0, 0): max(min(i1 - e0, len(ev)), 0)])
            c += 1
        return np.concatenate(parts) if len(parts) > 1 else parts[0].copy()

    def triggers(self, channel: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Trigger edges ``(t_us, type)`` (type 1 = rising), of one channel id or of all."""
        t, v, ch = self._trig
        sel = np.ones(len(t), bool) if channel is None else ch == channel
        return t[sel].astype(np.int64), v[sel].astype(np.uint8)

    @property
    def trigger_channels(self) -> list[int]:
        """Channel ids that carry triggers."""
        return sorted(int(c) for c in np.unique(self._trig[2]))


class RawWriter:
    """Write events to a Prophesee RAW file (EVT 3.0 by default) in chunks, atomically.

    Args:
        path: output file (written as ``.tmp-*`` and renamed by :meth:`close`).
        width, height: sensor resolution.
        evt: ``"3.0"`` (the IMX636 / EVK4 default) or ``"2.0"``.
        triggers: optional ``(t_us, type)`` trigger edges of the whole file (written on channel 0,
            interleaved with the events in time order).
        header_extra: extra ``% key value`` header entries.

    Raises:
        EvlcError: on bad events (dtype, coordinates, negative time, a backwards step over
            :data:`MAX_BACKWARDS_US`) or an unknown encoding.
    """

    def __init__(self, path: str | Path, width: int = 1280, height: int = 720, *, evt: str = "3.0",
                 triggers: tuple[np.ndarray, np.ndarray] | None = None,
                 header_extra: dict[str, str] | None = None) -> None:
        if evt not in ("3.0", "2.0"):
            raise EvlcError(f"cannot write EVT {evt}: choose 3.0 or 2.0")
        self.path = Path(path)
        self.width, self.height, self.evt = width, height, evt
        self._tmp = tmp_name(self.path)
        name = "EVT3" if evt == "3.0" else "EVT2"
        head = {"camera_integrator_name": "Prophesee", "evt": evt, "format": f"{name};height={height};width={width}",
                "generation": "4.2", "geometry": f"{width}x{height}", "integrator_name": "evlc-sim",
                "plugin_name": "hal_plugin_imx636_evk4", "sensor_generation": "4.2", "sensor_name": "IMX636",
                "serial_number": "00000000", "system_ID": "49"}
        head.update(header_extra or {})
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = open(self._tmp, "wb")
        except OSError as exc:
            raise EvlcError(f"{self.path}: cannot create ({exc})") from None
        self._fh.write("".join(f"% {k} {v}\n" for k, v in head.items()).encode("ascii") + b"% end\n")
        if triggers is None:
            triggers = (np.zeros(0, np.int64), np.zeros(0, np.uint8))
        tt = np.asarray(triggers[0], np.int64)
        order = np.argsort(tt, kind="stable")
        self._trig = (tt[order], np.asarray(triggers[1], np.uint8)[order], np.zeros(len(tt), np.uint8))
        self._state = K.new_encoder_state()
        self._enc = K.encode_evt3 if evt == "3.0" else K.encode_evt2
        self._t_max = -1
        self.n = 0

    def append(self, ev: np.ndarray) -> None:
        """Append (N,) :data:`EVENT_DTYPE` events in arrival order."""
        if ev.dtype != EVENT_DTYPE:
            raise EvlcError(f"events to write have dtype {ev.dtype}, expected {EVENT_DTYPE}")
        if len(ev) == 0:
            return
        x, y, t, p = (np.ascontiguousarray(ev[k]) for k in ("x", "y", "t", "p"))
        if int(t.min()) < 0:
            raise EvlcError(f"{self.path}: negative timestamp {int(t.min())} us")
        if int(x.max()) >= self.width or int(y.max()) >= self.height:
            raise EvlcError(f"{self.path}: event coordinates outside {self.width}x{self.height}")
        cm = np.maximum.accumulate(np.maximum(t, self._t_max))
        if np.any(cm - t > MAX_BACKWARDS_US):
            raise EvlcError(f"{self.path}: a timestamp goes back by more than {MAX_BACKWARDS_US} us, which RAW "
                            "cannot store unambiguously; sort the events first")
        if self.evt == "3.0":
            # Every TIME_HIGH step is written; each backwards stamp can add a return of up to 245 steps.
            steps = (int(cm[-1]) >> 12) - max(int(self._state[K.E_TH]), 0)
            n_back = int(np.count_nonzero(t < cm))
            cap = 8 * len(t) + 3 * len(self._trig[0]) + steps + (MAX_BACKWARDS_US >> 12) * n_back + 16
        else:
            cap = 2 * len(t) + 2 * len(self._trig[0]) + 16
        self._t_max = int(cm[-1])
        out = np.empty(cap, np.uint16 if self.evt == "3.0" else np.uint32)
        k = self._enc(x, y, t, p, *self._trig, self._state, out, False)
        self._write(out[:k])
        self.n += len(t)

    def _write(self, words: np.ndarray) -> None:
        try:
            self._fh.write(words.astype(words.dtype.newbyteorder("<"), copy=False).tobytes())
        except OSError as exc:
            self.abort()
            raise EvlcError(f"{self.path}: write failed ({exc})") from None

    def close(self) -> None:
        """Write the remaining triggers and rename the file into place."""
        if self._fh is None:
            return
        tt = self._trig[0]
        last = int(tt[-1]) if len(tt) else 0
        steps = max((last >> 12) - int(self._state[K.E_TH]), 0)
        out = np.empty(3 * len(tt) + steps + 16 if self.evt == "3.0" else 2 * len(tt) + 16,
                       np.uint16 if self.evt == "3.0" else np.uint32)
        empty = np.zeros(0, np.int64)
        k = self._enc(empty.astype(np.uint16), empty.astype(np.uint16), empty, empty.astype(np.uint8),
                      *self._trig, self._state, out, True)
        self._write(out[:k])
        self._fh.close()
        self._fh = None
        os.replace(self._tmp, self.path)

    def abort(self) -> None:
        """Close and delete the partial file."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        if self._tmp.exists():
            self._tmp.unlink()

    def __enter__(self) -> RawWriter:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is not None:
            self.abort()
        else:
            self.close()
