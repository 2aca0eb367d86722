"""Sequence synthesis: a config and a seed in, windows of events and the ground truth out.

:class:`SequenceGenerator` runs window by window (``step``), so a live environment can drive it; the whole
sequence is a pure function of the resolved config and its seed, whatever the window length. Its parts:
the recorder (:class:`~evlc_sim.synth.rig.CameraRig`), the scene schedule
(:class:`~evlc_sim.synth.schedule.SceneSchedule`), the LEDs' waveforms and geometry
(:mod:`evlc_sim.synth.leds`), the annotation boxes (:mod:`evlc_sim.synth.annotations`), the sensor
(:mod:`evlc_sim.sim.sensor`) and the grid flush of noise and readout (:mod:`evlc_sim.synth.flush`).
:func:`evlc_sim.io.writer.write_sequence` writes its output in the E-VLC layout.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..calibration import Calibration, default_calibration
from ..errors import EvlcError
from ..geometry import invert
from ..io.cvat import Annotations
from ..kernels.rng import derive_key
from ..scene.frame_camera import FrameCamera, FrameWorker
from ..scene.sampling import SceneSampler
from ..scene.scenario import build_scene
from ..scene.trajectory import LedSites, ShiftedTrajectory, StaticTrajectory, Trajectory, make_trajectory
from ..sim.noise import NoiseModel
from ..sim.protocol import make_transmitters
from ..sim.readout import Readout
from ..sim.sensor import LedInput, ScenePairPass, SensorModel
from .annotations import TriggerAnnotator
from .budget import MotionCapture, draw_errors
from .config import SequenceConfig
from .flush import GridFlush, joined
from .leds import BlobRule, KeyframeOcclusion, LedDriver, LedGeometry, LedPixels, led_decode_rate
from .rig import CameraRig
from .schedule import SceneSchedule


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


def trigger_edges(rate_hz: float, offset_us: int, t_end_us: int) -> tuple[np.ndarray, np.ndarray]:
    """Trigger edges before ``t_end_us``: ON at ``offset + k / rate``, OFF half a period later.

    Returns:
        ``(t_us, kind)``: (K,) int64 edge times and (K,) uint8 kinds (1 = ON, 0 = OFF), in time order.
    """
    period = 1e6 / rate_hz
    n = int(np.floor((t_end_us - offset_us) / period)) + 1
    on = np.round(offset_us + np.arange(n) * period).astype(np.int64)
    off = np.round(on + period / 2).astype(np.int64)
    t = np.stack([on, off], axis=1).ravel()
    kind = np.tile(np.array([1, 0], np.uint8), n)
    keep = t < t_end_us
    return t[keep], kind[keep]


class SequenceGenerator:
    """Window-by-window synthesis of one sequence.

    Per scene-sample interval (one interval per window for a still camera) the LED footprints are
    re-projected at the interval start (occlusion by the depth test against the nearest rendered keyframe),
    the sensor gets the LED edges and the scene, and on every ``footprint_update_us`` grid point the
    background noise of the elapsed grid step joins the stream before the readout. A moving rendered
    camera goes one keyframe interval at a time: when one starts, the footprints and annotation boxes of
    all its sample intervals are made from its samples and the sensor computes the scene pixels no LED
    lights in one pass (:meth:`evlc_sim.sim.sensor.SensorModel.begin_scene_pair`); its events are released
    window by window. Annotations (per ON trigger) and frames (per third ON trigger, made ahead in a worker
    thread) are made as the synthesis passes their times. Use it as a context manager (or call
    :meth:`close`) to stop the renderer's and the frame camera's threads.

    Args:
        cfg: the resolved config.
        trajectory: the recorder's motion (world-from-body poses and twists); default: made from
            ``cfg`` (the tripod of the static scenario, else ``cfg.trajectory``). A given trajectory is
            used from t = 0 on, for every pose the sequence needs (for example a moving camera in front of
            the analytic wall, or one extended as a live environment's actions arrive).
        start_s: begin the recorder's motion this long into it (s): the sequence is the stretch
            ``[start_s, start_s + duration_s)`` of the trajectory ``cfg`` makes for a sequence of
            ``path_duration_s``, with the camera's pose and speed at t = 0 those of that trajectory at
            ``start_s`` (:class:`~evlc_sim.scene.trajectory.ShiftedTrajectory`); the LEDs, the sensor and
            the noise start afresh at t = 0 (they are stationary, so a rate is unchanged). Not with
            ``trajectory``.
        path_duration_s: the length of the sequence whose trajectory is shifted (default ``start_s +
            duration_s``; a config's full length gives the very path of its whole sequence).
    """

    def __init__(self, cfg: SequenceConfig, trajectory: Trajectory | None = None, start_s: float = 0.0,
                 path_duration_s: float | None = None) -> None:
        self.cfg = cfg
        if start_s < 0 or (start_s > 0 and trajectory is not None):
            raise EvlcError(f"start_s must be >= 0 and needs the config's own trajectory, got {start_s}")
        if path_duration_s is not None and path_duration_s < start_s + cfg.duration_s - 1e-9:
            raise EvlcError(f"path_duration_s ({path_duration_s}) must cover start_s + duration_s "
                            f"({start_s} + {cfg.duration_s})")
        # Children are indexed, so adding one keeps the draws of the earlier ones.
        seeds = np.random.SeedSequence(cfg.seed).spawn(8)
        rng_sensor, rng_tx, rng_pose, rng_readout, rng_noise, rng_traj = (
            np.random.default_rng(s) for s in seeds[:6])
        #: The true cameras (rendering, projection); ``errors.calibration`` is what ``calibration.yaml`` says.
        #: The event camera has the sensor's resolution (a smaller one is a binned readout, same field of view).
        self.calibration: Calibration = default_calibration(cfg.calibration, (cfg.sensor.width, cfg.sensor.height))
        cam = self.calibration.event
        self.scene = build_scene(cfg.scenario, cfg.scene, cfg.static, cfg.lux, cfg.protocol.num_bits)
        if trajectory is None:
            trajectory = self._make_trajectory(rng_traj, start_s, path_duration_s)
        self.rig = CameraRig(trajectory, self.calibration)
        if not self.scene.leds:
            raise EvlcError(f"scene {self.scene.name} has no LED sites (led_m<mcu>_c<ch>)")
        self.leds = LedDriver(make_transmitters(self.scene.leds, cfg.transmitters, rng_tx), cfg.protocol)
        rng_errors = np.random.default_rng(seeds[7])
        #: What the files report against the world (calibration, LED map, motion-capture clock).
        errors = draw_errors(cfg.errors, self.calibration, len(self.scene.leds), rng_errors)
        self.mocap = MotionCapture(errors, cfg.pose_rate_hz, cfg.pose_noise_m, rng_pose, rng_errors)
        self.sensor = SensorModel(cfg.sensor, rng_sensor)
        noise = NoiseModel(cfg.noise, cfg.sensor.width, cfg.sensor.height, cfg.sensor.theta_on_log,
                           cfg.sensor.theta_off_log, cfg.footprint_update_us, rng_noise)
        frame_thread = None
        if self.scene.rendered and cfg.frame_camera.enabled:
            from ..scene.mujoco import RenderThread

            # Made first: its renderer starts up in its thread while the event camera's does in another.
            frame_thread = RenderThread(self.scene, self.calibration.frame, "frame_cam",
                                        render_scale=cfg.frame_camera.render_scale)
        self.schedule = SceneSchedule(self.scene, self.rig, cam, cfg.lux, cfg.scene_events,
                                      cfg.footprint_update_us, self.sensor.quiet_pixels)
        sched = self.schedule
        self.grid = GridFlush(noise, Readout(cfg.readout, derive_key(rng_readout)), sched.scene_lux,
                              sched.keyframe_lux if sched.moving else None)
        occluded = (self.scene.occluded if self.sampler is None else
                    KeyframeOcclusion(sched.renderer, self.sampler.depth_view, self.scene.positions))
        self.geometry = LedGeometry(self.scene, self.rig, cam, cfg.optics, occluded)
        # The open keyframe interval: the LED pixels of each of its sample intervals and the sensor's pass.
        self._pair: tuple[list[LedPixels], ScenePairPass] | None = None
        trig_t, trig_k = trigger_edges(cfg.trigger_rate_hz, cfg.trigger_offset_us, self.t_end_us)
        rule = BlobRule.of_sensor(cfg.sensor, cfg.optics.box_min_firing_px, cfg.protocol.base_period_us)
        self.annotator = TriggerAnnotator(self.geometry, trig_t[trig_k == 1], self.rig.is_static, rule)
        self.frame_cam: FrameWorker | None = None
        if frame_thread is not None:
            fcam = FrameCamera(frame_thread, cfg.lux, self.rig.frame_camera_pose, self.rig.frame_twist,
                               cfg.frame_camera, seeds[6], self.rig.is_static)
            self.frame_cam = FrameWorker(frame_thread, fcam, self.frame_times_us)
        self.t_us = 0
        self.timing = {"led_geometry_s": 0.0, "sensor_s": 0.0, "frames_s": 0.0}

    def _make_trajectory(self, rng: np.random.Generator, start_s: float = 0.0,
                         path_duration_s: float | None = None) -> Trajectory:
        cfg = self.cfg
        cam = self.calibration.event
        if cfg.scenario == "static":
            return StaticTrajectory(self.scene.tripod_pose(cfg.static) @ invert(cam.body_from_cam))
        if cfg.trajectory.kind != cfg.scenario:
            raise EvlcError(f"trajectory.kind {cfg.trajectory.kind!r} differs from scenario {cfg.scenario!r}; "
                            "set both (the scenario presets do)")
        sites = LedSites.of_camera(self.scene.positions, self.scene.normals, cam.width, cam.height, cam.fx, cam.fy,
                                   getattr(self.scene, "line_of_sight", None),
                                   led_decode_rate(cfg, self.scene.positions, self.scene.normals, cam))
        if start_s == 0 and path_duration_s is None:
            return make_trajectory(cfg.trajectory, cfg.duration_s, rng, cam.body_from_cam, sites)
        span = cfg.duration_s + start_s if path_duration_s is None else path_duration_s
        base = make_trajectory(cfg.trajectory, span, rng, cam.body_from_cam, sites)
        return ShiftedTrajectory(base, int(round(start_s * 1e6)))

    # -- parts, by their public names ---------------------------------------------------------------------
    @property
    def t_end_us(self) -> int:
        """End of the sequence (us): ``duration_s`` rounded to the microsecond."""
        return int(round(self.cfg.duration_s * 1e6))

    @property
    def errors(self):
        """The sequence's error draws (:class:`evlc_sim.synth.budget.ErrorDraws`): what its files report."""
        return self.mocap.draws

    @property
    def trajectory(self) -> Trajectory:
        """The recorder's motion (world-from-body)."""
        return self.rig.trajectory

    @property
    def sampler(self) -> SceneSampler | None:
        """The scene sampler of a rendered scene (None for the analytic wall)."""
        return self.schedule.sampler

    @property
    def transmitters(self) -> list:
        """One :class:`evlc_sim.sim.protocol.Transmitter` per LED, in the scene's LED order."""
        return self.leds.transmitters

    @property
    def led_ids(self) -> np.ndarray:
        """(J,) int32 the LEDs' IDs, in the scene's LED order."""
        return self.leds.led_ids

    @property
    def noise(self) -> NoiseModel:
        return self.grid.noise

    @property
    def readout(self) -> Readout:
        return self.grid.readout

    @property
    def on_triggers_us(self) -> np.ndarray:
        """(K,) int64 ON-trigger times of the sequence (annotation frame numbers index it)."""
        return self.annotator.on_triggers_us

    @property
    def frame_times_us(self) -> np.ndarray:
        """(F,) int64 exposure starts of the frame camera: the first of every ``frame_every_n_triggers`` ON
        triggers."""
        return self.on_triggers_us[:: self.cfg.frame_every_n_triggers]

    def camera_pose(self, t_us: float) -> np.ndarray:
        """(4, 4) world-from-event-camera pose at ``t_us`` (read-only)."""
        return self.rig.camera_pose(t_us)

    def camera_poses(self, t_us: np.ndarray) -> np.ndarray:
        """(N, 4, 4) world-from-event-camera poses at (N,) times."""
        return self.rig.camera_poses(t_us)

    def led_footprints(self, t_us: float, cutoff_log: float | None = None):
        """The LED footprints at ``t_us`` over the current scene (see :meth:`LedGeometry.footprints`).

        Returns:
            ``((pix, led, w), scene_lux, imgs)``.
        """
        fps, imgs = self.geometry.footprints(t_us, self.schedule.scene_lux, cutoff_log)
        return fps, self.schedule.scene_lux, imgs

    # -- synthesis ----------------------------------------------------------------------------------------
    def step(self, t1_us: int | None = None) -> WindowOutput:
        """Synthesise ``[t, t1_us)`` (default: one ``window_us``) and advance.

        ``t1_us`` is rounded down to the footprint-update grid and clipped to the sequence end.
        """
        if t1_us is None:
            t1_us = self.t_us + self.cfg.window_us
        g = self.cfg.footprint_update_us
        t1_us = min(max((int(t1_us) // g) * g, self.t_us), self.t_end_us)
        evs, srcs, frames = [], [], []
        t0 = self.t_us
        while self.t_us < t1_us:
            a = self.t_us
            b, j, new_pair = self.schedule.next_interval(a, t1_us)
            if new_pair:
                self._begin_pair()
            self._interval(a, b, j)
            w0 = time.perf_counter()
            frames += self.frame_cam.frames_in(a, b) if self.frame_cam is not None else []
            self.timing["frames_s"] += time.perf_counter() - w0
            self.t_us = b
            if b % g == 0 or b >= self.t_end_us:
                ev, src = self.grid.flush(b)
                evs.append(ev)
                srcs.append(src)
        if self.t_us >= self.t_end_us:
            # Events stamped at or after the end are not part of the sequence.
            self.sensor.flush()
            self.grid.readout.flush()
        ev, src = joined(evs, srcs)
        return WindowOutput(t0, t1_us, ev, src, frames)

    def _interval(self, a: int, b: int, j: int | None) -> None:
        """The pixels' events of ``[a, b)``: LED edges over the scene (sample interval ``j`` of the open pair,
        or the constant scene)."""
        w0 = time.perf_counter()
        scene_lux = None if j is not None else self.schedule.scene_lux  # (None: the open pair's pass)
        pix, cptr, cled, cw = self._pair[0][j] if j is not None else self.geometry.pixels(a, scene_lux)
        w1 = time.perf_counter()
        eptr, et, elev, level0 = self.leds.edges(a, b)
        inp = LedInput(pix, cptr, cled, cw, eptr, et, elev, level0, self.leds.led_ids)
        if j is not None:
            ev, src = self._pair[1].process(inp, a, b)
        else:
            ev, src = self.sensor.process(inp, scene_lux, a, b, None)
        w2 = time.perf_counter()
        self.timing["led_geometry_s"] += w1 - w0
        self.timing["sensor_s"] += w2 - w1
        self.grid.add(ev, src)
        if j is None:  # (a pair's annotations were made with its geometry)
            self.annotator.annotate(a, b, scene_lux)
        self.timing["led_geometry_s"] += time.perf_counter() - w2

    def _begin_pair(self) -> None:
        """A keyframe interval starts: LED geometry and boxes for all its sample intervals, then the scene pass.

        The LED footprints of every sample interval are computed now (from the samples' images), so that
        the pixels any LED lights in the interval are known before the sensor's pixel-major scene pass
        over the others (:meth:`evlc_sim.sim.sensor.SensorModel.begin_scene_pair`); the annotation boxes of
        the interval's triggers are made from the same images.
        """
        sp = self.sampler
        pair = sp.pair
        w0 = time.perf_counter()
        # The darkest scene over the interval bounds the reach of every LED's rays in it.
        floor = float(pair.lux.min()) if pair.lux.size else np.inf
        self.geometry.interval_floor_lux = max(min(float(sp.view0.min()), floor), 1e-3)
        pixels: list[LedPixels] = []
        t = pair.t_us
        self.rig.cache_poses(t[:-1].astype(np.float64))  # one trajectory evaluation for the interval's poses
        for j, (tj, view) in enumerate(sp.pair_views()):
            pixels.append(self.geometry.pixels(tj, view))
            self.annotator.annotate(int(t[j]), int(t[j + 1]), view)
        led_pix = (np.unique(np.concatenate([g[0] for g in pixels]))
                   if pixels else np.zeros(0, np.int64))
        w1 = time.perf_counter()
        self._pair = pixels, self.sensor.begin_scene_pair(pair.t_us, pair.pix, pair.lux, led_pix, sp.view0, pair.use,
                                                        pair.pat)
        self.timing["led_geometry_s"] += w1 - w0
        self.timing["sensor_s"] += time.perf_counter() - w1

    def close(self) -> None:
        """Stop the frame camera's and the renderer's worker threads (frames made ahead are dropped)."""
        if self.frame_cam is not None:
            self.frame_cam.close()
        self.schedule.close()

    def __enter__(self) -> SequenceGenerator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def done(self) -> bool:
        return self.t_us >= self.t_end_us

    # -- ground truth -------------------------------------------------------------------------------------
    def trigger_edges(self) -> tuple[np.ndarray, np.ndarray]:
        """Trigger edges over the sequence (:func:`trigger_edges`)."""
        return trigger_edges(self.cfg.trigger_rate_hz, self.cfg.trigger_offset_us, self.t_end_us)

    def gt_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Motion-capture poses of the body at ``pose_rate_hz`` on the motion capture's clock, with its
        noise (:class:`evlc_sim.synth.budget.MotionCapture`): (P,) t_us, (P, 4, 4)."""
        return self.mocap.poses(self.rig.body_poses, self.t_end_us)

    def reported_led_map(self) -> dict[int, np.ndarray]:
        """The LED map the sequence reports (``references/leds.json``): true positions plus the survey error."""
        return {l.led_id: np.asarray(l.position) + d for l, d in zip(self.scene.leds, self.errors.led_offsets_m)}

    def annotations(self) -> Annotations:
        """The boxes collected so far: one per visible LED per ON trigger passed by :meth:`step`."""
        return self.annotator.annotations()

    def scene_ground_truth(self) -> dict[str, Any]:
        """The content of ``gt/scene.json``: scene, board poses, sampling statistics and (with frames) the frame
        camera's exposure time of every frame (``frame_camera.exposure_us``, in the order of
        ``basler0/timestamps.txt``)."""
        out: dict[str, Any] = {"scene": self.scene.name, "boards": self.scene.boards()}
        if self.scene.rendered:
            out["sampling"] = dict(self.sampler.stats) if self.sampler is not None else {}
            if self.frame_cam is not None:
                out["sampling"]["frame_render_s"] = self.frame_cam.render_s
        if self.frame_cam is not None:
            fc = self.cfg.frame_camera
            out["frame_camera"] = {"f_number": fc.f_number, "auto_exposure": fc.auto_exposure,
                                   "exposure_limit_us": fc.exposure_us, "exposure_us": self.frame_cam.exposures_us()}
        out["timing"] = dict(self.timing)
        return out

