"""A one-line progress bar on stderr for long work over simulated time (generation, localization)."""

from __future__ import annotations

import sys
import time


class Progress:
    """A one-line progress bar on stderr (simulated time, events, speed)."""

    def __init__(self, total_us: int, enabled: bool = True) -> None:
        self.total = total_us
        self.enabled = enabled
        self.t0 = time.perf_counter()
        self._last = 0.0

    def update(self, t_us: int, n_events: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.2 and t_us < self.total:
            return
        self._last = now
        frac = t_us / self.total if self.total else 1.0
        bar = "#" * int(30 * frac)
        speed = (t_us / 1e6) / max(now - self.t0, 1e-9)
        sys.stderr.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  {t_us / 1e6:7.2f} s  {n_events / 1e6:8.2f} Mev  "
                         f"{speed:5.2f}x real time")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
