"""LED optics: a 5 mm green LED as a point source imaged through the lens onto the pixel grid.

The scene-referred illuminance (lux for a white Lambertian surface, the unit of the sensor model) that an
LED adds to the pixels it lights is ``E_total = I(angle) / d**2 * pi * fx * fy`` spread over the pixels by
the point-spread function, where ``I(angle) = I0 * cos(angle) ** m`` is the emission pattern (``m`` set by
the beam half-angle), ``d`` the distance and ``fx, fy`` the focal lengths in pixels. (Derivation: the flux
through the aperture, ``I / d**2 * pi D**2 / 4``, focused on one pixel of area ``a``, compared with the image
illuminance of a Lambertian surface, ``E * T / (4 N**2)``, with ``N = f / D``; the aperture cancels.)

The PSF is a Gaussian core integrated exactly over each pixel, a Moffat halo (glare) that makes close or
bright LEDs light many more pixels, and diffraction spikes (the paper's "sharp tails from the center of the
LED"): the straight edges of the iris blades diffract a small share of the light into ``streak_count`` rays
at fixed image angles (an aperture of n straight edges gives n rays for even n, 2n for odd n). Each ray is a
line of Gaussian cross-section whose linear density falls as ``(1 + s / s0) ** -falloff`` with the distance
``s`` from the centre (falloff 2 is the far field of a straight edge, a 1/s^2 law). Because the spikes fall
more slowly than the halo (1/s^3), they dominate far from the centre, and the length over which they change
the log intensity by more than the cut-off grows with the LED's irradiance (as ``sqrt`` of it for falloff 2):
a far or dim LED shows none, a close one long tails. The footprint keeps the pixels where the LED
changes the log intensity by at least ``cutoff_log``; the rays are rasterised only as far as they can
reach that cut-off, so LEDs whose spikes cannot fire cost nothing extra.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..calibration import EVENT_PITCH_M, EVENT_WIDTH, CameraCalibration
from ..geometry import invert, transform_points


@dataclass(frozen=True)
class LedOpticsConfig:
    """LED emission and lens PSF.

    Attributes:
        luminous_intensity_cd: on-axis luminous intensity of one LED (candela).
        beam_half_angle_deg: angle at which the intensity falls to half.
        psf_sigma_px: standard deviation of the Gaussian PSF core of an LED in focus, pixels.
        f_number: the event lens's aperture (focal ratio N). With ``focus_dpt`` it sets the defocus blur of an
            LED at depth ``s``: the thin-lens blur disk of diameter ``b = (f^2 / N) |1 - s F| / (s (1 - f F))``
            on the sensor, ``F`` the focus in dioptres (1 / the focus distance: ``b = (f / N) f |s - s_f| / (s
            (s_f - f))``, the depth-of-field geometry of Greenleaf, "Photographic Optics", 1950, as given at
            dofmaster.com/equations.html), with ``f`` the lens's focal length from the calibration (``fx``
            times the pixel pitch). The disk is added to the core as a Gaussian of the disk's second moment
            (``sigma = b / 4``) in quadrature (:func:`led_sigma_px`). The default f/1.4 is the largest
            aperture of common 8 mm C-mount lenses (e.g. Computar M0814-MP2), used wide open for the event
            camera indoors; the paper names no lens setting (an assumption, ``docs/model.md``, "Event lens:
            focus and defocus").
        focus_dpt: where the event lens is focused, dioptres (1 / metres along the optic axis; 0: at
            infinity, as set for LEDs 2-15 m away; at most 20, 5 cm).
        defocus: whether LEDs off the focus are blurred (false: every LED in focus, the core alone).
        halo_fraction: share of the LED's flux in the glare halo.
        halo_radius_px: scale of the halo (Moffat alpha, beta = 1.5) in pixels.
        streak_count: number of diffraction-spike rays (0 = none).
        streak_angle_deg: image angle of the first ray (x right, y down, degrees); the others follow
            every ``360 / streak_count`` degrees.
        streak_fraction: share of the LED's flux in all rays together.
        streak_width_px: Gaussian cross-section of a ray (1 sigma, pixels).
        streak_scale_px: distance ``s0`` over which a ray's density starts to fall (pixels).
        streak_falloff: exponent of the ray's fall-off with distance (> 1).
        streak_max_length_px: longest ray kept in the footprint (pixels).
        cutoff_log: smallest log-intensity change that keeps a pixel in the footprint.
        box_cutoff_log: smallest log-intensity change a pixel needs to be inside the annotation box.
        box_min_firing_px: an LED is annotated only when at least this many of its pixels are expected to
            fire at an ON edge (:class:`evlc_sim.synth.leds.BlobRule`; ``docs/format.md``, ``annotation.yaml``):
            what an annotator sees as a blinking blob in the events.
        max_radius_px: largest footprint radius in pixels.
        near_m: LEDs closer than this to the camera centre are not imaged.
    """

    luminous_intensity_cd: float = 10.0
    beam_half_angle_deg: float = 15.0
    psf_sigma_px: float = 0.8
    f_number: float = 1.4
    focus_dpt: float = 0.0
    defocus: bool = True
    halo_fraction: float = 0.01
    halo_radius_px: float = 2.0
    streak_count: int = 6
    streak_angle_deg: float = 15.0
    streak_fraction: float = 0.002
    streak_width_px: float = 0.6
    streak_scale_px: float = 1.5
    streak_falloff: float = 2.0
    streak_max_length_px: int = 300
    cutoff_log: float = 0.05
    box_cutoff_log: float = 0.1
    box_min_firing_px: float = 3.0
    max_radius_px: int = 40
    near_m: float = 0.05

    def __post_init__(self) -> None:
        if self.streak_count < 0 or self.streak_fraction < 0 or self.halo_fraction < 0:
            raise ValueError("optics: streak_count, streak_fraction and halo_fraction must be >= 0")
        if self.halo_fraction + self.streak_fraction >= 1:
            raise ValueError(
                f"optics: halo_fraction + streak_fraction must be < 1, got "
                f"{self.halo_fraction} + {self.streak_fraction}"
            )
        if not (self.cutoff_log > 0 and self.box_cutoff_log > 0):
            raise ValueError(f"optics: cutoff_log and box_cutoff_log must be > 0 (log-intensity changes), got "
                             f"{self.cutoff_log} and {self.box_cutoff_log}")
        if self.box_min_firing_px < 0:
            raise ValueError(f"optics: box_min_firing_px must be >= 0, got {self.box_min_firing_px}")
        if not (self.psf_sigma_px > 0 and self.f_number > 0 and 0 <= self.focus_dpt <= 20):
            raise ValueError(f"optics: need psf_sigma_px > 0, f_number > 0 and focus_dpt in 0..20 dioptres (0: focused "
                             f"at infinity), got {self.psf_sigma_px}, {self.f_number} and {self.focus_dpt}")
        if self.streak_falloff <= 1 or self.streak_width_px <= 0 or self.streak_scale_px <= 0:
            raise ValueError("optics: need streak_falloff > 1, streak_width_px > 0 and streak_scale_px > 0")

    @property
    def streak_share(self) -> float:
        """Share of the flux in the spikes (0 when there are no rays)."""
        return self.streak_fraction if self.streak_count > 0 else 0.0

    @property
    def streak_angles_rad(self) -> np.ndarray:
        """(streak_count,) image angles of the rays in radians."""
        k = np.arange(self.streak_count)
        return np.radians(self.streak_angle_deg + k * 360.0 / max(self.streak_count, 1))


@dataclass
class LedImages:
    """Where the LEDs land in the image at one instant.

    Attributes:
        uv: (N, 2) float64 distorted pixel coordinates of the LED centres (NaN when not visible).
        depth_m: (N,) distance along the optic axis.
        visible: (N,) bool: in front, facing the camera, inside the image (with the PSF margin), not
            occluded.
        total_lux: (N,) scene-referred illuminance summed over all pixels when the LED is on.
        sigma_px: (N,) standard deviation of each LED's Gaussian PSF core, pixels (:func:`led_sigma_px`; the
            in-focus core where not visible).
    """

    uv: np.ndarray
    depth_m: np.ndarray
    visible: np.ndarray
    total_lux: np.ndarray
    sigma_px: np.ndarray


def emission_exponent(half_angle_deg: float) -> float:
    """Exponent m of the cos^m emission pattern with half intensity at ``half_angle_deg``."""
    return math.log(0.5) / math.log(math.cos(math.radians(half_angle_deg)))


def led_sigma_px(depth_m: np.ndarray, cam: CameraCalibration, cfg: LedOpticsConfig) -> np.ndarray:
    """Standard deviation of the PSF core of LEDs at ``depth_m``: the in-focus core ``cfg.psf_sigma_px`` in
    quadrature with the defocus disk's ``b / 4`` (:class:`LedOpticsConfig`, ``f_number``).

    ``b`` in pixels is ``fx (f / N) |1 - s F| / (s (1 - f F))``, with the focal length ``f = fx * pitch`` in
    metres (the IMX636's 4.86 um pitch, scaled for a binned readout: ``f`` is the lens's whatever the
    readout), ``s`` the depth and ``F`` the focus in dioptres (0, at infinity: ``fx f / (N s)``). A uniform
    disk of diameter ``b`` has a standard deviation of ``b / 4`` per axis, so the sum of the two blurs has the
    second moment of ``sqrt(core^2 + (b / 4)^2)``; its shape stays the core's Gaussian (an approximation: a
    real disk has a flatter top and a sharper rim).

    Args:
        depth_m: (...) distance along the optic axis, metres (> 0 where imaged).
        cam: the event camera (``fx``, ``fy``, ``width``).
        cfg: the optics.

    Returns:
        (...) float64 sigma in pixels; ``cfg.psf_sigma_px`` at the focus or with ``defocus`` off.
    """
    depth = np.asarray(depth_m, np.float64)
    core = np.full(depth.shape, float(cfg.psf_sigma_px))
    if not cfg.defocus:
        return core
    fx = math.sqrt(cam.fx * cam.fy)
    f_m = fx * EVENT_PITCH_M * EVENT_WIDTH / cam.width
    s = np.maximum(depth, 1e-9)
    b_px = fx * f_m / cfg.f_number * np.abs(1.0 - s * cfg.focus_dpt) / (s * max(1.0 - f_m * cfg.focus_dpt, 1e-12))
    return np.sqrt(core * core + (0.25 * b_px) ** 2)


def led_total_lux(cos_a: np.ndarray, dist_m: np.ndarray, cam: CameraCalibration, cfg: LedOpticsConfig) -> np.ndarray:
    """Scene-referred illuminance an LED adds over all its pixels when on: ``I0 cos^m(angle) / d^2 pi fx fy``
    (module docstring).

    Args:
        cos_a: (...) cosine of the angle between the LED's axis and the direction to the camera (clipped to
            0..1: an LED facing away adds nothing).
        dist_m: (...) distance from the LED to the camera centre, metres.
        cam: the event camera (``fx``, ``fy``).
        cfg: the optics (intensity and beam).
    """
    intensity = cfg.luminous_intensity_cd * np.clip(cos_a, 0.0, 1.0) ** emission_exponent(cfg.beam_half_angle_deg)
    return intensity / np.maximum(dist_m, 1e-9) ** 2 * math.pi * cam.fx * cam.fy


def image_leds(
    positions_w: np.ndarray,
    normals_w: np.ndarray,
    T_world_cam: np.ndarray,
    cam: CameraCalibration,
    cfg: LedOpticsConfig,
    occluded: np.ndarray | None = None,
) -> LedImages:
    """Project LEDs into the event camera and compute their brightness.

    Args:
        positions_w: (N, 3) LED positions in world metres.
        normals_w: (N, 3) unit emission axes in world coordinates.
        T_world_cam: (4, 4) camera pose.
        cam: the event camera's calibration.
        cfg: optics parameters.
        occluded: optional (N,) bool from the scene's depth test (True = hidden).

    Returns:
        :class:`LedImages`.
    """
    T_cam_world = invert(T_world_cam)
    p_cam = transform_points(T_cam_world, positions_w)
    depth = p_cam[:, 2]
    dist = np.linalg.norm(p_cam, axis=1)
    uv = cam.project(p_cam)
    # Emission angle between the LED axis and the direction to the camera centre.
    to_cam = T_world_cam[:3, 3][None, :] - positions_w
    to_cam /= np.maximum(np.linalg.norm(to_cam, axis=1, keepdims=True), 1e-12)
    cos_a = np.sum(to_cam * normals_w, axis=1)
    total = led_total_lux(cos_a, dist, cam, cfg)
    margin = 2.0
    visible = (
        (depth > cfg.near_m) & (cos_a > 0) & np.isfinite(uv).all(axis=1)
        & (uv[:, 0] > -margin) & (uv[:, 0] < cam.width - 1 + margin)
        & (uv[:, 1] > -margin) & (uv[:, 1] < cam.height - 1 + margin)
    )
    if occluded is not None:
        visible &= ~np.asarray(occluded, dtype=bool)
    uv = np.where(visible[:, None], uv, np.nan)
    return LedImages(uv=uv, depth_m=depth, visible=visible, total_lux=np.where(visible, total, 0.0),
                     sigma_px=np.where(visible, led_sigma_px(depth, cam, cfg), cfg.psf_sigma_px))


class FootprintImager:
    """Footprints of many LEDs on one scene image in one numba call (``kernels.emission.footprints_kernel``).

    The same pixels and weights (to rounding) as ``footprint`` of ``tests/reference.py``, the readable
    NumPy reference, LED by LED. Holds a per-pixel scratch (make one per image size and reuse it).

    Args:
        width, height: image size.
        cfg: optics parameters.
    """

    def __init__(self, width: int, height: int, cfg: LedOpticsConfig) -> None:
        self.width, self.height, self.cfg = int(width), int(height), cfg
        self._op = optics_params(cfg)
        ang = cfg.streak_angles_rad if cfg.streak_share > 0 else np.zeros(0)
        self._cos, self._sin = np.cos(ang), np.sin(ang)
        self._mark = np.full(self.width * self.height, -1, np.int64)
        self._stamp = 0
        self._cap = 1 << 14
        self._out: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def footprints(self, uv: np.ndarray, total_lux: np.ndarray, scene_lux: np.ndarray,
                   cutoff_log: float | None = None, e_floor_lux: float | None = None,
                   sigma_px: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixels every LED lights.

        Args:
            uv: (N, 2) sub-pixel LED centres (NaN: not visible); total_lux: (N,) from :func:`image_leds`.
            scene_lux: (H*W,) scene illuminance; cutoff_log: default ``cfg.cutoff_log``.
            e_floor_lux: darkest scene illuminance, which bounds the rays (default: the minimum of
                ``scene_lux``).
            sigma_px: (N,) PSF cores (``LedImages.sigma_px``, with their defocus); default: every LED in
                focus (``cfg.psf_sigma_px``).

        Returns:
            ``(pix, led, lux)``: (M,) int64 flat pixels, (M,) int64 LED indices, (M,) float64 added
            illuminance, sorted by LED then pixel.
        """
        from ..kernels import emission as ke

        cut = self.cfg.cutoff_log if cutoff_log is None else cutoff_log
        if e_floor_lux is None:
            e_floor_lux = scene_floor_lux(scene_lux)
        uv = np.ascontiguousarray(uv, np.float64).reshape(-1, 2)
        total = np.ascontiguousarray(total_lux, np.float64).reshape(-1)
        sigma = (np.full(len(total), float(self.cfg.psf_sigma_px)) if sigma_px is None
                 else np.ascontiguousarray(np.broadcast_to(sigma_px, total.shape), np.float64))
        scene = np.asarray(scene_lux, np.float64)
        need = (math.exp(cut) - 1.0) * e_floor_lux
        while True:
            if self._out is None or len(self._out[0]) < self._cap:  # kept between calls (copied out)
                self._out = (np.empty(self._cap, np.int64), np.empty(self._cap, np.int64),
                             np.empty(self._cap, np.float64))
            out_pix, out_led, out_w = self._out
            n = ke.footprints_kernel(uv, total, sigma, scene, self.width, self.height, float(cut), float(need),
                                     self._op, self._cos, self._sin, self._mark, self._stamp, out_pix, out_led, out_w)
            self._stamp += len(uv)
            if n >= 0:
                return out_pix[:n].copy(), out_led[:n].copy(), out_w[:n].copy()
            self._cap *= 4


def optics_params(cfg: LedOpticsConfig) -> np.ndarray:
    """The footprint kernel's parameter vector (:mod:`evlc_sim.kernels.emission` indices)."""
    from ..kernels import emission as ke

    p = np.zeros(ke.N_OPTICS)
    p[ke.O_HALO_FRAC] = cfg.halo_fraction
    p[ke.O_HALO_A] = cfg.halo_radius_px
    p[ke.O_STREAK_SHARE] = cfg.streak_share
    p[ke.O_STREAK_S0] = cfg.streak_scale_px
    p[ke.O_STREAK_FALL] = cfg.streak_falloff
    p[ke.O_STREAK_SIG] = cfg.streak_width_px
    p[ke.O_MAX_RADIUS] = cfg.max_radius_px
    p[ke.O_STREAK_FRACTION] = cfg.streak_fraction
    p[ke.O_STREAK_MAX_LEN] = cfg.streak_max_length_px
    return p


def scene_floor_lux(scene_lux: np.ndarray) -> float:
    """The darkest scene illuminance (at least 1e-3 lux), which the footprint sizes its search square by."""
    return max(float(np.min(scene_lux)) if scene_lux.size else 1.0, 1e-3)


def footprint_box(pix: np.ndarray, width: int) -> tuple[float, float, float, float] | None:
    """CVAT box (xtl, ytl, xbr, ybr) around flat pixel indices, or None when there are none.

    CVAT coordinates run along pixel edges: pixel column ``c`` spans ``[c, c + 1)``, so a point at
    OpenCV pixel coordinate ``u`` (pixel centres at integers) lies at CVAT ``u + 0.5``.
    """
    if len(pix) == 0:
        return None
    x = pix % width
    y = pix // width
    return float(x.min()), float(y.min()), float(x.max()) + 1.0, float(y.max()) + 1.0


def decodable_speed_px_ms(total_lux: np.ndarray, sigma_px: np.ndarray, background_lux: float, cfg: LedOpticsConfig,
                          core_log: float, time_ms: float) -> np.ndarray:
    """Fastest image speed (px/ms) at which a pixel stays inside an LED's blob for ``time_ms``: the diameter of
    the blob's core, where the LED's ON edge changes the log intensity by at least ``core_log`` over a
    background of ``background_lux``, over ``time_ms``.

    The core is that of the Gaussian PSF (its share ``1 - halo_fraction - streak_fraction`` of the flux, peak
    ``share x total / (2 pi sigma^2)`` per pixel): diameter ``2 sigma sqrt(2 ln(E_peak / (E_bg (e^core_log -
    1))))``, 0 when even the peak falls short. A brighter (nearer, more on-axis) LED has a wider core and
    tolerates faster motion (``docs/model.md``, "Gaze of the dynamic walk").

    Args:
        total_lux: (...) LED illuminance summed over its pixels (``LedImages.total_lux``: ``I / d^2 pi fx fy``).
        sigma_px: (...) the LEDs' PSF cores (``LedImages.sigma_px``, :func:`led_sigma_px`), pixels.
        background_lux: scene illuminance around the LED.
        cfg: the optics (the core's share of the flux).
        core_log: log-intensity change that marks the core.
        time_ms: how long a pixel must stay inside the core, ms.
    """
    s = np.asarray(sigma_px, np.float64)
    peak = (1.0 - cfg.halo_fraction - cfg.streak_fraction) * np.asarray(total_lux, np.float64) / (2 * math.pi * s * s)
    ratio = peak / (max(background_lux, 1e-9) * math.expm1(core_log))
    return 2.0 * s * np.sqrt(2.0 * np.log(np.maximum(ratio, 1.0))) / time_ms
