"""LED annotations as CVAT-for-video 1.1 XML (the E-VLC ``annotation.yaml``, XML despite its name).

One ``<track label="LED-<id>">`` per LED, one ``<box>`` per ON trigger where the LED is visible, in event-
camera pixels with CVAT's pixel-edge coordinates; a box with ``outside="1"`` closes a track segment when the
LED leaves the view. ``frame`` is the ON-trigger index (0-based) in synthetic sequences; real files may
start at an arbitrary offset, which the reader reports.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import EvlcError
from .atomic import atomic_write_text


@dataclass
class Annotations:
    """Boxes of all LEDs.

    Attributes:
        led_id: (B,) int64 LED id of each box.
        frame: (B,) int64 CVAT frame number (ON-trigger index in synthetic data).
        box: (B, 4) float64 (xtl, ytl, xbr, ybr) in CVAT pixel-edge coordinates.
        start_frame: the task's ``<meta><task><start_frame>`` when the file has one.
    """

    led_id: np.ndarray
    frame: np.ndarray
    box: np.ndarray
    start_frame: int | None = None

    def __len__(self) -> int:
        return len(self.led_id)

    @staticmethod
    def empty() -> Annotations:
        return Annotations(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 4)))


def write_cvat(path: Path, ann: Annotations, *, n_frames: int, width: int, height: int,
               name: str = "evlc-sim") -> None:
    """Write ``ann`` as CVAT-for-video 1.1 XML to ``path`` atomically."""
    root = ET.Element("annotations")
    ET.SubElement(root, "version").text = "1.1"
    meta = ET.SubElement(root, "meta")
    task = ET.SubElement(meta, "task")
    ET.SubElement(task, "name").text = name
    ET.SubElement(task, "size").text = str(n_frames)
    ET.SubElement(task, "mode").text = "interpolation"
    ET.SubElement(task, "start_frame").text = "0"
    ET.SubElement(task, "stop_frame").text = str(max(n_frames - 1, 0))
    labels = ET.SubElement(task, "labels")
    ids = sorted(set(int(i) for i in ann.led_id))
    for i in ids:
        lab = ET.SubElement(labels, "label")
        ET.SubElement(lab, "name").text = f"LED-{i}"
        ET.SubElement(lab, "type").text = "rectangle"
    size = ET.SubElement(task, "original_size")
    ET.SubElement(size, "width").text = str(width)
    ET.SubElement(size, "height").text = str(height)
    for track_id, i in enumerate(ids):
        sel = np.flatnonzero(ann.led_id == i)
        sel = sel[np.argsort(ann.frame[sel], kind="stable")]
        tr = ET.SubElement(root, "track", id=str(track_id), label=f"LED-{i}", source="evlc-sim")
        frames = ann.frame[sel]
        for n, k in enumerate(sel):
            b = ann.box[k]
            ET.SubElement(tr, "box", frame=str(int(ann.frame[k])), keyframe="1", outside="0", occluded="0",
                          xtl=f"{b[0]:.2f}", ytl=f"{b[1]:.2f}", xbr=f"{b[2]:.2f}", ybr=f"{b[3]:.2f}",
                          z_order="0")
            nxt = int(frames[n]) + 1
            if nxt < n_frames and (n + 1 == len(sel) or int(frames[n + 1]) != nxt):
                ET.SubElement(tr, "box", frame=str(nxt), keyframe="1", outside="1", occluded="0",
                              xtl=f"{b[0]:.2f}", ytl=f"{b[1]:.2f}", xbr=f"{b[2]:.2f}", ybr=f"{b[3]:.2f}",
                              z_order="0")
    ET.indent(root)
    atomic_write_text(path, '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n")


def read_cvat(path: Path) -> Annotations:
    """Read the visible boxes (``outside="0"``) of a CVAT-for-video XML file.

    Checks: CVAT XML with an ``<annotations>`` root, labels ``LED-<id>``, every visible box with an integer
    ``frame >= 0`` and finite coordinates with ``xtl <= xbr`` and ``ytl <= ybr``.

    Raises:
        EvlcError: naming the file, the track and the box that break a check.
    """
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError, UnicodeDecodeError) as exc:
        raise EvlcError(f"{path}: not a CVAT XML annotation file ({exc})") from None
    if root.tag != "annotations":
        raise EvlcError(f"{path}: root element is <{root.tag}>, expected <annotations> (CVAT for video 1.1)")
    ids, frames, boxes = [], [], []
    for tr in root.iter("track"):
        label = tr.get("label", "")
        if not label.startswith("LED-") or not label[4:].isdigit():
            raise EvlcError(f"{path}: track label {label!r} is not of the form LED-<id>")
        led = int(label[4:])
        for b in tr.iter("box"):
            if b.get("outside", "0") == "1":
                continue
            try:
                box = [float(b.get(k)) for k in ("xtl", "ytl", "xbr", "ybr")]
                frame = int(b.get("frame"))
            except (TypeError, ValueError):
                raise EvlcError(f"{path}: a box of {label} lacks frame or coordinates") from None
            if frame < 0 or not all(np.isfinite(box)) or box[0] > box[2] or box[1] > box[3]:
                raise EvlcError(f"{path}: the box of {label} at frame {frame} is not a box (frame >= 0, finite "
                                f"xtl <= xbr, ytl <= ybr): {box}")
            boxes.append(box)
            frames.append(frame)
            ids.append(led)
    start = root.findtext("meta/task/start_frame")
    try:
        start_frame = int(start) if start is not None else None
    except ValueError:
        start_frame = None
    if not ids:
        return Annotations(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 4)), start_frame)
    return Annotations(np.asarray(ids, np.int64), np.asarray(frames, np.int64), np.asarray(boxes, np.float64),
                       start_frame)
