"""The time-map decoder (paper Sec. 4.1) with Prophesee's interval classification.

Per pixel it keeps the time map (last blink time), the bits received since the last start symbol and the
candidate ID. ``gate = "paper"`` updates the time map when ``dt > p - tol`` (the paper's Eq. 1);
``gate = "prophesee"`` when ``dt > p`` (the Metavision ModulatedLightDetector). Classification uses open
windows ``k p +- tol`` with ``tol = int(p * tolerance)`` (Prophesee's integer truncation). State persists
across calls, so decoding a stream in windows gives the same output as decoding it whole.

On data of unknown word length, :func:`detect_num_bits` decodes a stretch of the stream and returns the
bit count seen most often between two start symbols.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import EvlcError
from ..events import EVENT_DTYPE
from ..kernels.decoder import HIST_LEN, NBITS_MASK, NBITS_SHIFT, NEVER_US, active_pixels_kernel, timemap_decode_kernel  # noqa: F401


@dataclass(frozen=True)
class DecoderConfig:
    """Decoder parameters.

    Attributes:
        base_period_us: base period p of the protocol.
        tolerance: tolerance as a fraction of p.
        num_bits: word length in bits.
        gate: time-map update rule, "paper" (dt > p - tol) or "prophesee" (dt > p).
    """

    base_period_us: int = 200
    tolerance: float = 0.1
    num_bits: int = 16
    gate: Literal["paper", "prophesee"] = "paper"

    def __post_init__(self) -> None:
        if not 1 <= self.num_bits <= 32:
            raise ValueError(f"num_bits must be 1..32, got {self.num_bits}")
        if not 0 < self.tolerance < 0.5:
            raise ValueError(f"tolerance must be in (0, 0.5), got {self.tolerance}")
        if self.base_period_us < 1:
            raise ValueError(f"base_period_us must be >= 1, got {self.base_period_us}")
        if self.gate not in ("paper", "prophesee"):
            raise ValueError(f"gate must be 'paper' or 'prophesee', got {self.gate!r}")

    @property
    def tol_us(self) -> int:
        return int(self.base_period_us * self.tolerance)

    @property
    def gate_us(self) -> int:
        return self.base_period_us - (self.tol_us if self.gate == "paper" else 0)


class TimeMapDecoder:
    """Stateful per-pixel decoder.

    Args:
        width, height: canvas resolution (the sensor's, or larger for motion-compensated coordinates).
        cfg: decoder parameters.
        record_symbols: also record the symbol each new blink classified (:meth:`last_symbols`).

    Attributes:
        state: (height * width, 2) int64 per-pixel state (time map; packed candidate and bit count).
        bits_histogram: (65,) int64 counts of the bits seen between two start symbols, over all calls.
    """

    def __init__(self, width: int, height: int, cfg: DecoderConfig = DecoderConfig(), *,
                 record_symbols: bool = False) -> None:
        self.width, self.height, self.cfg = int(width), int(height), cfg
        self.record_symbols = record_symbols
        self._sym_idx = np.empty(0, np.int64)
        self._sym = np.empty(0, np.int8)
        self._n_sym = 0
        self.state = np.zeros((self.width * self.height, 2), dtype=np.int64)
        self.state[:, 0] = NEVER_US
        self.bits_histogram = np.zeros(HIST_LEN, dtype=np.int64)
        self._idx = np.empty(0, np.int64)
        self._ids = np.empty(0, np.int64)
        self._spare: np.ndarray | None = None
        self._spare_t = 0

    def reset(self) -> None:
        """Forget every pixel's history."""
        self.state[:, 0] = NEVER_US
        self.state[:, 1] = 0
        self.bits_histogram[:] = 0

    def decode_sparse(self, ev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Decode a time-sorted chunk and return only the events that complete a word.

        Args:
            ev: (N,) :data:`EVENT_DTYPE` events, not earlier than any event decoded before, with
                ``x < width`` and ``y < height``.

        Returns:
            ``(index, led_id)``: (D,) int64 indices into ``ev`` and the (D,) int64 IDs decoded there
            (views of internal buffers, valid until the next call).
        """
        if ev.dtype != EVENT_DTYPE:
            raise EvlcError(f"decoder input has dtype {ev.dtype}, expected the event dtype {EVENT_DTYPE}")
        n = len(ev)
        if len(self._idx) < n:
            cap = max(n, 2 * len(self._idx), 1024)
            self._idx = np.empty(cap, np.int64)
            self._ids = np.empty(cap, np.int64)
            if self.record_symbols:
                self._sym_idx = np.empty(cap, np.int64)
                self._sym = np.empty(cap, np.int8)
        c = self.cfg
        m, self._n_sym = timemap_decode_kernel(ev, self.width, self.state, c.base_period_us, c.tol_us, c.gate_us,
                                               c.num_bits, self._idx, self._ids, self.bits_histogram,
                                               self._sym_idx, self._sym)
        return self._idx[:m], self._ids[:m]

    def last_symbols(self) -> tuple[np.ndarray, np.ndarray]:
        """Symbols of the last :meth:`decode_sparse` call (needs ``record_symbols``).

        Returns:
            ``(index, symbol)``: (S,) int64 indices into that call's events (each a pixel's new blink, after
            its first) and (S,) int8 the symbol its interval classified (0, 1, 2 = start, -1 none), views
            valid until the next call.
        """
        return self._sym_idx[:self._n_sym], self._sym[:self._n_sym]

    def decode(self, ev: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Decode a time-sorted chunk.

        Args:
            ev: (N,) :data:`EVENT_DTYPE` events, later than every event decoded before.
            out: optional (N,) int64 buffer.

        Returns:
            (N,) int64: the ID completed at each event, -1 elsewhere.
        """
        idx, ids = self.decode_sparse(ev)
        if out is None:
            out = np.empty(len(ev), dtype=np.int64)
        out.fill(-1)
        out[idx] = ids
        return out

    def bits_in_progress(self) -> np.ndarray:
        """(height * width,) int64 bits received by each pixel since its last start symbol."""
        return self.state[:, 1] & NBITS_MASK

    def candidates(self) -> np.ndarray:
        """(height * width,) int64 partial ID of each pixel (bits received so far, LSB first)."""
        return self.state[:, 1] >> NBITS_SHIFT

    def live_horizon_us(self) -> int:
        """A pixel whose last blink is older than this before the next event cannot continue a word."""
        c = self.cfg
        return 4 * c.base_period_us + c.tol_us

    def active_pixels(self, t_now_us: int) -> np.ndarray:
        """(A,) int64 flat indices of the pixels that can still continue a word at ``t_now_us``."""
        out = np.empty(self.state.shape[0], np.int64)
        m = active_pixels_kernel(self.state, int(t_now_us) - self.live_horizon_us(), out)
        return out[:m]

    def move_pixels(self, src: np.ndarray, dst: np.ndarray, t_now_us: int) -> None:
        """Re-anchor the canvas: pixel ``dst[k]`` takes pixel ``src[k]``'s state; every other pixel forgets.

        Only pixels that can still continue a word need moving (:meth:`active_pixels`); the others
        behave exactly like fresh pixels at their next event. The new state is written into a spare
        buffer whose entries are all older than the live horizon, then swapped in, so the cost is in
        proportion to the moved pixels.

        Args:
            src, dst: (A,) int64 old and new flat indices (``dst < 0``: dropped).
            t_now_us: the current stream time (no event before it is decoded afterwards).
        """
        src = np.asarray(src, np.int64)
        dst = np.asarray(dst, np.int64)
        ok = (dst >= 0) & (dst < self.state.shape[0])
        horizon = int(t_now_us) - self.live_horizon_us()
        if self._spare is None or self._spare_t >= horizon:
            self._spare = np.zeros_like(self.state)
            self._spare[:, 0] = NEVER_US
        new = self._spare
        new[dst[ok]] = self.state[src[ok]]
        self._spare = self.state
        self._spare_t = int(t_now_us)  # every entry of the spare buffer is at most this recent
        self.state = new


def detect_num_bits(chunks: Iterable[np.ndarray], width: int, height: int, base_period_us: int = 200,
                    tolerance: float = 0.1, *, min_words: int = 20, max_events: int = 20_000_000) -> int:
    """Word length of an unknown interval-protocol stream.

    Decodes chunks until ``min_words`` start-to-start words of a single length dominate, and returns
    the most frequent number of bits between consecutive start symbols (2..32).

    Args:
        chunks: time-sorted :data:`EVENT_DTYPE` chunks of the stream (for example 25 ms windows).
        width, height: sensor resolution.
        base_period_us, tolerance: protocol parameters.
        min_words: words of the winning length needed before deciding.
        max_events: give up after this many events.

    Returns:
        The detected word length.

    Raises:
        EvlcError: if no word length is seen at least ``min_words`` times.
    """
    dec = TimeMapDecoder(width, height, DecoderConfig(base_period_us, tolerance, 32))
    seen = 0
    best = 0
    for ev in chunks:
        dec.decode_sparse(ev)
        seen += len(ev)
        h = dec.bits_histogram[2:33]
        best = int(np.argmax(h)) + 2
        second = np.partition(h, -2)[-2]
        if h[best - 2] >= min_words and h[best - 2] >= 3 * second:
            return best
        if seen >= max_events:
            break
    h = dec.bits_histogram[2:33]
    if h.max(initial=0) >= min_words:
        return int(np.argmax(h)) + 2
    raise EvlcError(f"could not detect the word length: fewer than {min_words} complete words in {seen:,} "
                    "events; pass the word length explicitly (--num-bits)")
