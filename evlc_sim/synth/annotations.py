"""Ground-truth annotation boxes: one per visible LED that shows as a blinking blob in the events, at every ON
trigger, as the synthesis passes them (``docs/format.md``, ``annotation.yaml``)."""

from __future__ import annotations

import numpy as np

from ..io.cvat import Annotations
from .leds import BlobRule, LedGeometry


class TriggerAnnotator:
    """Collects the LED boxes of the ON triggers in the intervals it is shown.

    Args:
        geometry: the LED geometry (boxes from the camera pose at the trigger time).
        on_triggers_us: (K,) int64 ON-trigger times; box frame numbers are indices into it (kept as an
            attribute).
        static: the camera never moves (the boxes are made once).
        rule: which LEDs show as a blinking blob in the events and get a box (:class:`BlobRule`).
    """

    def __init__(self, geometry: LedGeometry, on_triggers_us: np.ndarray, static: bool,
                 rule: BlobRule | None = None) -> None:
        self._geometry = geometry
        self._rule = BlobRule() if rule is None else rule
        self.on_triggers_us = on_triggers_us
        self._static = static
        self._next = 0
        self._static_boxes: list | None = None
        self._ids: list[int] = []
        self._frames: list[int] = []
        self._boxes: list[np.ndarray] = []

    def annotate(self, t0_us: int, t1_us: int, scene_lux: np.ndarray) -> None:
        """Boxes of the visible LEDs at the ON triggers in ``[t0_us, t1_us)`` (intervals in order)."""
        on = self.on_triggers_us
        while self._next < len(on) and on[self._next] < t1_us:
            k = self._next
            self._next += 1
            if on[k] < t0_us:
                continue
            found = self._static_boxes
            if found is None or not self._static:
                found = self._geometry.boxes(float(on[k]), scene_lux, self._rule)
                self._static_boxes = found
            for led_id, box in found:
                self._ids.append(led_id)
                self._frames.append(k)
                self._boxes.append(box)

    def __len__(self) -> int:
        """Boxes collected so far."""
        return len(self._ids)

    def annotations(self) -> Annotations:
        """The boxes collected so far."""
        if not self._ids:
            return Annotations.empty()
        return Annotations(np.asarray(self._ids, np.int64), np.asarray(self._frames, np.int64),
                           np.asarray(self._boxes))
