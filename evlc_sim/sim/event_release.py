"""Events the sensor computed ahead of the window that stamps them, and their release in time order.

Two kinds wait: the pending events, whose crossing came before the last window end but whose stamp
(crossing time plus latency) falls at or after it, and the queue of a keyframe interval's scene pass,
computed at the interval's start for all its sample intervals (:class:`evlc_sim.sim.sensor.ScenePairPass`)
and released window by window.
"""

from __future__ import annotations

import math

import numpy as np

from ..events import EVENT_DTYPE
from ..kernels.emit import EventBuffers, emit_sorted, empty_event_buffers


def concat_events(parts: list[EventBuffers]) -> EventBuffers:
    """The events of ``parts`` one after the other."""
    return EventBuffers(*(np.concatenate([q[f] for q in parts]) for f in range(4)))


class EventRelease:
    """The waiting events of one sensor: pending ones and the scene pass's queue.

    Args:
        width: sensor width (pixels), for the records' x and y.

    Attributes:
        pending: :class:`EventBuffers` stamped at or after the last window end (views of reused arrays).
    """

    def __init__(self, width: int) -> None:
        self.width = width
        self.pending = empty_event_buffers()
        self._queue = empty_event_buffers()  # sorted by stamp: the due events are a prefix
        self._spare: list[EventBuffers | None] = [None, None]
        self._flip = 0

    def enqueue(self, parts: list[EventBuffers]) -> None:
        """Add a scene pass's events (in pixel order) to the queue, kept sorted by stamp (stably)."""
        q = concat_events([self._queue] + parts)
        order = np.argsort(q.t, kind="stable")
        self._queue = EventBuffers(*(a[order] for a in q))

    def due(self, t1_us: float) -> list[EventBuffers]:
        """The queued events stamped before ``ceil(t1_us)``, taken off the queue (views, no copy).

        Returns:
            A list of one part, or empty when none is due.
        """
        q = self._queue
        if not len(q.t):
            return []
        n_due = int(np.searchsorted(q.t, math.ceil(t1_us), side="left"))
        if not n_due:
            return []
        self._queue = EventBuffers(*(a[n_due:] for a in q))
        return [EventBuffers(*(a[:n_due] for a in q))]

    def release(self, parts: list[EventBuffers], t1_us: float) -> tuple[np.ndarray, np.ndarray]:
        """The events of ``parts`` stamped before ``ceil(t1_us)`` as records; the later ones become pending.

        Returns:
            ``(events, source)``: time-sorted (then pixel, then polarity) :data:`EVENT_DTYPE` records and
            (N,) int32 ground-truth sources.
        """
        events = parts[0] if len(parts) == 1 else concat_events(parts)
        n = len(events.t)
        ev = np.empty(n, dtype=EVENT_DTYPE)
        src = np.empty(n, dtype=np.int32)
        spare = self._spare_buffers(n)
        cut = emit_sorted(events, math.ceil(t1_us), self.width, ev, src, spare)
        self.pending = EventBuffers(*(a[: n - cut] for a in spare))
        return ev[:cut], src[:cut]

    def flush(self) -> tuple[np.ndarray, np.ndarray]:
        """Every waiting event (call once at the end of a sequence), time-sorted, as :meth:`release` returns."""
        events = concat_events([self.pending, self._queue])
        self.pending = self._queue = EventBuffers(*(a[:0] for a in events))
        n = len(events.t)
        ev = np.empty(n, dtype=EVENT_DTYPE)
        src = np.empty(n, dtype=np.int32)
        emit_sorted(events, int(events.t.max()) + 1 if n else 0, self.width, ev, src, self.pending)
        return ev, src

    def _spare_buffers(self, n: int) -> EventBuffers:
        """Two alternating sets of pending-event arrays of at least ``n`` entries (the set written now must
        not be the one that holds the pending events read in this call)."""
        self._flip ^= 1
        cur = self._spare[self._flip]
        if cur is None or len(cur.t) < n:
            cur = empty_event_buffers(max(n, 1024))
            self._spare[self._flip] = cur
        return cur
