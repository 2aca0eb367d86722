"""The reference agent: the localization pipeline of ``evlc-sim localize`` as a policy.

:class:`ReferenceAgent` drives a :class:`~evlc_sim.pipeline.localizer.Localizer` with the observations of an
environment: each observation's events are fed as one window (one CMax motion window), the decodes of the
look-back are taken at each ON trigger of the window (``triggers_us``, where the CLI trims the look-back
and scores the boxes) and the pose is estimated at the window's last microsecond, the time ``Replay-v0``
scores. On ``Replay-v0`` with its default windows (the intervals of ``evlc-sim localize``) this is exactly
the CLI's loop, so :func:`run_reference` gives the CLI's detection rate and pose errors on the same
sequence, with the same options (:meth:`ReferenceAgent.for_env`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..calibration import CameraCalibration
from ..errors import EvlcError
from ..pipeline.decoder import DecoderConfig
from ..pipeline.localize import LocalizeConfig, choose_warp, frame_record, localize_config
from ..pipeline.localizer import LocalizationEstimate, Localizer, LocalizerSetup, MotionWindows, SensorDecodes
from ..pipeline.metrics import summarize_frames
from .spaces import observed_events, pose_action


class ReferenceAgent:
    """The pipeline as a policy (see the module docstring).

    Args:
        camera: the event camera.
        led_map: LED id -> (3,) world position, metres.
        cfg: pipeline parameters (``evlc-sim localize``'s; see :meth:`for_env`).
        warp: the CMax warp ("flow" or "rotation"); needed with ``method = "cmax"`` and ``cfg.warp = "auto"``.
        warp_reason: why this warp (for reports).

    Attributes:
        last_estimate: the estimate behind the last action (None before the first).
        trigger_decodes: the decodes at each ON trigger of the last window, by trigger time.
    """

    def __init__(self, camera: CameraCalibration, led_map: Mapping[int, np.ndarray], cfg: LocalizeConfig,
                 warp: str | None = None, warp_reason: str = "requested") -> None:
        self.camera, self.led_map, self.cfg = camera, dict(led_map), cfg
        self.warp, self.warp_reason = warp, warp_reason
        self.localizer: Localizer | None = None
        self.last_estimate: LocalizationEstimate | None = None
        self.trigger_decodes: dict[int, SensorDecodes] = {}

    @classmethod
    def for_env(cls, env, *, method: str = "baseline", warp: str = "auto", gate: str = "paper",
                tolerance: float = 0.1, num_bits: int | None = None, lookback_us: int = 25000,
                ransac: bool = False) -> ReferenceAgent:
        """An agent for an ``evlc_sim`` environment with the options of ``evlc-sim localize``.

        On ``Replay-v0`` the decoder settings and the ``auto`` warp come from the sequence as the CLI takes
        them (:func:`~evlc_sim.pipeline.localize.localize_config`); on ``Active-v0`` from the episode's
        protocol, and ``auto`` is the flow warp (the static scenario's room).
        """
        u = env.unwrapped
        seq = getattr(u, "seq", None)
        if seq is not None:  # Replay-v0
            cfg = localize_config(seq, method=method, warp=warp, gate=gate, tolerance=tolerance,
                                  num_bits=num_bits, lookback_us=lookback_us, ransac=ransac)
            used, why = choose_warp(seq, warp) if method == "cmax" else (None, "baseline")
        else:  # Active-v0: the episode's protocol
            proto = u.seq_config.protocol
            try:
                dec = DecoderConfig(proto.base_period_us, tolerance, num_bits or proto.num_bits, gate)  # type: ignore[arg-type]
            except ValueError as exc:
                raise EvlcError(str(exc)) from None
            cfg = LocalizeConfig(decoder=dec, method=method, warp=warp, lookback_us=lookback_us,  # type: ignore[arg-type]
                                 ransac=ransac)
            used, why = ((warp if warp != "auto" else "flow"), "Active-v0: the static scenario's room") \
                if method == "cmax" else (None, "baseline")
        return cls(u.camera, u.led_map, cfg, used, why)

    def reset(self) -> None:
        """Forget the episode (a new Localizer is made at the next observation)."""
        self.localizer = None
        self.last_estimate = None
        self.trigger_decodes = {}

    def observe(self, obs: Mapping[str, np.ndarray]) -> Localizer | None:
        """Feed the observation's window and take the decodes at its ON triggers (a new episode when the
        window starts before the fed time); returns the localizer, or None for an empty final window."""
        t0, t1 = (int(v) for v in obs["t_span_us"])
        self.trigger_decodes = {}
        if t1 <= t0:
            return None
        loc = self.localizer
        if loc is None or t0 <= loc.t_fed_us:
            loc = self.localizer = Localizer(LocalizerSetup(self.camera, self.led_map, MotionWindows(t0),
                                                            self.warp, self.warp_reason), self.cfg)
        loc.feed(observed_events(obs), t1 - 1, copy=False)
        for t_k in obs["triggers_us"][:int(obs["n_triggers"])]:
            self.trigger_decodes[int(t_k)] = loc.decodes_at(int(t_k))
        return loc

    def act(self, obs: Mapping[str, np.ndarray]) -> dict[str, Any]:
        """The pose action for an observation: the estimate at its window's last microsecond."""
        loc = self.observe(obs)
        if loc is None:
            self.last_estimate = None
            return pose_action(None)
        self.last_estimate = loc.estimate(int(obs["t_span_us"][1]) - 1)
        return pose_action(self.last_estimate.T_world_cam)

    def decoded_leds(self, obs: Mapping[str, np.ndarray]) -> set[int]:
        """LEDs of the map decoded in the observation's window (call after :meth:`observe` or :meth:`act`)."""
        t0, t1 = (int(v) for v in obs["t_span_us"])
        if self.localizer is None or t1 <= t0:
            return set()
        d = self.localizer.decodes_at(t1 - 1)
        ids = d.led_id[d.t_decoded_us >= t0]
        return set(int(i) for i in np.unique(ids)) & set(self.led_map)

    def box_hits(self, annotations: Mapping[str, Any]) -> tuple[int, int]:
        """``(boxes, boxes hit)`` of an ``info["annotations"]`` of the last window: a box counts when a
        decode of its ID lies in it at its trigger (the paper's detection rate)."""
        n = int(annotations["n"])
        total = hit = 0
        for t_k in np.unique(annotations["trigger_us"][:n]):
            sel = np.flatnonzero(annotations["trigger_us"][:n] == t_k)
            d = self.trigger_decodes.get(int(t_k))
            total += len(sel)
            if d is not None:
                hit += int(d.box_hits(annotations["box"][sel], annotations["led_id"][sel]).sum())
        return total, hit


def run_reference(env, agent: ReferenceAgent, seed: int | None = None) -> dict[str, Any]:
    """Run the agent through one ``Replay-v0`` episode and score it as ``evlc-sim localize`` does.

    Returns:
        ``{"frames": [...], "summary": {...}, "rewards": [...]}``: the frame records of the windows that end
        at a frame time (:func:`~evlc_sim.pipeline.localize.frame_record`), the detection rate and error
        statistics (:func:`~evlc_sim.pipeline.metrics.summarize_frames`), and every step's reward.
    """
    agent.reset()
    obs, info = env.reset(seed=seed)
    frames: list[dict[str, Any]] = []
    rewards: list[float] = []
    boxes = hit = 0
    while True:
        action = agent.act(obs)
        b, h = agent.box_hits(info["annotations"])
        boxes, hit = boxes + b, hit + h
        if info.get("is_frame") and agent.last_estimate is not None:
            gt = info["gt_T_world_cam"][:3, 3] if "gt_T_world_cam" in info else None
            frames.append(frame_record(agent.last_estimate, gt))
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(float(reward))
        if terminated or truncated:
            break
    summary = summarize_frames(frames, boxes, hit)
    summary["leds_decoded"] = sorted({i for f in frames for i in f["leds"]})
    return {"frames": frames, "summary": summary, "rewards": rewards}
