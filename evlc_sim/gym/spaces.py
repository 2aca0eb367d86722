"""Observation and action spaces of the evlc-sim environments, and the packing of events into them.

Events are variable in number, so an observation holds them as **fixed-shape padded arrays with a count**
(a gymnasium ``Sequence`` space would cost microseconds per event in its checks): the first ``n_events``
entries of ``x``, ``y``, ``p`` and ``t_us`` are the window's events in arrival order, the rest are zero.
A window with more than ``max_events`` events keeps its first ``max_events`` (the environments report the
events left out in ``info["events_dropped"]``). The ON trigger edges of the window (the recording's 120 Hz
clock, where the LED boxes are annotated) are packed the same way.

Observation (a ``Dict``), for a ``W x H`` sensor, ``M = max_events``, ``K = max_triggers``:

| key | shape, dtype | meaning |
|---|---|---|
| ``x``, ``y`` | (M,) uint16 | pixel column and row |
| ``p`` | (M,) uint8 | polarity (1 = ON) |
| ``t_us`` | (M,) int64 | timestamp, microseconds |
| ``n_events`` | () int64 | valid entries |
| ``t_span_us`` | (2,) int64 | the window ``[t0, t1)`` |
| ``triggers_us`` | (K,) int64 | ON trigger times in the window |
| ``n_triggers`` | () int64 | valid entries |
| ``K``, ``dist`` | (3, 3), (5,) float64 | event-camera intrinsics, distortion (``intrinsics=True``) |
| ``frame``, ``frame_t_us`` | (FH, FW) uint8, () int64 | latest frame, its time (-1: none yet; ``frames``) |

The pose action (``Replay-v0``): ``{"has_estimate": Discrete(2), "T_world_cam": Box((4, 4), float64)}``,
the agent's world-from-event-camera pose at the window's last microsecond (``has_estimate = 0``: no
estimate; ``T_world_cam`` is then ignored).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from ..calibration import CameraCalibration

#: Bound of the time entries (microseconds): about 146 000 years either way.
T_BOUND_US = 2**62
#: Bound of the pose action's entries (metres for the translation).
POSE_BOUND = 1e4


def _count_space(high: int) -> spaces.Box:
    return spaces.Box(0, high, (), np.int64)


def _time_space(shape: tuple[int, ...]) -> spaces.Box:
    return spaces.Box(-T_BOUND_US, T_BOUND_US, shape, np.int64)


@dataclass(frozen=True)
class EventPacker:
    """Builds the observation space and packs windows into it (see the module docstring).

    Attributes:
        width, height: sensor size in pixels.
        max_events: event slots per observation.
        max_triggers: trigger slots per observation.
        camera: event-camera calibration to include as ``K`` and ``dist``, or None.
        frame_shape: (FH, FW) of the frame camera to include its latest image, or None.
    """

    width: int
    height: int
    max_events: int
    max_triggers: int = 16
    camera: CameraCalibration | None = None
    frame_shape: tuple[int, int] | None = None

    def space(self) -> spaces.Dict:
        """The observation space."""
        m = self.max_events
        d: dict[str, spaces.Space] = {
            "x": spaces.Box(0, self.width - 1, (m,), np.uint16),
            "y": spaces.Box(0, self.height - 1, (m,), np.uint16),
            "p": spaces.Box(0, 1, (m,), np.uint8),
            "t_us": _time_space((m,)),
            "n_events": _count_space(m),
            "t_span_us": _time_space((2,)),
            "triggers_us": _time_space((self.max_triggers,)),
            "n_triggers": _count_space(self.max_triggers),
        }
        if self.camera is not None:
            d["K"] = spaces.Box(-1e6, 1e6, (3, 3), np.float64)
            d["dist"] = spaces.Box(-1e3, 1e3, (5,), np.float64)
        if self.frame_shape is not None:
            d["frame"] = spaces.Box(0, 255, self.frame_shape, np.uint8)
            d["frame_t_us"] = _time_space(())
        return spaces.Dict(d)

    def pack(self, events: np.ndarray, t0_us: int, t1_us: int, triggers_us: np.ndarray,
             frame: np.ndarray | None = None, frame_t_us: int = -1) -> tuple[dict[str, np.ndarray], int]:
        """One observation (new arrays) and the number of events left out.

        Args:
            events: :data:`~evlc_sim.events.EVENT_DTYPE` events of the window, in arrival order.
            t0_us, t1_us: the window ``[t0, t1)``.
            triggers_us: (T,) ON trigger times in the window (the first ``max_triggers`` are kept).
            frame: (FH, FW) uint8 latest frame (with ``frame_shape``), or None for a blank one.
            frame_t_us: its exposure start (-1: none yet).
        """
        m = self.max_events
        n = min(len(events), m)
        # np.zeros maps fresh zero pages: only the filled part costs time.
        obs = {"x": np.zeros(m, np.uint16), "y": np.zeros(m, np.uint16), "p": np.zeros(m, np.uint8),
               "t_us": np.zeros(m, np.int64)}
        if n:
            e = events[:n]
            obs["x"][:n] = e["x"]
            obs["y"][:n] = e["y"]
            obs["p"][:n] = e["p"]
            obs["t_us"][:n] = e["t"]
        obs["n_events"] = np.array(n, np.int64)
        obs["t_span_us"] = np.array([t0_us, t1_us], np.int64)
        k = min(len(triggers_us), self.max_triggers)
        trig = np.zeros(self.max_triggers, np.int64)
        trig[:k] = np.asarray(triggers_us, np.int64)[:k]
        obs["triggers_us"] = trig
        obs["n_triggers"] = np.array(k, np.int64)
        if self.camera is not None:
            obs["K"] = self.camera.K
            obs["dist"] = self.camera.dist_array.copy()
        if self.frame_shape is not None:
            blank = frame is None
            obs["frame"] = np.zeros(self.frame_shape, np.uint8) if blank else np.array(frame, np.uint8)
            obs["frame_t_us"] = np.array(frame_t_us, np.int64)
        return obs, len(events) - n


#: ``info["labels"]`` entry of an empty event slot (labels: LED id >= 0, -1 scene, -2 noise, -3 hot pixel).
LABEL_PAD = -9


def pack_labels(labels: np.ndarray, max_events: int) -> np.ndarray:
    """(max_events,) int32 GT sources aligned with the observation's event slots, :data:`LABEL_PAD` after."""
    out = np.full(max_events, LABEL_PAD, np.int32)
    n = min(len(labels), max_events)
    out[:n] = labels[:n]
    return out


def pack_annotations(trigger_index: np.ndarray, trigger_us: np.ndarray, led_id: np.ndarray, box: np.ndarray,
                     max_boxes: int) -> dict[str, Any]:
    """LED boxes as fixed-shape arrays (vector environments stack them): the first ``n`` entries are valid.

    Returns:
        ``{"n", "dropped", "trigger_index" (B,) int64, "trigger_us" (B,) int64, "led_id" (B,) int64,
        "box" (B, 4) float64}`` with ``B = max_boxes``, padded with -1 (indices, ids) and 0.
    """
    n = min(len(led_id), max_boxes)
    out: dict[str, Any] = {"n": n, "dropped": len(led_id) - n}
    for key, v, fill in (("trigger_index", trigger_index, -1), ("trigger_us", trigger_us, -1),
                         ("led_id", led_id, -1)):
        a = np.full(max_boxes, fill, np.int64)
        a[:n] = v[:n]
        out[key] = a
    b = np.zeros((max_boxes, 4))
    b[:n] = box[:n]
    out["box"] = b
    return out


def observed_events(obs: dict[str, np.ndarray]) -> np.ndarray:
    """The valid events of an observation as an :data:`~evlc_sim.events.EVENT_DTYPE` array (a copy)."""
    from ..events import EVENT_DTYPE

    n = int(obs["n_events"])
    ev = np.empty(n, EVENT_DTYPE)
    for k, src in (("x", "x"), ("y", "y"), ("p", "p"), ("t", "t_us")):
        ev[k] = obs[src][:n]
    return ev


def pose_action_space() -> spaces.Dict:
    """``Replay-v0``'s action: whether there is an estimate and the (4, 4) world-from-camera pose."""
    return spaces.Dict({"has_estimate": spaces.Discrete(2),
                        "T_world_cam": spaces.Box(-POSE_BOUND, POSE_BOUND, (4, 4), np.float64)})


def pose_action(T_world_cam: np.ndarray | None) -> dict[str, np.ndarray | int]:
    """The pose action for an estimate (None: "no estimate")."""
    if T_world_cam is None:
        return {"has_estimate": 0, "T_world_cam": np.eye(4)}
    return {"has_estimate": 1, "T_world_cam": np.asarray(T_world_cam, np.float64).copy()}


def action_pose(action: dict) -> np.ndarray | None:
    """The (4, 4) pose of a pose action, or None when it says "no estimate"."""
    if not int(action["has_estimate"]):
        return None
    T = np.asarray(action["T_world_cam"], np.float64)
    return T if T.shape == (4, 4) and np.all(np.isfinite(T)) else None
