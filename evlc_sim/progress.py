"""One-line progress on stderr: over simulated time (generation, localization), and over a run of work units."""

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


def _clock(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600:d}:{s // 60 % 60:02d}:{s % 60:02d}"


class RunProgress:
    """A one-line progress line on stderr for a run of many work units (units, events, time left).

    The time left is the remaining cost (e.g. seconds of sequence) at the rate of the units made in this
    run so far (skipped ones take no time and do not count in the rate).

    Args:
        costs: the relative cost of every unit of the run.
        enabled: print anything at all.
    """

    def __init__(self, costs: list[float], enabled: bool = True) -> None:
        self.n, self.total_cost = len(costs), float(sum(costs))
        self.enabled = enabled
        self.t0 = time.perf_counter()
        self.done = self.skipped = self.failed = self.events = 0
        self.cost_made, self.cost_left = 0.0, self.total_cost

    def eta_s(self) -> float | None:
        """Seconds left at the rate so far, or ``None`` before the first unit is made."""
        if self.cost_made <= 0:
            return None
        return self.cost_left * (time.perf_counter() - self.t0) / self.cost_made

    def unit_done(self, cost: float, events: int, *, skipped: bool = False, failed: bool = False) -> None:
        self.cost_left -= cost
        if skipped:
            self.skipped += 1
        elif failed:
            self.failed += 1
        else:
            self.done += 1
            self.cost_made += cost
            self.events += events
        self._draw()

    def _line(self) -> str:
        finished = self.done + self.skipped + self.failed
        eta = 0.0 if finished == self.n else self.eta_s()
        return (f"units {finished}/{self.n} ({self.done} made, {self.skipped} skipped, {self.failed} failed)  "
                f"{self.events / 1e6:.2f} Mev  elapsed {_clock(time.perf_counter() - self.t0)}  "
                f"left {'-' if eta is None else _clock(eta)}")

    def _draw(self) -> None:
        if self.enabled:
            sys.stderr.write("\r" + self._line() + "\x1b[K")
            sys.stderr.flush()

    def note(self, text: str) -> None:
        """Print ``text`` on its own line above the progress line."""
        if self.enabled:
            sys.stderr.write("\r\x1b[K" + text + "\n")
            self._draw()

    def close(self) -> None:
        if self.enabled:
            self._draw()
            sys.stderr.write("\n")
