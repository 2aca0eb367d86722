"""``evlc_sim/Replay-v0``: step through a recorded sequence (real E-VLC or synthetic) window by window.

Each observation is one window of events (:mod:`evlc_sim.gym.spaces`); the action is the agent's estimate
of the event camera's world pose at the window's last microsecond (or "no estimate"); the reward is minus
the L1 location error against the ground truth there (``-no_estimate_penalty_m`` without an estimate, 0
when the sequence has no GT poses). The episode terminates when the last window has been scored.

Windows (``window_us = None``, the default) are the intervals of ``evlc-sim localize``: from the first ON
trigger (or the first event, if earlier) to each frame time (40 fps, 25 ms) and to the last ON trigger,
each holding the events with ``t_prev < t <= t_end`` (the window ``[t_prev + 1, t_end + 1)``), then
windows of the median frame interval to the last event. So an agent asked for a pose at the end of
every window is asked at every evaluation time of ``evlc-sim localize``. With ``window_us`` set, windows
are that long from the same start.

``info`` describes the window of the observation it comes with (its span, the GT pose at its end, its
LED boxes as fixed-size arrays, the GT source of each observed event for synthetic sequences) and, after
a step, the scored action (``has_estimate``; ``error_l1_m``, ``error_m``, ``error_deg`` when there is an
estimate and GT). Keys without a value are left out, so vector environments mask them. The table is in
``docs/gym.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ..config import from_dict
from ..errors import EvlcError
from ..events import EVENT_DTYPE
from ..io.sequence import Sequence
from ..pipeline.metrics import location_errors
from .render import last_trigger_boxes, render_window
from .spaces import EventPacker, action_pose, pack_annotations, pack_labels, pose_action_space

#: Window length when the sequence has no frame times (the paper's 40 fps).
DEFAULT_WINDOW_US = 25_000


@dataclass(frozen=True)
class ReplayConfig:
    """Options of ``Replay-v0`` (keyword arguments of ``gymnasium.make``).

    Attributes:
        window_us: window length; None: the frame intervals of ``evlc-sim localize`` (module docstring).
        max_events: event slots per observation.
        max_triggers: trigger slots per observation.
        max_boxes: LED box slots of ``info["annotations"]``.
        intrinsics: include the event camera's ``K`` and ``dist`` in the observation.
        frames: include the latest frame-camera image (the sequence must have a video).
        labels: put the GT event sources of synthetic sequences in ``info["labels"]``.
        no_estimate_penalty_m: the reward for "no estimate" is minus this.
        calibration: calibration file for a real sequence (default: its ``calibration.yaml`` or the
            documented default).
    """

    window_us: int | None = None
    max_events: int = 1 << 19
    max_triggers: int = 16
    max_boxes: int = 256
    intrinsics: bool = True
    frames: bool = False
    labels: bool = True
    no_estimate_penalty_m: float = 1.0
    calibration: str | None = None

    def __post_init__(self) -> None:
        if self.window_us is not None and self.window_us <= 0:
            raise ValueError(f"window_us must be positive, got {self.window_us}")
        if self.max_events <= 0 or self.max_triggers <= 0 or self.max_boxes <= 0:
            raise ValueError("max_events, max_triggers and max_boxes must be positive")


def window_bounds(seq: Sequence, window_us: int | None = None) -> np.ndarray:
    """(K + 1,) int64 boundaries: window ``k`` is ``[b[k], b[k + 1])`` (see the module docstring)."""
    ev = seq.events
    if ev.n_events == 0:
        raise EvlcError(f"{seq.path}: the event file holds no events")
    t_first, t_stop = int(ev.t_first_us), int(ev.t_last_us) + 1
    on = seq.on_triggers_us
    start = min(int(on[0]), t_first) if len(on) else t_first
    if window_us is not None:
        n = max(1, -(-(t_stop - start) // window_us))
        return np.minimum(start + np.arange(n + 1, dtype=np.int64) * window_us, t_stop)
    frames = np.asarray(seq.frame_times_us, np.int64)
    ends = sorted(set(int(t) for t in frames if t >= start) | ({int(on[-1])} if len(on) else set()))
    bounds = [start] + [e + 1 for e in ends]
    step = int(np.median(np.diff(frames))) if len(frames) > 1 else DEFAULT_WINDOW_US
    step = step if step > 0 else DEFAULT_WINDOW_US
    while bounds[-1] < t_stop:
        bounds.append(min(bounds[-1] + step, t_stop))
    return np.asarray(bounds, np.int64)


def rotation_error_deg(R_est: np.ndarray, R_gt: np.ndarray) -> float:
    """Angle (degrees) of ``R_est^T R_gt`` (``R_est`` projected onto a rotation first)."""
    u, _, vt = np.linalg.svd(R_est)
    R = u @ vt
    if np.linalg.det(R) < 0:
        return 180.0
    c = (np.trace(R.T @ R_gt) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def score_pose(T_est: np.ndarray | None, T_gt: np.ndarray | None,
               penalty_m: float) -> tuple[float, dict[str, Any]]:
    """Reward and the ``info`` keys of a pose estimate against the GT (either may be None): ``has_estimate``,
    and ``error_l1_m``, ``error_m`` (metres), ``error_deg`` when both poses are there."""
    out: dict[str, Any] = {"has_estimate": T_est is not None}
    if T_gt is None:
        return 0.0, out
    if T_est is None:
        return -float(penalty_m), out
    l1, l2 = location_errors(T_est[:3, 3], T_gt[:3, 3])
    out.update(error_l1_m=l1, error_m=l2, error_deg=rotation_error_deg(T_est[:3, :3], T_gt[:3, :3]))
    return -l1, out


class ReplayEnv(gym.Env):
    """Replay of a sequence folder (see the module docstring).

    Args:
        sequence: the sequence folder.
        render_mode: None or ``"rgb_array"``.
        **options: fields of :class:`ReplayConfig`.

    Raises:
        EvlcError: for an unknown option, a folder that is not a sequence, or ``frames=True`` without a video.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 40}

    def __init__(self, sequence: str | Path, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EvlcError(f"render_mode {render_mode!r}: choose None or 'rgb_array'")
        self.config = from_dict(ReplayConfig, options, _where="Replay-v0")
        self.render_mode = render_mode
        self.seq = Sequence.open(sequence, calibration=self.config.calibration)
        self.camera = self.seq.calibration.event
        self.bounds = window_bounds(self.seq, self.config.window_us)
        self.led_map = self.seq.led_map
        self._frame_set = set(int(t) for t in self.seq.frame_times_us)
        self._on = self.seq.on_triggers_us
        # GT at every window's last microsecond, interpolated once.
        has_gt = self.seq.gt_poses is not None
        self._gt_ends = self.seq.gt_camera_pose(self.bounds[1:] - 1) if has_gt else None
        ann = self.seq.annotations
        order = np.argsort(ann.frame, kind="stable")
        self._ann = (ann.frame[order], ann.led_id[order], ann.box[order])
        frame_shape = None
        self._video = None
        if self.config.frames:
            if self.seq.video_path is None:
                raise EvlcError(f"{self.seq.path}: frames=True but the sequence has no frame video")
            from ..io.video import VideoFrames

            probe = VideoFrames(self.seq.video_path)
            frame_shape = (probe.height, probe.width)
            probe.close()
        self.packer = EventPacker(self.camera.width, self.camera.height, self.config.max_events,
                                  self.config.max_triggers, self.camera if self.config.intrinsics else None,
                                  frame_shape)
        self.observation_space = self.packer.space()
        self.action_space = pose_action_space()
        self._k = 0
        self._last: dict[str, Any] | None = None

    @property
    def n_windows(self) -> int:
        return len(self.bounds) - 1

    # -- windows ------------------------------------------------------------------------------------
    def _window(self, k: int) -> tuple[np.ndarray, int, int, int, int]:
        t0, t1 = int(self.bounds[k]), int(self.bounds[k + 1])
        ev = self.seq.events
        i0, i1 = ev.index_at(t0), ev.index_at(t1)
        return ev.read(i0, i1), t0, t1, i0, i1

    def _gt(self, k: int) -> np.ndarray | None:
        """GT world-from-camera pose at the end of window ``k`` (a copy), or None."""
        return None if self._gt_ends is None else self._gt_ends[k].copy()

    def _observe(self, k: int) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        events, t0, t1, i0, i1 = self._window(k)
        a, b = np.searchsorted(self._on, [t0, t1])
        trig = self._on[a:b]
        frame, frame_t = None, -1
        if self._video is not None:
            ft = np.asarray(self.seq.frame_times_us)
            j = int(np.searchsorted(ft, t1, side="left")) - 1
            if j >= 0:
                frame, frame_t = self._video.frame(j), int(ft[j])
                if frame is None:
                    frame_t = -1
        obs, dropped = self.packer.pack(events, t0, t1, trig, frame, frame_t)
        fr, ids, boxes = self._ann
        c0, c1 = np.searchsorted(fr, [a, b])
        info: dict[str, Any] = {
            "window": k, "t_span_us": np.array([t0, t1], np.int64), "is_frame": (t1 - 1) in self._frame_set,
            "events_total": len(events), "events_dropped": dropped,
            "annotations": pack_annotations(fr[c0:c1], self._on[fr[c0:c1]], ids[c0:c1], boxes[c0:c1],
                                            self.config.max_boxes),
        }
        T_gt = self._gt(k)
        if T_gt is not None:
            info["gt_T_world_cam"] = T_gt
        if self.config.labels:
            labels = self.seq.event_sources(i0, i0 + len(events) - dropped)
            if labels is not None:
                info["labels"] = pack_labels(labels, self.config.max_events)
        self._last = {"events": events, "t0": t0, "t1": t1, "boxes": last_trigger_boxes(info["annotations"]),
                      "T_gt": T_gt, "T_est": None, "error": None}
        return obs, info

    # -- gymnasium API ------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Back to the first window (the replay is deterministic; ``seed`` seeds ``np_random`` only)."""
        super().reset(seed=seed)
        if self._video is not None:
            self._video.close()
            self._video = None
        if self.config.frames:
            from ..io.video import VideoFrames

            self._video = VideoFrames(self.seq.video_path)
        self._k = 0
        return self._observe(0)

    def step(self, action):
        if self._last is None:
            raise EvlcError("Replay-v0: call reset() before step()")
        if self._k >= self.n_windows:
            raise EvlcError("Replay-v0: the episode has terminated; call reset()")
        T_est = action_pose(action)
        reward, scored = score_pose(T_est, self._gt(self._k), self.config.no_estimate_penalty_m)
        scored_state = dict(self._last, T_est=T_est, error=scored.get("error_l1_m"))
        self._k += 1
        terminated = self._k >= self.n_windows
        if terminated:
            t_end = int(self.bounds[-1])
            obs, _ = self.packer.pack(np.zeros(0, EVENT_DTYPE), t_end, t_end, np.zeros(0, np.int64))
            none = np.zeros(0, np.int64)
            info = {"window": self._k, "t_span_us": np.array([t_end, t_end], np.int64), "is_frame": False,
                    "events_total": 0, "events_dropped": 0,
                    "annotations": pack_annotations(none, none, none, np.zeros((0, 4)),
                                                    self.config.max_boxes)}
        else:
            obs, info = self._observe(self._k)
        info.update(scored)
        self._last = scored_state  # render shows the window just scored
        return obs, float(reward), terminated, False, info

    def render(self):
        if self.render_mode != "rgb_array" or self._last is None:
            return None
        s = self._last
        text = f"{self.seq.name}  t = {s['t0'] / 1e3:.1f}-{s['t1'] / 1e3:.1f} ms  {len(s['events']):,} events"
        if s["error"] is not None:
            text += f"  L1 error {s['error']:.3f} m"
        return render_window(s["events"], self.camera, boxes=s["boxes"], led_map=self.led_map,
                             T_estimate=s["T_est"], T_gt=s["T_gt"], text=text)

    def close(self) -> None:
        if self._video is not None:
            self._video.close()
            self._video = None
        self.seq.close()
