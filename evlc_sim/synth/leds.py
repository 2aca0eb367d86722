"""The LEDs' side of the synthesis: their waveforms window by window, and where they light the sensor.

:class:`LedDriver` gives every LED's edges over an interval with the level each starts from;
:class:`LedGeometry` projects the LEDs from a camera pose (occlusion included) into footprints (the
pixels each LED lights and the illuminance it adds) and annotation boxes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.special import ndtr

from ..calibration import CameraCalibration
from ..scene.base import Scene
from ..sim.emission import (
    FootprintImager,
    LedImages,
    LedOpticsConfig,
    decodable_speed_px_ms,
    footprint_box,
    image_leds,
    led_sigma_px,
    led_total_lux,
    scene_floor_lux,
)
from ..sim.protocol import ProtocolConfig, Transmitter, TransmitterBank, word_duration_us
from .rig import CameraRig

if TYPE_CHECKING:
    from ..sim.sensor_config import SensorConfig
    from .config import SequenceConfig

#: ``(pix, cptr, led, w)``: (P,) int64 lit pixels (sorted), (P+1,) int64 CSR offsets into the
#: (M,) int64 LED indices and (M,) float64 added illuminance (lux) of the LEDs lighting each pixel.
LedPixels = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

#: Occlusion test: ``(T_world_cam, t_us) -> (N,) bool`` per LED.
Occlusion = Callable[[np.ndarray, float], np.ndarray]


def expected_firing_pixels(contrast_log: np.ndarray, theta_log: float, sigma_log: float) -> float:
    """How many of a footprint's pixels an LED edge is expected to make fire: the sum over the pixels of the
    probability that the edge's log-intensity change reaches the pixel's threshold, a normal of mean
    ``theta_log`` and spread ``sigma_log`` (fixed-pattern mismatch and per-crossing noise together; 0: a sharp
    threshold, each pixel at or above it counts 1).

    Args:
        contrast_log: (P,) float64 log-intensity change ``log(1 + E_led / E_scene)`` of each pixel at the edge.
        theta_log: mean ON threshold (log intensity).
        sigma_log: threshold spread (log intensity, 1 sigma).
    """
    c = np.asarray(contrast_log, np.float64)
    if sigma_log <= 0:
        return float(np.count_nonzero(c >= theta_log))
    return float(ndtr((c - theta_log) / sigma_log).sum())


def blink_swing_log(e_led_lux: np.ndarray, e_scene_lux: np.ndarray, tau_us: Callable[[np.ndarray], np.ndarray],
                    on_us: float, off_us: float) -> np.ndarray:
    """Log swing of a first-order photoreceptor that follows a blinking LED in its periodic steady state.

    The pixel sees ``L_off = ln(E_s)`` and ``L_on = ln(E_s + E_l)`` in turn, for ``on_us`` and ``off_us`` (the
    kernel adds the dark current ``e_dark_lux``, 0.05 lux, to both; left out here, it makes the step at most a
    few per cent larger on the dimmest scenes), and its photoreceptor relaxes towards each with the time
    constant of that input
    (:meth:`evlc_sim.sim.sensor_config.SensorConfig.tau_us`: fast on the LED, slow on a dark scene). With
    ``a = exp(-on_us / tau_on)`` and ``b = exp(-off_us / tau_off)`` the steady state swings by
    ``(L_on - L_off) (1 - a) (1 - b) / (1 - a b)``: the step ``L_on - L_off`` where both settle within their
    phase, much less in the dark, where the photoreceptor has no time to fall back between two pulses.

    Args:
        e_led_lux: (P,) float64 illuminance the LED adds to each pixel (lux).
        e_scene_lux: (P,) float64 the pixels' scene illuminance (lux).
        tau_us: the photoreceptor time constant (us) of a pixel illuminance (lux, dark current not included).
        on_us: ON time of the blink (us).
        off_us: OFF time of the blink (us).

    Returns:
        (P,) float64 the peak-to-peak swing of the photoreceptor (log intensity).
    """
    e_s = np.maximum(np.asarray(e_scene_lux, np.float64), 1e-12)
    e_l = np.asarray(e_led_lux, np.float64)
    step = np.log1p(e_l / e_s)
    a = np.exp(-on_us / tau_us(e_s + e_l))
    b = np.exp(-off_us / tau_us(e_s))
    return step * (1.0 - a) * (1.0 - b) / (1.0 - a * b)


@dataclass(frozen=True)
class BlobRule:
    """When an LED shows as a blinking blob in the events, and so gets an annotation box: at least
    ``min_firing_px`` of its footprint's pixels are expected to fire at each of its ON edges
    (:func:`expected_firing_pixels`).

    A pixel fires at an ON edge when its photoreceptor rises ``theta_on_log`` above the change detector's
    reference. In the steady state of the blink the photoreceptor swings by ``S`` (:func:`blink_swing_log`,
    the shortest blink of the protocol, ``period_us`` on and off), and the reference does not come all the way
    down with it. The OFF events move it in steps of ``theta_off_log``, so it stays above the bottom by what is
    left of the last step, half a step on average; the high-pass pulls it towards the photoreceptor, leaving
    ``S exp(-k2 p)`` after the OFF time. The ON edge then brings ``S - min(theta_off / 2, S exp(-k2 p))`` above
    the reference, and that is compared with the ON threshold: a swing of about ``theta_on + theta_off / 2``
    where the OFF events move the reference (Medium, High), ``theta_on / (1 - exp(-k2 p))`` where the high-pass
    does (Low, whose OFF threshold is out of reach). On a static wall at 10 and 1200 lux this tells the pixels
    the sensor model makes fire at most edges from the others for 95-100 % of the footprint pixels at every
    preset, where the whole step against the threshold does for 42-93 % (``tests/test_annotation_rule.py``).

    Args:
        theta_on_log: the sensor's mean ON threshold (log intensity).
        sigma_log: its spread over pixels and crossings (log intensity, 1 sigma).
        min_firing_px: the blob's smallest size (pixels): an annotator sees a blob, not a stray pixel.
        theta_off_log: the mean OFF threshold (log intensity); ``inf`` with ``k2_per_us`` 0: the reference
            comes down with the photoreceptor, and the whole swing counts.
        k2_per_us: the high-pass filter's rate ``2 pi f_hpf`` (1/us).
        tau_us: the photoreceptor's time constant (us) of a pixel illuminance (lux); without it the photoreceptor
            follows the blink at once and swings by the whole step ``log(1 + E_led / E_scene)``.
        period_us: the protocol's base period (us).

    The default (one pixel at threshold 0, no spread, no bandwidth) keeps every LED with a lit pixel.
    """

    theta_on_log: float = 0.0
    sigma_log: float = 0.0
    min_firing_px: float = 1.0
    theta_off_log: float = float("inf")
    k2_per_us: float = 0.0
    tau_us: Callable[[np.ndarray], np.ndarray] | None = None
    period_us: float = 200.0

    @classmethod
    def of_sensor(cls, sensor: SensorConfig, min_firing_px: float, period_us: float) -> BlobRule:
        """The rule of a sensor configuration (its thresholds and their spread, high-pass and photoreceptor)."""
        th = sensor.theta_on_log
        return cls(th, th * float(np.hypot(sensor.threshold_mismatch_frac, sensor.threshold_noise_frac)),
                   float(min_firing_px), sensor.theta_off_log, 2 * np.pi * sensor.hpf_hz * 1e-6, sensor.tau_us,
                   float(period_us))

    def change_log(self, e_led_lux: np.ndarray, e_scene_lux: np.ndarray) -> np.ndarray:
        """(P,) float64 the rise an ON edge brings above the reference at each pixel (log intensity)."""
        e_l = np.asarray(e_led_lux, np.float64)
        e_s = np.maximum(np.asarray(e_scene_lux, np.float64), 1e-12)
        if self.tau_us is None:
            swing = np.log1p(e_l / e_s)
        else:
            swing = blink_swing_log(e_l, e_s, self.tau_us, self.period_us, self.period_us)
        if self.k2_per_us == 0 and self.theta_off_log == float("inf"):
            return swing
        return swing - np.minimum(0.5 * self.theta_off_log, swing * np.exp(-self.k2_per_us * self.period_us))

    def shows(self, e_led_lux: np.ndarray, e_scene_lux: np.ndarray) -> bool:
        """Whether a footprint (its pixels' LED and scene illuminance, lux) shows as a blinking blob."""
        change = self.change_log(e_led_lux, e_scene_lux)
        return expected_firing_pixels(change, self.theta_on_log, self.sigma_log) >= self.min_firing_px


#: Background of :func:`led_decode_rate`'s blob core, lux: a mid-grey surface (albedo 0.5) at 1200 lux, the
#: controlled runs' scene, at every lux. A darker room raises the core's contrast, but its photoreceptors slow
#: down (``tau`` grows as ``E^-0.5``: about 0.5 ms at 5 lux, longer than the 200 us base period), which the
#: core does not model. So the walk is the same at every lux, as before the per-LED limit.
DECODE_BACKGROUND_LUX = 600.0


def decode_cross_ms(protocol: ProtocolConfig) -> float:
    """How long a pixel must stay inside an LED's blob to decode it, ms: 1.5 of the longest word (every bit a
    one) with its closing start, ``1.5 (4 + 3 N + 4) p``: entering at a random phase of the repeating word, it
    waits half a word on average for a start, then must see a whole word and the next start."""
    longest_us = word_duration_us((1 << protocol.num_bits) - 1, protocol)
    return 1.5 * (longest_us + 4 * protocol.base_period_us) / 1000.0


def decodable_px_ms(imgs: LedImages, cfg: SequenceConfig) -> np.ndarray:
    """(N,) each imaged LED's decodable image speed, px/ms (:func:`evlc_sim.sim.emission.decodable_speed_px_ms`
    of its brightness and PSF core, with the walk's ``trajectory.look_core_log`` over
    :data:`DECODE_BACKGROUND_LUX`, crossed in :func:`decode_cross_ms`); 0 for an LED not imaged."""
    return _decodable(imgs.total_lux, imgs.sigma_px, cfg)


def _decodable(total_lux: np.ndarray, sigma_px: np.ndarray, cfg: SequenceConfig) -> np.ndarray:
    """:func:`decodable_px_ms` of LED brightnesses and cores of any shape (the planner's, per eye point)."""
    return decodable_speed_px_ms(total_lux, sigma_px, DECODE_BACKGROUND_LUX, cfg.optics, cfg.trajectory.look_core_log,
                                 decode_cross_ms(cfg.protocol))


def led_decode_rate(cfg: SequenceConfig, positions_m: np.ndarray, normals: np.ndarray,
                    cam: CameraCalibration) -> Callable[[np.ndarray], np.ndarray]:
    """The gaze planner's decodable image rate of every LED (``LedSites.decode_rate``), ``(M, 3) eye points ->
    (M, N) rad/s``: the core of its blob (:func:`evlc_sim.sim.emission.decodable_speed_px_ms`, where its ON edge
    changes the log intensity by ``trajectory.look_core_log`` over :data:`DECODE_BACKGROUND_LUX`) crossed in
    :func:`decode_cross_ms` (``docs/model.md``, "Gaze of the dynamic walk")).

    Args:
        cfg: the sequence's config (:class:`evlc_sim.synth.config.SequenceConfig`: optics, protocol,
            ``trajectory.look_core_log``).
        positions_m, normals: (N, 3) LED positions (world metres) and unit emission axes.
        cam: the event camera.
    """
    pos, nrm = np.asarray(positions_m, np.float64), np.asarray(normals, np.float64)

    def rate(eye: np.ndarray) -> np.ndarray:
        d = np.asarray(eye, np.float64)[:, None] - pos[None]  # (M, N, 3) from the LEDs to the eye
        dist = np.maximum(np.linalg.norm(d, axis=2), 1e-9)
        total = led_total_lux(np.einsum("mnk,nk->mn", d, nrm) / dist, dist, cam, cfg.optics)
        sigma = led_sigma_px(dist, cam, cfg.optics)  # the gaze looks at the LEDs: depth about the distance
        return _decodable(total, sigma, cfg) * 1000.0 / cam.fx

    return rate


class LedDriver:
    """Every LED's waveform, interval after interval, with the level it starts each interval from.

    Args:
        transmitters: one per LED, in the scene's LED order.
        cfg: the protocol.
    """

    def __init__(self, transmitters: list[Transmitter], cfg: ProtocolConfig) -> None:
        self.transmitters = transmitters
        self.led_ids = np.array([tx.led_id for tx in transmitters], dtype=np.int32)
        self._bank = TransmitterBank(transmitters, cfg)
        self._level = np.array([tx.level_at(cfg, -1e-6) for tx in transmitters], np.uint8)

    def edges(self, t0_us: float, t1_us: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The edges in ``[t0_us, t1_us)`` (call with consecutive intervals).

        Returns:
            ``(eptr, t_us, level, level0)``: (J+1,) int64 CSR offsets per LED, (M,) float64 edge times,
            (M,) uint8 levels after each edge, (J,) uint8 level of each LED at ``t0_us``.
        """
        eptr, et, elev = self._bank.edges(t0_us, t1_us)
        level0 = self._level.copy()
        has = eptr[1:] > eptr[:-1]
        self._level[has] = elev[eptr[1:][has] - 1]
        return eptr, et, elev, level0


class KeyframeOcclusion:
    """LED occlusion by a depth test against the rendered keyframe nearest in time (one test per keyframe,
    however many intervals ask).

    Args:
        renderer: the event camera's renderer (``occluded(points_w, T_world_cam, depth_m)``).
        depth_view: ``t_us -> (t_key_us, T_world_cam, depth_m)`` of the nearest keyframe.
        positions_w: (N, 3) LED positions in world metres.
    """

    def __init__(self, renderer, depth_view: Callable[[float], tuple], positions_w: np.ndarray) -> None:
        self._renderer = renderer
        self._depth_view = depth_view
        self._pos = positions_w
        self._cache: dict[int, np.ndarray] = {}

    def __call__(self, T_world_cam: np.ndarray, t_us: float) -> np.ndarray:
        t_key, T_k, depth = self._depth_view(t_us)
        occ = self._cache.get(t_key)
        if occ is None:
            if len(self._cache) >= 4:
                self._cache.pop(next(iter(self._cache)))
            occ = self._renderer.occluded(self._pos, T_k, depth)
            occ.flags.writeable = False
            self._cache[t_key] = occ
        return occ


class LedGeometry:
    """Where the LEDs light the event sensor, from the camera pose at a time.

    Args:
        scene: the LEDs' positions and emission axes.
        rig: the camera poses.
        cam: the event camera.
        optics: the LED optics (PSF, glare, streaks, cut-offs).
        occluded: the occlusion test (``scene.occluded`` for the analytic wall, a :class:`KeyframeOcclusion`
            for a rendered scene).
    """

    def __init__(self, scene: Scene, rig: CameraRig, cam: CameraCalibration, optics: LedOpticsConfig,
                 occluded: Occlusion) -> None:
        # The LED sites, once (a scene builds these arrays on every access).
        self._pos, self._nrm = scene.positions, scene.normals
        self._pos.flags.writeable = self._nrm.flags.writeable = False
        self.led_ids = [l.led_id for l in scene.leds]
        self._rig = rig
        self._cam = cam
        self._optics = optics
        self._occluded = occluded
        self._imager = FootprintImager(cam.width, cam.height, optics)
        self._floor: tuple[np.ndarray, float] | None = None
        self._static_pixels: LedPixels | None = None
        #: The darkest scene illuminance of the current keyframe interval (lux), which bounds the reach of
        #: every LED's rays in it; None: computed from the scene image given (a still or analytic scene).
        self.interval_floor_lux: float | None = None

    def footprints(self, t_us: float, scene_lux: np.ndarray, cutoff_log: float | None = None):
        """The LED footprints at ``t_us`` over the (H*W,) scene illuminance ``scene_lux``.

        Returns:
            ``((pix, led, w), imgs)``: the lit pixels, their LED index and added lux (sorted by LED), and
            the LED images (:func:`evlc_sim.sim.emission.image_leds`).
        """
        T = self._rig.camera_pose(t_us)
        imgs = image_leds(self._pos, self._nrm, T, self._cam, self._optics, self._occluded(T, t_us))
        e_floor = self.interval_floor_lux
        if e_floor is None:
            # The same scene array is seen by several calls (an interval start, annotations): its floor once.
            if self._floor is None or self._floor[0] is not scene_lux:
                self._floor = (scene_lux, scene_floor_lux(scene_lux))
            e_floor = self._floor[1]
        return self._imager.footprints(imgs.uv, imgs.total_lux, scene_lux, cutoff_log, e_floor, imgs.sigma_px), imgs

    def pixels(self, t_us: float, scene_lux: np.ndarray) -> LedPixels:
        """The lit pixels at ``t_us`` in CSR form (:data:`LedPixels`); made once for a still camera."""
        if self._rig.is_static and self._static_pixels is not None:
            return self._static_pixels
        (pix_all, led_all, w_all), _ = self.footprints(t_us, scene_lux)
        order = np.lexsort((led_all, pix_all))
        pix_all, led_all, w_all = pix_all[order], led_all[order], w_all[order]
        upix, start = np.unique(pix_all, return_index=True)
        cptr = np.append(start, len(pix_all)).astype(np.int64)
        out = (upix.astype(np.int64), cptr, led_all, w_all)
        if self._rig.is_static:
            self._static_pixels = out
        return out

    def boxes(self, t_us: float, scene_lux: np.ndarray, rule: BlobRule | None = None) -> list[tuple[int, np.ndarray]]:
        """``(led_id, box)`` of every visible LED at ``t_us`` that shows as a blinking blob in the events: the
        box around the pixels it changes by ``optics.box_cutoff_log`` (CVAT pixel-edge coordinates), for the
        LEDs whose footprint ``rule`` accepts (:class:`BlobRule`; the default keeps every LED with a lit
        pixel)."""
        rule = BlobRule() if rule is None else rule
        (pix, led, w), imgs = self.footprints(t_us, scene_lux, self._optics.box_cutoff_log)
        found = []
        cuts = np.searchsorted(led, np.arange(len(self.led_ids) + 1))
        scene = np.asarray(scene_lux)
        for j, led_id in enumerate(self.led_ids):
            a, b = cuts[j], cuts[j + 1]
            box = footprint_box(pix[a:b], self._cam.width)
            if box is None or not imgs.visible[j]:
                continue
            if rule.shows(w[a:b], scene[pix[a:b]].astype(np.float64)):
                found.append((led_id, box))
        return found
