"""``evlc_sim/Active-v0``: a live synthetic episode whose camera is moved by the agent.

Every step the action, a bounded camera twist, starts a new segment of the episode's
:class:`~evlc_sim.gym.trajectory.TwistTrajectory` (optionally with the hand-shake model on top), and the
:class:`~evlc_sim.synth.generator.SequenceGenerator` synthesises the next window (default 25 ms) from it:
LED emission, sensor, noise and readout as in ``evlc-sim generate``. The built-in pipeline, a
:class:`~evlc_sim.gym.agent.ReferenceAgent` (the time-map decoder and, when the reward, ``info`` or the
renderer needs a pose, detection and SQPnP), runs on the observation the agent gets.

Action: ``Box(-1, 1, (6,), float32)``, ``[wx, wy, wz, vx, vy, vz]`` in the event camera's frame (x right,
y down, z forward), scaled by ``max_angular_rad_s`` and ``max_linear_m_s`` (values outside [-1, 1] are
clipped). Observation: as ``Replay-v0`` (:mod:`evlc_sim.gym.spaces`, without frames).

Reward (per step; the weights are options): ``reward_decoded_leds`` times the number of distinct LEDs of
the scene decoded in the window, plus ``reward_pose_error`` times minus the L1 location error of the
built-in pipeline's pose at the window's end (``-no_estimate_penalty_m`` without one), minus
``leave_penalty`` once when the camera leaves the room (tables in ``docs/gym.md``).

Termination: the camera centre leaves the room (``room_m``, default: a box of ``room_half_m`` around the
start), or, with ``lost_steps > 0``, no LED was decoded for that many steps in a row. Truncation: the
episode's end (``episode_s``).

Seeding: every random draw of an episode (the generator's seed, the hand-shake model, the start jitter)
comes from ``np_random``, so ``reset(seed=s)`` and the same actions give the same bytes.

Scenes: the analytic wall (default, fast: 4 LEDs on a board, no rendering) or a MuJoCo scene
(``backend="mujoco"``: rendered scene-edge events; an action then takes effect up to one keyframe interval
late, see :mod:`evlc_sim.gym.trajectory`, reported as ``info["action_latency_us"]``). The frame camera is
off (its frames are rendered ahead of time, before the actions that move the camera are known).

Resolution: ``width`` x ``height`` (default 320x180) is the IMX636 read out binned, same field of view
(:func:`evlc_sim.calibration.default_calibration`); the LED optics keep their sizes in pixels.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..calibration import default_calibration
from ..config import from_dict
from ..errors import EvlcError
from ..events import EVENT_DTYPE
from ..geometry import exp_so3_many
from ..scene.scenario import build_scene
from ..scene.trajectory import HandConfig
from ..synth.config import resolve_config
from ..synth.generator import SequenceGenerator
from .agent import ReferenceAgent
from .render import last_trigger_boxes, render_window
from .replay import score_pose
from .spaces import EventPacker, pack_annotations, pack_labels
from .trajectory import TwistTrajectory


@dataclass(frozen=True)
class ActiveConfig:
    """Options of ``Active-v0`` (keyword arguments of ``gymnasium.make``).

    Attributes:
        sensitivity: bias preset of the sensor ("low", "medium", "high").
        lux: scene illuminance.
        backend: "analytic" (the flat wall of the static scenario) or "mujoco" (its rendered room).
        width, height: event camera resolution (a binned readout below 1280x720).
        episode_s: episode length (truncation), seconds.
        window_us: step length (a multiple of the generator's 1 ms footprint grid).
        max_angular_rad_s: angular speed of an action component of 1, rad/s.
        max_linear_m_s: linear speed of an action component of 1, m/s.
        hand_shake: add the hand-held sway and tremor of the trajectory module.
        start_jitter_deg: random rotation of the start pose (uniform axis, angle up to this), degrees.
        start_jitter_m: random offset of the start position (per axis, uniform within +-), metres.
        room_m: (x_min, y_min, z_min, x_max, y_max, z_max) of the camera centre; None: ``room_half_m``
            around the start.
        room_half_m: half side of the default room, metres.
        reward_decoded_leds: weight of the decoded-LED count.
        reward_pose_error: weight of minus the pipeline's L1 location error.
        no_estimate_penalty_m: the pose term without an estimate.
        leave_penalty: subtracted when the camera leaves the room.
        lost_steps: terminate after this many steps in a row without a decoded LED (0: never).
        pipeline_method: the built-in pipeline's method ("baseline" or "cmax", as ``evlc-sim localize``).
        pipeline_pose: estimate the pipeline's pose every step (``info`` errors); always on when
            ``reward_pose_error`` is not 0 or ``render_mode`` is "rgb_array".
        max_events, max_triggers, intrinsics: observation layout (:class:`~evlc_sim.gym.spaces.EventPacker`).
        max_boxes: LED box slots of ``info["annotations"]``.
        overrides: further ``key.sub=value`` settings of the sequence config (as ``evlc-sim generate --set``).
    """

    sensitivity: str = "low"
    lux: float = 1200.0
    backend: str = "analytic"
    width: int = 320
    height: int = 180
    episode_s: float = 2.0
    window_us: int = 25_000
    max_angular_rad_s: float = 1.0
    max_linear_m_s: float = 1.0
    hand_shake: bool = False
    start_jitter_deg: float = 0.0
    start_jitter_m: float = 0.0
    room_m: tuple[float, float, float, float, float, float] | None = None
    room_half_m: float = 2.5
    reward_decoded_leds: float = 1.0
    reward_pose_error: float = 0.0
    no_estimate_penalty_m: float = 1.0
    leave_penalty: float = 10.0
    lost_steps: int = 0
    pipeline_method: str = "baseline"
    pipeline_pose: bool = False
    max_events: int = 1 << 18
    max_triggers: int = 16
    max_boxes: int = 256
    intrinsics: bool = True
    overrides: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.backend not in ("analytic", "mujoco"):
            raise ValueError(f"backend must be 'analytic' or 'mujoco', got {self.backend!r}")
        if self.window_us <= 0 or self.window_us % 1000:
            raise ValueError(f"window_us must be a positive multiple of 1000 us, got {self.window_us}")
        if self.episode_s * 1e6 < self.window_us:
            raise ValueError(f"episode_s ({self.episode_s}) is shorter than one step ({self.window_us} us)")
        if self.max_angular_rad_s < 0 or self.max_linear_m_s < 0:
            raise ValueError("max_angular_rad_s and max_linear_m_s must be >= 0")
        if self.lost_steps < 0:
            raise ValueError(f"lost_steps must be >= 0, got {self.lost_steps}")


class ActiveEnv(gym.Env):
    """A live synthetic episode (see the module docstring).

    Args:
        render_mode: None or ``"rgb_array"``.
        **options: fields of :class:`ActiveConfig`.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 40}

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EvlcError(f"render_mode {render_mode!r}: choose None or 'rgb_array'")
        if "overrides" in options and isinstance(options["overrides"], str):
            options = dict(options, overrides=(options["overrides"],))
        self.config = c = from_dict(ActiveConfig, options, _where="Active-v0")
        self.render_mode = render_mode
        self.seq_config = resolve_config(
            "static", c.sensitivity, c.lux, c.episode_s, 0,
            overrides=[f"scene.backend={c.backend}", f"sensor.width={c.width}", f"sensor.height={c.height}",
                       "frame_camera.enabled=false", f"window_us={c.window_us}", *c.overrides])
        # The start pose and the LED map, from the scene (built once; each episode's generator has its own).
        sc = self.seq_config
        #: The true cameras; ``camera`` and ``led_map`` are what the current episode reports (they differ
        #: only with an error budget, ``overrides=["errors.profile=realistic"]``).
        self.calibration = default_calibration(sc.calibration, (sc.sensor.width, sc.sensor.height))
        self.camera = self.calibration.event
        scene = build_scene(sc.scenario, sc.scene, sc.static, sc.lux, sc.protocol.num_bits)
        self.start_T_world_cam = scene.tripod_pose(sc.static)
        self.led_map = {led.led_id: np.asarray(led.position, np.float64) for led in scene.leds}
        p0 = self.start_T_world_cam[:3, 3]
        self.room_m = np.asarray(c.room_m if c.room_m is not None else
                                 (*(p0 - c.room_half_m), *(p0 + c.room_half_m)), np.float64)
        self.packer = EventPacker(self.camera.width, self.camera.height, c.max_events, c.max_triggers,
                                  self.camera if c.intrinsics else None)
        self.observation_space = self.packer.space()
        self.action_space = spaces.Box(-1.0, 1.0, (6,), np.float32)
        self._scale = np.array([c.max_angular_rad_s] * 3 + [c.max_linear_m_s] * 3)
        self._gen: SequenceGenerator | None = None
        self.trajectory: TwistTrajectory | None = None
        self._last: dict[str, Any] | None = None

    @property
    def generator(self) -> SequenceGenerator | None:
        """The current episode's generator (None before the first reset)."""
        return self._gen

    # -- episode -----------------------------------------------------------------------------------
    def _start_pose(self) -> np.ndarray:
        c, rng = self.config, self.np_random
        T = self.start_T_world_cam.copy()
        axis = rng.normal(size=3)
        axis /= max(np.linalg.norm(axis), 1e-12)
        angle = np.radians(c.start_jitter_deg) * rng.uniform(0.0, 1.0)
        T[:3, :3] = exp_so3_many(axis * angle)[0] @ T[:3, :3]
        T[:3, 3] += rng.uniform(-c.start_jitter_m, c.start_jitter_m, 3)
        return T

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._close_generator()
        rng = self.np_random
        gen_seed = int(rng.integers(0, 2**31 - 1))
        hand_rng = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
        T0 = self._start_pose()
        c = self.config
        hand = HandConfig() if c.hand_shake else None
        self.trajectory = TwistTrajectory(T0, self.calibration.event.body_from_cam, hand, hand_rng)
        self._gen = SequenceGenerator(replace(self.seq_config, seed=gen_seed), self.trajectory)
        # What the episode's files would report (the error budget, if any): the agents' camera and LED map.
        self.camera = self._gen.errors.calibration.event
        self.led_map = self._gen.reported_led_map()
        self.packer = replace(self.packer, camera=self.camera if c.intrinsics else None)
        self._pipeline = self._make_pipeline()
        self._lost = 0
        self._steps = 0
        ev = np.zeros(0, EVENT_DTYPE)
        obs, _ = self.packer.pack(ev, 0, 0, np.zeros(0, np.int64))
        info = self._info(0, 0, ev, np.zeros(0, np.int32), 0, set())
        self._last = {"events": ev, "t0": 0, "t1": 0, "boxes": last_trigger_boxes(info["annotations"]),
                      "T_gt": info["gt_T_world_cam"], "decoded": set(), "T_est": None, "detections": []}
        return obs, info

    def _info(self, t0: int, t1: int, events: np.ndarray, source: np.ndarray, dropped: int,
              decoded: set[int]) -> dict[str, Any]:
        """The window's ``info`` (``docs/gym.md``): span, GT pose at its end, LED boxes, labels, decodes."""
        gen, c = self._gen, self.config
        # The boxes of the ON triggers in [t0, t1) (a rendered scene makes them up to a keyframe ahead).
        ann, on = gen.annotations(), gen.on_triggers_us
        k0, k1 = np.searchsorted(on, [t0, t1])
        new = slice(*np.searchsorted(ann.frame, [k0, k1]))
        fr = ann.frame[new]
        return {
            "window": self._steps, "t_span_us": np.array([t0, t1], np.int64),
            "events_total": len(events), "events_dropped": dropped,
            "gt_T_world_cam": self.trajectory.camera_pose(np.array([float(max(t1 - 1, 0))]))[0],
            "annotations": pack_annotations(fr, on[fr], ann.led_id[new], ann.box[new], c.max_boxes),
            "visible_leds": sorted(set(int(i) for i in ann.led_id[new])),
            "decoded_leds": sorted(decoded),
            "labels": pack_labels(source, c.max_events),
        }

    def step(self, action):
        gen, traj, c = self._gen, self.trajectory, self.config
        if gen is None or traj is None:
            raise EvlcError("Active-v0: call reset() before step()")
        if gen.done:
            raise EvlcError("Active-v0: the episode has ended; call reset()")
        a = np.clip(np.asarray(action, np.float64).reshape(6), -1.0, 1.0) * self._scale
        t0 = gen.t_us
        applied = traj.set_twist(float(t0), a[:3], a[3:])
        out = gen.step(t0 + c.window_us)
        t1 = out.t1_us
        self._steps += 1
        on = gen.on_triggers_us
        trig = on[(on >= t0) & (on < t1)]
        obs, dropped = self.packer.pack(out.events, t0, t1, trig)
        # The built-in pipeline sees what the agent sees (the packed window).
        agent = self._pipeline
        T_est = None
        if self._needs_pose:
            agent.act(obs)
            T_est = agent.last_estimate.T_world_cam if agent.last_estimate is not None else None
        else:
            agent.observe(obs)
        decoded = agent.decoded_leds(obs)
        info = self._info(t0, t1, out.events, out.source, dropped, decoded)
        T_gt = info["gt_T_world_cam"]
        reward = c.reward_decoded_leds * len(decoded)
        pose_reward, scored = score_pose(T_est, T_gt, c.no_estimate_penalty_m)
        if c.reward_pose_error:
            reward += c.reward_pose_error * pose_reward
        lo, hi = self.room_m[:3], self.room_m[3:]
        p = T_gt[:3, 3]
        left = bool(np.any(p < lo) or np.any(p > hi))
        self._lost = 0 if decoded else self._lost + 1
        terminated = left or (c.lost_steps > 0 and self._lost >= c.lost_steps)
        if left:
            reward -= c.leave_penalty
        truncated = gen.done and not terminated
        info.update(scored, left_room=left, action_latency_us=float(applied - t0))
        est = agent.last_estimate if self._needs_pose else None
        self._last = {"events": out.events, "t0": t0, "t1": t1, "T_gt": T_gt, "decoded": decoded,
                      "T_est": T_est,
                      "boxes": last_trigger_boxes(info["annotations"]),
                      "detections": [(o.led_id, o.u, o.v) for o in est.leds] if est is not None else []}
        return obs, float(reward), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array" or self._last is None:
            return None
        s = self._last
        text = (f"t = {s['t0'] / 1e3:.0f}-{s['t1'] / 1e3:.0f} ms  {len(s['events']):,} ev  "
                f"decoded {len(s['decoded'])}")
        return render_window(s["events"], self.camera, boxes=s["boxes"], detections=s["detections"],
                             led_map=self.led_map, T_estimate=s["T_est"], T_gt=s["T_gt"], text=text)

    def _make_pipeline(self) -> ReferenceAgent:
        c = self.config
        return ReferenceAgent.for_env(self, method=c.pipeline_method)

    @property
    def _needs_pose(self) -> bool:
        c = self.config
        return c.pipeline_pose or c.reward_pose_error != 0 or self.render_mode == "rgb_array"

    def _close_generator(self) -> None:
        if self._gen is not None:
            self._gen.close()
            self._gen = None

    def close(self) -> None:
        self._close_generator()
