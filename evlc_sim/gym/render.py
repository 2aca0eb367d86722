"""``render_mode="rgb_array"`` of the environments: an event frame with LED boxes, detections and poses.

The window's events are drawn as :func:`evlc_sim.view.event_image` does (each pixel in the colour of its
last event's polarity), the annotated (Replay) or visible (Active) LED boxes with their IDs as
:func:`evlc_sim.view.draw_boxes` does, the detections (ID at the detected centre, yellow), and the LED
map projected with the estimated pose (orange crosses) and with the ground-truth pose (magenta circles),
with a line of text (time, events, pose error).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import cv2
import numpy as np

from ..calibration import CameraCalibration
from ..geometry import invert
from ..view import BOX_BGR, draw_boxes, event_image

DETECTION_BGR = (0, 230, 255)
ESTIMATE_BGR = (0, 140, 255)
GT_BGR = (255, 80, 255)
TEXT_BGR = (230, 230, 230)


def _project(led_map: Mapping[int, np.ndarray], T_world_cam: np.ndarray,
             cam: CameraCalibration) -> np.ndarray:
    """(L, 2) pixels of the LED map seen from ``T_world_cam`` (NaN behind the camera)."""
    if not led_map:
        return np.zeros((0, 2))
    P = np.stack([np.asarray(v, np.float64) for v in led_map.values()])
    T_cw = invert(np.asarray(T_world_cam, np.float64))
    return cam.project(P @ T_cw[:3, :3].T + T_cw[:3, 3])


def last_trigger_boxes(annotations: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """``(led_id, box)`` of the last ON trigger of an ``info["annotations"]`` mapping (one box per LED)."""
    n = int(annotations["n"])
    tr = annotations["trigger_index"][:n]
    keep = tr == tr.max() if n else np.zeros(0, bool)
    return annotations["led_id"][:n][keep], annotations["box"][:n][keep]


def render_window(events: np.ndarray, cam: CameraCalibration, *,
                  boxes: tuple[np.ndarray, np.ndarray] | None = None,
                  detections: Sequence[tuple[int, float, float]] = (),
                  led_map: Mapping[int, np.ndarray] | None = None,
                  T_estimate: np.ndarray | None = None, T_gt: np.ndarray | None = None,
                  text: str = "") -> np.ndarray:
    """(H, W, 3) uint8 RGB picture of one window (see the module docstring).

    Args:
        events: the window's :data:`~evlc_sim.events.EVENT_DTYPE` events.
        cam: the event camera (size, and the projection of the LED map).
        boxes: ``(ids (B,), boxes (B, 4))`` CVAT boxes to draw with their IDs.
        detections: ``(led_id, u, v)`` sensor-pixel centres of detected LEDs.
        led_map: LED id -> (3,) world position, projected with the poses.
        T_estimate, T_gt: (4, 4) world-from-camera poses (estimated, ground truth), or None.
        text: a line drawn at the top.
    """
    img = event_image(events, cam.width, cam.height)
    small = cam.width < 640
    scale = 0.35 if small else 0.5
    if boxes is not None and len(boxes[0]):
        draw_boxes(img, boxes[0], boxes[1], BOX_BGR)
    if led_map:
        for T, color, marker in ((T_gt, GT_BGR, None), (T_estimate, ESTIMATE_BGR, cv2.MARKER_CROSS)):
            if T is None:
                continue
            for u, v in _project(led_map, T, cam):
                if not (-50 < u < cam.width + 50 and -50 < v < cam.height + 50):  # (False for NaN)
                    continue
                c = (int(round(u)), int(round(v)))
                if marker is None:
                    cv2.circle(img, c, 4 if small else 7, color, 1)
                else:
                    cv2.drawMarker(img, c, color, marker, 8 if small else 14, 1)
    for led_id, u, v in detections:
        c = (int(round(u)), int(round(v)))
        cv2.circle(img, c, 2, DETECTION_BGR, -1, cv2.LINE_AA)
        # (below the point: the box's ID is above it)
        cv2.putText(img, str(int(led_id)), (c[0] + 4, c[1] + (10 if small else 16)), cv2.FONT_HERSHEY_SIMPLEX,
                    scale, DETECTION_BGR, 1, cv2.LINE_AA)
    if text:
        cv2.putText(img, text, (6, 14 if small else 22), cv2.FONT_HERSHEY_SIMPLEX, scale, TEXT_BGR, 1,
                    cv2.LINE_AA)
    return np.ascontiguousarray(img[:, :, ::-1])
