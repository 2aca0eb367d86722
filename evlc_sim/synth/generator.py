"""Sequence synthesis: a config and a seed in, a sequence folder in the E-VLC layout out.

:class:`SequenceGenerator` runs window by window (``step``), so a live environment can drive it; the whole
sequence is a pure function of the resolved config and its seed, whatever the window length.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import h5py
import numpy as np

from .. import __version__
from ..calibration import Calibration, CalibrationConfig, default_calibration
from ..config import from_dict, load_yaml, merge, parse_override, preset, to_dict, write_yaml
from ..sim.emission import FootprintImager, LedOpticsConfig, footprint_box, image_leds, scene_floor_lux
from ..errors import EvlcError
from ..events import EVENT_DTYPE, merge_time_sorted
from ..geometry import invert
from ..io import layout
from ..io.atomic import atomic_dir, atomic_write_text
from ..io.cvat import Annotations, write_cvat
from ..io.events_h5 import EventsWriter
from ..io.sequence import write_led_map, write_poses
from ..kernels.rng import derive_key
from ..sim.noise import NoiseConfig, NoiseModel
from ..progress import Progress
from ..sim.protocol import ProtocolConfig, Transmitter, TransmitterBank
from ..sim.readout import Readout, ReadoutConfig
from ..scene.frame_camera import FrameCamera, FrameCameraConfig, FrameVideoWriter, FrameWorker
from ..scene.scenario import Scenario, SceneConfig, body_twist, build_scene, tripod_pose
from ..scene.wall import StaticSceneConfig, StaticWallScene
from ..scene.sampling import SceneEventsConfig, SceneSampler, camera_twist
from ..sim.sensor import LedInput, SensorConfig, SensorModel, check_sensor_config
from ..scene.trajectory import StaticTrajectory, TrajectoryConfig, make_trajectory

Sensitivity = Literal["low", "medium", "high", "custom"]


@dataclass(frozen=True)
class TransmitterConfig:
    """Microcontroller timing of the LED transmitters.

    Attributes:
        phase_spread_us: MCU start phases are drawn uniformly in ``[0, phase_spread_us)``.
        drift_ppm_sigma: spread of the MCU clock rate errors (ppm, 1 sigma).
        jitter_us: per-edge timing jitter (1 sigma, us).
    """

    phase_spread_us: float = 20000.0
    drift_ppm_sigma: float = 20.0
    jitter_us: float = 0.5


@dataclass(frozen=True)
class SequenceConfig:
    """Everything that defines one synthetic sequence (with the seed, it defines every byte).

    Attributes:
        scenario: motion scenario.
        sensitivity: name of the bias preset the sensor biases came from (a label; biases are in ``sensor``).
        lux: scene illuminance in lux.
        duration_s: length of the sequence in seconds.
        seed: seed of every random draw.
        window_us: synthesis window (memory and progress granularity; does not change the output).
        footprint_update_us: how often LED images are re-projected (a grid independent of ``window_us``).
        trigger_rate_hz: hardware trigger rate (120 Hz in E-VLC).
        trigger_offset_us: time of the first ON trigger edge.
        pose_rate_hz: motion-capture rate of the GT poses.
        pose_noise_m: motion-capture position noise (1 sigma, metres).
        frame_every_n_triggers: a frame at the first of every n ON triggers.
        protocol, transmitters, optics, sensor, readout, noise, calibration: the components' configs.
        static: the tripod of the static scenario (distance and angles from ``static.target_site``).
        scene: which MuJoCo scene (or the analytic wall) the sequence is rendered in.
        scene_events: adaptive sampling of the rendered scene for scene-edge events.
        frame_camera: the Basler frame camera.
        trajectory: the recorder's motion for the moving scenarios (``kind`` must equal ``scenario``; the
            scenario presets set it with anchors from the scene geometry).
    """

    scenario: Scenario = "static"
    sensitivity: Sensitivity = "medium"
    lux: float = 1200.0
    duration_s: float = 2.0
    seed: int = 0
    window_us: int = 10000
    footprint_update_us: int = 1000
    trigger_rate_hz: float = 120.0
    trigger_offset_us: int = 1000
    pose_rate_hz: float = 100.0
    pose_noise_m: float = 0.0002
    frame_every_n_triggers: int = 3
    protocol: ProtocolConfig = field(default_factory=ProtocolConfig)
    transmitters: TransmitterConfig = field(default_factory=TransmitterConfig)
    optics: LedOpticsConfig = field(default_factory=LedOpticsConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    readout: ReadoutConfig = field(default_factory=ReadoutConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    calibration: CalibrationConfig = field(default_factory=CalibrationConfig)
    static: StaticSceneConfig = field(default_factory=StaticSceneConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)
    scene_events: SceneEventsConfig = field(default_factory=SceneEventsConfig)
    frame_camera: FrameCameraConfig = field(default_factory=FrameCameraConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)

    def __post_init__(self) -> None:
        if self.duration_s <= 0:
            raise ValueError(f"duration_s must be positive, got {self.duration_s}")
        if self.lux <= 0:
            raise ValueError(f"lux must be positive, got {self.lux}")
        if self.window_us <= 0 or self.footprint_update_us <= 0 or self.window_us % self.footprint_update_us:
            raise ValueError(
                f"window_us ({self.window_us}) must be a positive multiple of footprint_update_us "
                f"({self.footprint_update_us})"
            )


#: Longest time (us) between two updates of the scene illuminance that the noise rates follow.
NOISE_MAP_US = 10_000


def resolve_config(
    scenario: str | None = None, sensitivity: str | None = None, lux: float | None = None,
    duration_s: float | None = None, seed: int | None = None, config_file: str | Path | None = None,
    overrides: list[str] | None = None,
) -> SequenceConfig:
    """Layer presets and user settings into one :class:`SequenceConfig`.

    Order (later wins): defaults, ``configs/scenarios/<scenario>.yaml``,
    ``configs/sensitivity/<sensitivity>.yaml``, ``config_file``, the explicit arguments, ``overrides``
    (``key.sub=value`` strings).
    """
    user = load_yaml(config_file) if config_file else {}
    scen = scenario or user.get("scenario") or "static"
    sens = sensitivity or user.get("sensitivity") or "medium"
    layers: list[dict[str, Any]] = [preset("scenarios", scen)]
    if sens != "custom":
        layers.append(preset("sensitivity", sens))
    layers.append(user)
    cli: dict[str, Any] = {"scenario": scen, "sensitivity": sens}
    for k, v in (("lux", lux), ("duration_s", duration_s), ("seed", seed)):
        if v is not None:
            cli[k] = v
    layers.append(cli)
    for o in overrides or []:
        layers.append(parse_override(o))
    return from_dict(SequenceConfig, merge({}, *layers))


@dataclass
class WindowOutput:
    """Output of one synthesis window ``[t0_us, t1_us)``.

    Attributes:
        events: time-sorted :data:`EVENT_DTYPE` events stamped in the window.
        source: (N,) int32 ground-truth source per event.
        frames: frame-camera frames whose exposure started in the window: ``(index, t_us, (H, W) uint8)``.

    The arrays belong to the window: later steps never write into them (:func:`write_sequence` stores
    them in its writer thread while the next windows are made).
    """

    t0_us: int
    t1_us: int
    events: np.ndarray
    source: np.ndarray
    frames: list = field(default_factory=list)


class SequenceGenerator:
    """Window-by-window synthesis of one sequence.

    Per scene-sample interval (:mod:`evlc_sim.scene.sampling`; one interval per window for a still camera)
    the LED footprints are re-projected at the interval start (occlusion by the depth test against the
    nearest rendered keyframe), the sensor gets the LED edges and the scene illuminance at both ends, and
    on every ``footprint_update_us`` grid point the background noise of the elapsed grid step (its rates
    from a recent rendered keyframe's illuminance) joins the stream before the readout. A moving rendered
    camera goes one keyframe interval at a time: when one starts, the footprints and annotation boxes of
    all its sample intervals are made from its samples and the sensor computes the scene pixels no LED
    lights in one pass (:meth:`evlc_sim.sim.sensor.SensorModel.begin_scene_pair`); its events are released
    window by window. Annotations (per ON trigger) and frames (per third ON trigger, made ahead in a worker
    thread) are made as the synthesis passes their times. Use it as a context manager (or call
    :meth:`close`) to stop the renderer's and the frame camera's threads.

    Args:
        cfg: the resolved config.
    """

    def __init__(self, cfg: SequenceConfig) -> None:
        check_sensor_config(cfg.sensor)
        self.cfg = cfg
        # Children are indexed, so adding one keeps the draws of the earlier ones.
        seeds = np.random.SeedSequence(cfg.seed).spawn(7)
        rng_sensor, rng_tx, rng_pose, rng_readout, rng_noise, rng_traj = (
            np.random.default_rng(s) for s in seeds[:6])
        self.calibration: Calibration = default_calibration(cfg.calibration)
        cam = self.calibration.event
        if (cam.width, cam.height) != (cfg.sensor.width, cfg.sensor.height):
            raise EvlcError(
                f"sensor resolution {cfg.sensor.width}x{cfg.sensor.height} differs from the event camera "
                f"{cam.width}x{cam.height}"
            )
        self.t_end_us = int(round(cfg.duration_s * 1e6))
        self._pose_cache: dict[float, np.ndarray] = {}
        self._floor_cache: tuple[np.ndarray, float] | None = None
        self.scene = build_scene(cfg.scenario, cfg.scene, cfg.static, cfg.lux, cfg.protocol.num_bits)
        self.trajectory = self._make_trajectory(rng_traj)
        if not self.scene.leds:
            raise EvlcError(f"scene {getattr(self.scene, 'name', '')} has no LED sites (led_m<mcu>_c<ch>)")
        # The LED sites, once (the scene builds these arrays on every access).
        self._led_pos, self._led_nrm = self.scene.positions, self.scene.normals
        self._led_pos.flags.writeable = self._led_nrm.flags.writeable = False
        self._occ_cache: dict[int, tuple] = {}
        n_mcu = max(l.mcu for l in self.scene.leds) + 1
        tc = cfg.transmitters
        phase = rng_tx.uniform(0.0, tc.phase_spread_us, n_mcu)
        drift = rng_tx.normal(0.0, tc.drift_ppm_sigma, n_mcu)
        jitter_key = derive_key(rng_tx)
        self.transmitters = [
            Transmitter(l.led_id, l.mcu, float(phase[l.mcu]), float(drift[l.mcu]), tc.jitter_us, jitter_key)
            for l in self.scene.leds
        ]
        self.led_ids = np.array([l.led_id for l in self.scene.leds], dtype=np.int32)
        self._bank = TransmitterBank(self.transmitters, cfg.protocol)
        self._rng_pose = rng_pose
        self.sensor = SensorModel(cfg.sensor, rng_sensor)
        self.readout = Readout(cfg.readout, derive_key(rng_readout))
        self.noise = NoiseModel(cfg.noise, cfg.sensor.width, cfg.sensor.height, cfg.sensor.theta_on_log,
                                cfg.sensor.theta_off_log, cfg.footprint_update_us, rng_noise)
        self.t_us = 0
        self._led_level = np.array([tx.level_at(cfg.protocol, -1e-6) for tx in self.transmitters], np.uint8)
        self._fp_cache: tuple | None = None
        self._ann_cache: list | None = None
        self.rendered = not isinstance(self.scene, StaticWallScene)
        self.sampler: SceneSampler | None = None
        self.frame_cam: FrameWorker | None = None
        if self.rendered:
            from ..scene.mujoco import RenderThread

            self._event_renderer = RenderThread(self.scene, cam, "event_cam")
            self.sampler = SceneSampler(self._event_renderer, cfg.lux, self.camera_pose, self._event_twist,
                                        cfg.scene_events, cfg.footprint_update_us, self.trajectory.is_static,
                                        images=False, cam_poses=self.camera_poses)
            self._scene_lux = self.sampler.lux if self.sampler.static else self.sampler.view0
            self.sampler.quiet = self.sensor.quiet_pixels
        else:
            self._scene_lux = self.scene.scene_lux(self.camera_pose(0.0), cam.width, cam.height)
        self._noise_t = 0
        self._noise_lux = self._scene_lux
        self._noise_map_t = 0
        if self.sampler is not None and not self.sampler.static:
            self._noise_lux = self.sampler.keyframe_lux  # (an array that is never changed in place)
        self._pending: list[tuple[np.ndarray, np.ndarray]] = []
        self._pair_index = -1
        self._imager = FootprintImager(cam.width, cam.height, cfg.optics)
        self._pair_geometry: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        self._pair_floor = 1e-3
        trig_t, trig_k = self.trigger_edges()
        self.on_triggers_us = trig_t[trig_k == 1]
        self.frame_times_us = self.on_triggers_us[:: cfg.frame_every_n_triggers]
        if self.rendered and cfg.frame_camera.enabled:
            rt = RenderThread(self.scene, self.calibration.frame, "frame_cam")
            cam = FrameCamera(rt.renderer, cfg.lux, self.frame_camera_pose, self._frame_twist, cfg.frame_camera,
                              seeds[6], self.trajectory.is_static)
            self.frame_cam = FrameWorker(rt, cam, self.frame_times_us)
        self._next_trigger = 0
        self._next_frame = 0
        self._ann: tuple[list, list, list] = ([], [], [])
        self.timing = {"led_geometry_s": 0.0, "sensor_s": 0.0, "frames_s": 0.0}

    def _make_trajectory(self, rng: np.random.Generator):
        cfg = self.cfg
        cam = self.calibration.event
        if cfg.scenario == "static":
            return StaticTrajectory(tripod_pose(self.scene, cfg.static) @ invert(cam.body_from_cam))
        if cfg.trajectory.kind != cfg.scenario:
            raise EvlcError(f"trajectory.kind {cfg.trajectory.kind!r} differs from scenario {cfg.scenario!r}; "
                            "set both (the scenario presets do)")
        return make_trajectory(cfg.trajectory, cfg.duration_s, rng, cam.body_from_cam)

    # -- geometry -----------------------------------------------------------------------------------------
    def camera_pose(self, t_us: float) -> np.ndarray:
        """(4, 4) world-from-event-camera pose at ``t_us`` (read-only; the last few are kept)."""
        key = float(t_us)
        T = self._pose_cache.get(key)
        if T is None:
            self._cache_poses(np.array([key], dtype=np.float64))
            T = self._pose_cache[key]
        return T

    def _cache_poses(self, t_us: np.ndarray) -> None:
        """Evaluate the poses at (N,) times at once into the cache of :meth:`camera_pose` (the last 64 kept)."""
        for key, T in zip(np.asarray(t_us, np.float64).tolist(), self.camera_poses(t_us)):
            T.flags.writeable = False
            if len(self._pose_cache) >= 64:
                self._pose_cache.pop(next(iter(self._pose_cache)))
            self._pose_cache[key] = T

    def camera_poses(self, t_us: np.ndarray) -> np.ndarray:
        """(N, 4, 4) world-from-event-camera poses at (N,) times (one trajectory evaluation)."""
        return self.trajectory.pose(np.asarray(t_us, np.float64)) @ self.calibration.event.body_from_cam

    def frame_camera_pose(self, t_us: float) -> np.ndarray:
        """(4, 4) world-from-frame-camera pose at ``t_us``."""
        return self.trajectory.pose(np.array([t_us], dtype=np.float64))[0] @ self.calibration.frame.body_from_cam

    def _twist(self, t_us: float, body_from_cam: np.ndarray) -> np.ndarray:
        Tb = self.trajectory.pose(np.array([t_us], dtype=np.float64))[0]
        return camera_twist(Tb @ body_from_cam, body_twist(self.trajectory, t_us), Tb)

    def _event_twist(self, t_us: float) -> np.ndarray:
        return self._twist(t_us, self.calibration.event.body_from_cam)

    def _frame_twist(self, t_us: float) -> np.ndarray:
        return self._twist(t_us, self.calibration.frame.body_from_cam)

    def _occluded(self, T: np.ndarray, t_us: float) -> np.ndarray:
        if self.sampler is None:
            return self.scene.occluded(self._led_pos, T)
        T_k, depth = self.sampler.depth_view(t_us)
        # The test is against the nearest keyframe's render alone: one per keyframe, however many sample
        # intervals ask (a keyframe's arrays are never rewritten).
        hit = self._occ_cache.get(id(depth))
        if hit is None or hit[0] is not depth or hit[1] is not T_k:
            if len(self._occ_cache) >= 4:
                self._occ_cache.pop(next(iter(self._occ_cache)))
            occ = self._event_renderer.occluded(self._led_pos, T_k, depth)
            occ.flags.writeable = False
            hit = (depth, T_k, occ)
            self._occ_cache[id(depth)] = hit
        return hit[2]

    def _footprints(self, t_us: float, scene_lux: np.ndarray | None = None, cutoff_log: float | None = None):
        """LED pixels and their added illuminance at ``t_us``, the scene illuminance used, the LED images.

        ``scene_lux`` defaults to the current scene sample (the analytic wall's image for that backend).
        """
        cam = self.calibration.event
        T = self.camera_pose(t_us)
        if scene_lux is None:
            scene_lux = self._scene_lux
        imgs = image_leds(self._led_pos, self._led_nrm, T, cam, self.cfg.optics, self._occluded(T, t_us))
        if self.sampler is not None and not self.sampler.static:
            e_floor = self._pair_floor  # the sample arrays are reused buffers: the floor of the interval
        else:
            # The same scene array is seen by several calls (an interval start, annotations): its floor once.
            if self._floor_cache is None or self._floor_cache[0] is not scene_lux:
                self._floor_cache = (scene_lux, scene_floor_lux(scene_lux))
            e_floor = self._floor_cache[1]
        fps = self._imager.footprints(imgs.uv, imgs.total_lux, scene_lux, cutoff_log, e_floor)
        return fps, scene_lux, imgs

    def _led_input_geometry(self, t_us: float, scene_lux: np.ndarray):
        if self.trajectory.is_static and self._fp_cache is not None:
            return self._fp_cache
        (pix_all, led_all, w_all), _, _ = self._footprints(t_us, scene_lux)
        order = np.lexsort((led_all, pix_all))
        pix_all, led_all, w_all = pix_all[order], led_all[order], w_all[order]
        upix, start = np.unique(pix_all, return_index=True)
        cptr = np.append(start, len(pix_all)).astype(np.int64)
        out = (upix.astype(np.int64), cptr, led_all, w_all)
        if self.trajectory.is_static:
            self._fp_cache = out
        return out

    # -- synthesis ----------------------------------------------------------------------------------------
    def step(self, t1_us: int | None = None) -> WindowOutput:
        """Synthesise ``[t, t1_us)`` (default: one ``window_us``) and advance.

        ``t1_us`` is rounded down to the footprint-update grid and clipped to the sequence end.
        """
        cfg = self.cfg
        if t1_us is None:
            t1_us = self.t_us + cfg.window_us
        g = cfg.footprint_update_us
        t1_us = min(max((int(t1_us) // g) * g, self.t_us), self.t_end_us)
        evs, srcs, frames = [], [], []
        t0 = self.t_us
        while self.t_us < t1_us:
            a = self.t_us
            lux_a = self._scene_lux
            pair_geometry = None
            in_pair = self.sampler is not None and not self.sampler.static
            if in_pair:
                b, lux_b = self.sampler.advance()
                if self.sampler.pair_index != self._pair_index:
                    self._begin_pair()
                pair_geometry = self._pair_geometry[self.sampler._j - 1]
                lux_a = lux_b = None  # the sensor takes the scene from the open pair
            elif self.trajectory.is_static:  # a still camera: one interval per window
                b, lux_b = t1_us, lux_a
            else:  # the analytic wall seen by a moving camera: a constant scene, footprints every grid step
                b, lux_b = min(a + g, t1_us), lux_a
            w0 = time.perf_counter()
            if pair_geometry is None:
                pair_geometry = self._led_input_geometry(a, lux_a)
            pix, cptr, cled, cw = pair_geometry
            w1 = time.perf_counter()
            eptr, et, elev = self._bank.edges(a, b)
            level0 = self._led_level.copy()
            has = eptr[1:] > eptr[:-1]
            self._led_level[has] = elev[eptr[1:][has] - 1]
            inp = LedInput(pix, cptr, cled, cw, eptr, et, elev, level0, self.led_ids)
            ev, src = self.sensor.process(inp, lux_a, a, b, None if lux_b is lux_a else lux_b)
            w2 = time.perf_counter()
            self.timing["led_geometry_s"] += w1 - w0
            self.timing["sensor_s"] += w2 - w1
            self._pending.append((ev, src))
            if not in_pair:  # (the pair's annotations were made with its geometry)
                self._annotate(a, b, lux_a)
            frames += self._frames(a, b)
            self.timing["frames_s"] += time.perf_counter() - w2
            self.t_us = b
            if not in_pair:
                self._scene_lux = lux_b
            if b % g == 0 or b >= self.t_end_us:
                ev, src = self._flush_grid(b)
                evs.append(ev)
                srcs.append(src)
        if self.t_us >= self.t_end_us:
            # Events stamped at or after the end are not part of the sequence.
            self.sensor.flush()
            self.readout.flush()
        ev, src = _joined(evs, srcs)
        return WindowOutput(t0, t1_us, ev, src, frames)

    def _begin_pair(self) -> None:
        """A keyframe interval starts: LED geometry and boxes for all its sample intervals, then the scene pass.

        The LED footprints of every sample interval are computed now (from the samples' images), so that
        the pixels any LED lights in the interval are known before the sensor's pixel-major scene pass
        over the others (:meth:`evlc_sim.sim.sensor.SensorModel.begin_scene_pair`); the annotation boxes of the
        interval's triggers are made from the same images.
        """
        sp = self.sampler
        assert sp is not None and sp.pair is not None
        pair = sp.pair
        w0 = time.perf_counter()
        # The darkest scene over the interval bounds the reach of every LED's rays in it.
        floor = float(pair.lux.min()) if pair.lux.size else np.inf
        self._pair_floor = max(min(float(sp.view0.min()), floor), 1e-3)
        self._pair_geometry = []
        t = pair.t_us
        self._cache_poses(t[:-1].astype(np.float64))  # one trajectory evaluation for the interval's poses
        for j, (tj, view) in enumerate(sp.pair_views()):
            self._pair_geometry.append(self._led_input_geometry(tj, view))
            self._annotate(int(t[j]), int(t[j + 1]), view)
        led_pix = (np.unique(np.concatenate([g[0] for g in self._pair_geometry]))
                   if self._pair_geometry else np.zeros(0, np.int64))
        w1 = time.perf_counter()
        self.sensor.begin_scene_pair(pair.t_us, pair.pix, pair.lux, led_pix, sp.view0, pair.use, pair.pat)
        self.timing["led_geometry_s"] += w1 - w0
        self.timing["sensor_s"] += time.perf_counter() - w1
        self._pair_index = sp.pair_index

    def _flush_grid(self, b: int) -> tuple[np.ndarray, np.ndarray]:
        """Pixel events since the last grid point, merged with that grid step's noise, through the readout."""
        parts = self._pending
        self._pending = []
        ev, src = _joined([p[0] for p in parts], [p[1] for p in parts])
        # Background activity and hot pixels join the pixels' stream before the readout.
        ev, src = merge_time_sorted(ev, src, *self.noise.process(self._noise_lux, self._noise_t, b))
        # Noise rates follow the illuminance of a recent rendered keyframe (the rates change slowly with
        # lux): the latest one at most every NOISE_MAP_US, so the noise model's per-map tile bounds are
        # reused in between.
        lux = self._scene_lux
        if self.sampler is not None and not self.sampler.static:
            lux = self._noise_lux
            if b >= self._noise_map_t + NOISE_MAP_US:
                lux, self._noise_map_t = self.sampler.keyframe_lux, b
        self._noise_t, self._noise_lux = b, lux
        return self.readout.process(ev, src, b)

    def _annotate(self, a: int, b: int, scene_lux: np.ndarray) -> None:
        """Boxes of the visible LEDs at the ON triggers in ``[a, b)``."""
        on = self.on_triggers_us
        cam = self.calibration.event
        ids, frames, boxes = self._ann
        while self._next_trigger < len(on) and on[self._next_trigger] < b:
            k = self._next_trigger
            self._next_trigger += 1
            if on[k] < a:
                continue
            if self._ann_cache is None or not self.trajectory.is_static:
                (pix, led, _), _, imgs = self._footprints(float(on[k]), scene_lux, self.cfg.optics.box_cutoff_log)
                found = []
                cuts = np.searchsorted(led, np.arange(len(self.transmitters) + 1))
                for j in range(len(self.transmitters)):
                    box = footprint_box(pix[cuts[j]:cuts[j + 1]], cam.width)
                    if box is not None and imgs.visible[j]:
                        found.append((self.transmitters[j].led_id, box))
                self._ann_cache = found
            for led_id, box in self._ann_cache:
                ids.append(led_id)
                frames.append(k)
                boxes.append(box)

    def _frames(self, a: int, b: int) -> list:
        out = []
        ft = self.frame_times_us
        while self._next_frame < len(ft) and ft[self._next_frame] < b:
            k = self._next_frame
            self._next_frame += 1
            if self.frame_cam is not None and ft[k] >= a:
                out.append((k, int(ft[k]), self.frame_cam.frame(k)))
        return out

    def close(self) -> None:
        """Stop the frame camera's and the renderer's worker threads (frames made ahead are dropped)."""
        if self.frame_cam is not None:
            self.frame_cam.close()
        if self.rendered:
            self._event_renderer.close()

    def __enter__(self) -> "SequenceGenerator":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def done(self) -> bool:
        return self.t_us >= self.t_end_us

    # -- ground truth -------------------------------------------------------------------------------------
    def trigger_edges(self) -> tuple[np.ndarray, np.ndarray]:
        """Trigger edges over the sequence: ON at ``offset + k / rate``, OFF half a period later."""
        period = 1e6 / self.cfg.trigger_rate_hz
        n = int(np.floor((self.t_end_us - self.cfg.trigger_offset_us) / period)) + 1
        on = np.round(self.cfg.trigger_offset_us + np.arange(n) * period).astype(np.int64)
        off = np.round(on + period / 2).astype(np.int64)
        t = np.stack([on, off], axis=1).ravel()
        kind = np.tile(np.array([1, 0], np.uint8), n)
        keep = t < self.t_end_us
        return t[keep], kind[keep]

    def gt_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Motion-capture poses at ``pose_rate_hz`` with position noise: (P,) t_us, (P, 4, 4)."""
        t = np.arange(0, self.t_end_us, 1e6 / self.cfg.pose_rate_hz).round().astype(np.int64)
        T = self.trajectory.pose(t.astype(np.float64)).copy()
        T[:, :3, 3] += self._rng_pose.normal(0.0, self.cfg.pose_noise_m, (len(t), 3))
        return t, T

    def annotations(self) -> Annotations:
        """The boxes collected so far: one per visible LED per ON trigger passed by :meth:`step`."""
        ids, frames, boxes = self._ann
        if not ids:
            return Annotations.empty()
        return Annotations(np.asarray(ids, np.int64), np.asarray(frames, np.int64), np.asarray(boxes))

    def scene_ground_truth(self) -> dict[str, Any]:
        """The content of ``gt/scene.json``: scene, board poses and sampling statistics."""
        out: dict[str, Any] = {"scene": getattr(self.scene, "name", "analytic_wall"), "boards": {}}
        if self.rendered:
            from ..scene.markers import APRILGRID, ARUCO_A1, board_to_sheet

            for body, spec in (("aruco_board", ARUCO_A1), ("aprilgrid", APRILGRID)):
                if self.scene.has_body(body):
                    T = self.scene.body_pose(body)
                    out["boards"][body] = {
                        "dictionary": spec.dictionary, "cols": spec.cols, "rows": spec.rows,
                        "marker_m": spec.marker_m, "gap_m": spec.gap_m,
                        "T_world_board": T.tolist(),
                        "T_world_gridboard": (T @ board_to_sheet(spec)).tolist(),
                    }
            out["sampling"] = dict(self.sampler.stats) if self.sampler is not None else {}
            if self.frame_cam is not None:
                out["sampling"]["frame_render_s"] = self.frame_cam.render_s
        out["timing"] = dict(self.timing)
        return out


def _joined(evs: list, srcs: list) -> tuple[np.ndarray, np.ndarray]:
    """The events and sources of consecutive parts as one pair of arrays (a single part is not copied)."""
    if len(evs) == 1:
        return evs[0], srcs[0]
    if not evs:
        return np.zeros(0, EVENT_DTYPE), np.zeros(0, np.int32)
    return np.concatenate(evs), np.concatenate(srcs)


class _InOrderWorker:
    """Calls ``fn`` on every item :meth:`put`, in order, in one worker thread (a bounded queue between).

    Used as a context manager: leaving it waits for the items put so far; an exception of ``fn`` is raised
    in the caller (at the next :meth:`put` or on leaving), and after one no further item is processed.
    """

    def __init__(self, fn, maxsize: int = 4) -> None:
        import queue
        import threading

        self._fn = fn
        self._q: queue.Queue = queue.Queue(maxsize)
        self._error: Exception | None = None  # raised once in the caller
        self._failed = False  # stays set: no item is processed after an error
        self._thread = threading.Thread(target=self._run, name="evlc-writer", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            item = self._q.get()
            if item is _STOP:
                return
            if not self._failed:
                try:
                    self._fn(item)
                except Exception as exc:  # noqa: BLE001 (raised in the caller)
                    self._error = exc
                    self._failed = True

    def _raise(self) -> None:
        if self._error is not None:
            err, self._error = self._error, None
            raise err

    def put(self, item) -> None:
        self._raise()
        self._q.put(item)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self._q.put(_STOP)
        self._thread.join()
        if exc_type is None:
            self._raise()


_STOP = object()


def write_sequence(cfg: SequenceConfig, out: str | Path, *, overwrite: bool = False,
                   progress: bool = False, raw: bool = False) -> dict[str, Any]:
    """Generate ``cfg`` into the folder ``out`` (built under a temporary name, renamed when complete).

    With ``raw``, the events and triggers are also written as Prophesee EVT 3.0 (``prophesee0/events.raw``).

    Returns:
        Summary statistics (also stored in ``sequence.yaml``).
    """
    with SequenceGenerator(cfg) as gen:
        return _write(gen, cfg, Path(out), overwrite, progress, raw)


def _write(gen: SequenceGenerator, cfg: SequenceConfig, out: Path, overwrite: bool, progress: bool,
           raw: bool) -> dict[str, Any]:
    cam = gen.calibration.event
    wall0 = time.perf_counter()
    stats = {"events": 0, "events_on": 0, "events_by_source": {}}
    with atomic_dir(out, overwrite=overwrite) as tmp:
        for sub in ("prophesee0", "basler0", "references", "gt"):
            (tmp / sub).mkdir()
        src_path = tmp / layout.GT_EVENT_SOURCE
        with EventsWriter(tmp / layout.EVENTS, cam.width, cam.height, writer=f"evlc-sim {__version__}",
                          allow_unsorted=cfg.readout.misstamps) as w, \
                h5py.File(src_path, "w") as fs:
            src_ds = fs.create_dataset("source", shape=(0,), maxshape=(None,), dtype=np.int32,
                                       chunks=(1 << 16,), compression="gzip", shuffle=True)
            fs.attrs["meaning"] = "per event of /raw_events: LED id (>= 0), -1 scene edge, -2 noise, -3 hot pixel"
            bar = Progress(gen.t_end_us, enabled=progress)
            video = None
            if gen.frame_cam is not None:
                video = FrameVideoWriter(tmp / layout.FRAMES_MP4, gen.calibration.frame.width,
                                         gen.calibration.frame.height,
                                         cfg.trigger_rate_hz / cfg.frame_every_n_triggers,
                                         cfg.frame_camera.video_quality)

            def store(win: WindowOutput) -> None:
                for _, _, img in win.frames:
                    video.write(img)
                w.append(win.events)
                n0 = src_ds.shape[0]
                src_ds.resize((n0 + len(win.source),))
                src_ds[n0:] = win.source
                stats["events_on"] += int(np.sum(win.events["p"]))
                ids, counts = np.unique(win.source, return_counts=True)
                for i, c in zip(ids.tolist(), counts.tolist()):
                    stats["events_by_source"][i] = stats["events_by_source"].get(i, 0) + c

            # The windows are stored (compressed HDF5, video) in a writer thread, in order, while the next
            # ones are synthesised: the files are the same as when stored here.
            with _InOrderWorker(store) as writer:
                while not gen.done:
                    win = gen.step()
                    writer.put(win)
                    stats["events"] += len(win.events)
                    bar.update(win.t1_us, stats["events"])
            bar.close()
            if video is not None:
                video.close()
            trig_t, trig_k = gen.trigger_edges()
            w.append_triggers(trig_t, trig_k)
            w.close(gen.t_end_us)
        on = trig_t[trig_k == 1]
        frames = on[:: cfg.frame_every_n_triggers]
        atomic_write_text(tmp / layout.FRAME_TIMES, "".join(f"{int(t)}\n" for t in frames))
        ann = gen.annotations()
        write_cvat(tmp / layout.ANNOTATION, ann, n_frames=len(on), width=cam.width, height=cam.height,
                   name=out.name)
        t_pose, T_pose = gen.gt_poses()
        write_poses(tmp / layout.GT_POSE, t_pose, T_pose, gen.calibration)
        write_led_map(tmp / layout.LEDS, {l.led_id: np.asarray(l.position) for l in gen.scene.leds})
        write_yaml(tmp / layout.CALIBRATION, gen.calibration.to_dict())
        _write_transmitter_gt(tmp, gen)
        atomic_write_text(tmp / layout.GT_READOUT, json.dumps(gen.readout.stats.to_dict(), indent=1) + "\n")
        atomic_write_text(tmp / layout.GT_NOISE, json.dumps(gen.noise.ground_truth(), indent=1) + "\n")
        scene_gt = gen.scene_ground_truth()
        atomic_write_text(tmp / layout.GT_SCENE, json.dumps(scene_gt, indent=1) + "\n")
        if "aruco_board" in scene_gt["boards"]:
            b = scene_gt["boards"]["aruco_board"]
            atomic_write_text(tmp / layout.ARUCO_BOARD, json.dumps(
                {"T_world_board": b["T_world_gridboard"], "frame": "OpenCV GridBoard object-point frame",
                 "dictionary": b["dictionary"], "grid": [b["cols"], b["rows"]], "marker_m": b["marker_m"],
                 "gap_m": b["gap_m"]}, indent=1) + "\n")
        wall = time.perf_counter() - wall0
        summary = {
            "duration_s": cfg.duration_s,
            "events": stats["events"],
            "events_on": stats["events_on"],
            "event_rate_mev_s": stats["events"] / cfg.duration_s / 1e6,
            "events_by_source": {str(k): v for k, v in sorted(stats["events_by_source"].items())},
            "triggers_on": int(len(on)),
            "frames": int(len(frames)),
            "annotation_boxes": len(ann),
            "sensor_model": cfg.sensor.summary(),
            "readout": {k: v for k, v in gen.readout.stats.to_dict().items()
                        if k not in ("drop_spans_us", "misstamp_spans_us")},
            "noise": {k: v for k, v in gen.noise.ground_truth().items()
                      if k in ("background_events_on", "background_events_off", "hot_pixel_events")},
            "scene": scene_gt["scene"],
            "scene_sampling": scene_gt.get("sampling", {}),
            "timing_s": {k: round(v, 3) for k, v in scene_gt["timing"].items()},
            "wall_time_s": round(wall, 3),
        }
        if raw:
            from ..io.convert import hdf5_to_raw

            hdf5_to_raw(tmp / layout.EVENTS, tmp / layout.EVENTS_RAW, cam.width, cam.height)
        write_yaml(tmp / layout.SEQUENCE, {
            "format": "evlc-sim sequence", "format_version": layout.FORMAT_VERSION,
            "evlc_sim_version": __version__, "seed": cfg.seed, "config": to_dict(cfg), "summary": summary,
        })
    return summary


def _write_transmitter_gt(tmp: Path, gen: SequenceGenerator) -> None:
    """``gt/transmitters.json`` (timing of every LED) and ``gt/symbols.hdf5`` (symbol timeline per LED)."""
    cfg = gen.cfg
    tx_info = [
        {"led_id": tx.led_id, "mcu": tx.mcu, "phase_us": tx.phase_us, "drift_ppm": tx.drift_ppm,
         "jitter_us": tx.jitter_us}
        for tx in gen.transmitters
    ]
    atomic_write_text(tmp / layout.GT_TRANSMITTERS, json.dumps(
        {"base_period_us": cfg.protocol.base_period_us, "num_bits": cfg.protocol.num_bits,
         "transmitters": tx_info}, indent=1) + "\n")
    with h5py.File(tmp / layout.GT_SYMBOLS, "w") as f:
        f.attrs["meaning"] = "per LED: rising-edge times (us) and symbols (0, 1, 2 = start) sent in the sequence"
        for tx in gen.transmitters:
            t, sym = tx.symbol_timeline(cfg.protocol, 0.0, float(gen.t_end_us))
            g = f.create_group(f"LED-{tx.led_id}")
            g.create_dataset("t_rise_us", data=t, compression="gzip")
            g.create_dataset("symbol", data=sym, compression="gzip")
