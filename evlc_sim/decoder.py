"""The time-map decoder (paper Sec. 4.1) with Prophesee's interval classification.

Per pixel it keeps the time map (last blink time), the bits received since the last start symbol and the
candidate ID. ``gate = "paper"`` updates the time map when ``dt > p - tol`` (the paper's Eq. 1);
``gate = "prophesee"`` when ``dt > p`` (the Metavision ModulatedLightDetector). Classification uses open
windows ``k p +- tol`` with ``tol = int(p * tolerance)`` (Prophesee's integer truncation). State persists
across calls, so decoding a stream in windows gives the same output as decoding it whole.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from .errors import EvlcError
from .events import EVENT_DTYPE
from .kernels.decoder import timemap_decode_kernel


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

    @property
    def tol_us(self) -> int:
        return int(self.base_period_us * self.tolerance)

    @property
    def gate_us(self) -> int:
        return self.base_period_us - (self.tol_us if self.gate == "paper" else 0)


class TimeMapDecoder:
    """Stateful per-pixel decoder.

    Args:
        width, height: sensor resolution.
        cfg: decoder parameters.
    """

    def __init__(self, width: int, height: int, cfg: DecoderConfig = DecoderConfig()) -> None:
        self.width, self.height, self.cfg = width, height, cfg
        n = width * height
        self.last_t = np.full(n, np.iinfo(np.int64).min // 2, dtype=np.int64)
        self.nbits = np.zeros(n, dtype=np.int32)
        self.cand = np.zeros(n, dtype=np.int64)

    def decode(self, ev: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Decode a time-sorted chunk.

        Args:
            ev: (N,) :data:`EVENT_DTYPE` events, later than every event decoded before.
            out: optional (N,) int64 buffer.

        Returns:
            (N,) int64: the ID completed at each event, -1 elsewhere.
        """
        if ev.dtype != EVENT_DTYPE:
            raise EvlcError(f"decoder input has dtype {ev.dtype}, expected the event dtype")
        if out is None:
            out = np.empty(len(ev), dtype=np.int64)
        c = self.cfg
        timemap_decode_kernel(
            np.ascontiguousarray(ev["x"]), np.ascontiguousarray(ev["y"]), np.ascontiguousarray(ev["t"]),
            np.ascontiguousarray(ev["p"]), self.width, self.last_t, self.nbits, self.cand,
            c.base_period_us, c.tol_us, c.gate_us, c.num_bits, out,
        )
        return out
