"""Sequence synthesis: a config and a seed in, a sequence folder in the E-VLC layout out.

:class:`SequenceGenerator` runs window by window (``step``), so a live environment can drive it; the whole
sequence is a pure function of the resolved config and its seed, whatever the window length.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..calibration import Calibration, default_calibration
from ..errors import EvlcError
from ..events import EVENT_DTYPE, merge_time_sorted
from ..geometry import invert
from ..io.cvat import Annotations
from ..kernels.rng import derive_key
from ..scene.frame_camera import FrameCamera, FrameWorker
from ..scene.sampling import SceneSampler, camera_twist
from ..scene.scenario import body_twist, build_scene, tripod_pose
from ..scene.trajectory import StaticTrajectory, Trajectory, make_trajectory
from ..scene.wall import StaticWallScene
from ..sim.emission import FootprintImager, footprint_box, image_leds, scene_floor_lux
from ..sim.noise import NoiseModel
from ..sim.protocol import Transmitter, TransmitterBank
from ..sim.readout import Readout
from ..sim.sensor import LedInput, SensorModel, check_sensor_config
from .config import SequenceConfig

#: Longest time (us) between two updates of the scene illuminance that the noise rates follow.
NOISE_MAP_US = 10_000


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
        trajectory: the recorder's motion (world-from-body poses and twists); default: made from
            ``cfg`` (the tripod of the static scenario, else ``cfg.trajectory``). A given trajectory is
            used from t = 0 on, for every pose the sequence needs (for example a moving camera in front of
            the analytic wall, or one extended as a live environment's actions arrive).
    """

    def __init__(self, cfg: SequenceConfig, trajectory: Trajectory | None = None) -> None:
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
        self.trajectory = trajectory if trajectory is not None else self._make_trajectory(rng_traj)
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
