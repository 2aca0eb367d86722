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
from scipy.special import erf

from ..calibration import CameraCalibration
from ..geometry import invert, transform_points


@dataclass(frozen=True)
class LedOpticsConfig:
    """LED emission and lens PSF.

    Attributes:
        luminous_intensity_cd: on-axis luminous intensity of one LED (candela).
        beam_half_angle_deg: angle at which the intensity falls to half.
        psf_sigma_px: standard deviation of the Gaussian PSF core in pixels.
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
        max_radius_px: largest footprint radius in pixels.
        near_m: LEDs closer than this to the camera centre are not imaged.
    """

    luminous_intensity_cd: float = 10.0
    beam_half_angle_deg: float = 15.0
    psf_sigma_px: float = 0.8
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
    """

    uv: np.ndarray
    depth_m: np.ndarray
    visible: np.ndarray
    total_lux: np.ndarray


def emission_exponent(half_angle_deg: float) -> float:
    """Exponent m of the cos^m emission pattern with half intensity at ``half_angle_deg``."""
    return math.log(0.5) / math.log(math.cos(math.radians(half_angle_deg)))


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
    m = emission_exponent(cfg.beam_half_angle_deg)
    intensity = cfg.luminous_intensity_cd * np.clip(cos_a, 0.0, 1.0) ** m
    total = intensity / np.maximum(dist, 1e-9) ** 2 * math.pi * cam.fx * cam.fy
    margin = 2.0
    visible = (
        (depth > cfg.near_m) & (cos_a > 0) & np.isfinite(uv).all(axis=1)
        & (uv[:, 0] > -margin) & (uv[:, 0] < cam.width - 1 + margin)
        & (uv[:, 1] > -margin) & (uv[:, 1] < cam.height - 1 + margin)
    )
    if occluded is not None:
        visible &= ~np.asarray(occluded, dtype=bool)
    uv = np.where(visible[:, None], uv, np.nan)
    return LedImages(uv=uv, depth_m=depth, visible=visible, total_lux=np.where(visible, total, 0.0))


def psf_weights(du: np.ndarray, dv: np.ndarray, cfg: LedOpticsConfig) -> np.ndarray:
    """Share of an LED's flux landing on pixels at offsets (du, dv) from the LED centre.

    Args:
        du, dv: pixel-centre offsets from the sub-pixel LED centre, in pixels (any equal shapes).

    Returns:
        Array of the same shape: Gaussian core integrated over the pixel area plus the halo and the
        diffraction spikes sampled at the pixel centre (each part integrates to its share of 1 over the
        plane).
    """
    s = cfg.psf_sigma_px * math.sqrt(2.0)
    gx = 0.5 * (erf((du + 0.5) / s) - erf((du - 0.5) / s))
    gy = 0.5 * (erf((dv + 0.5) / s) - erf((dv - 0.5) / s))
    a = cfg.halo_radius_px
    beta = 1.5
    halo = (beta - 1) / (math.pi * a * a) * (1 + (du * du + dv * dv) / (a * a)) ** (-beta)
    core = (1 - cfg.halo_fraction - cfg.streak_share) * gx * gy
    return core + cfg.halo_fraction * halo + cfg.streak_share * streak_weights(du, dv, cfg)


def streak_weights(du: np.ndarray, dv: np.ndarray, cfg: LedOpticsConfig) -> np.ndarray:
    """Density of the diffraction spikes at offsets (du, dv), normalised to 1 over the plane.

    Each of the ``streak_count`` rays carries ``1 / streak_count`` of it: linear density
    ``(falloff - 1) / s0 * (1 + s / s0) ** -falloff`` along the ray (``s >= 0``), times a unit Gaussian
    across it.

    Args:
        du, dv: pixel-centre offsets from the LED centre in pixels (equal shapes).

    Returns:
        Array of the same shape (per pixel, i.e. per unit area).
    """
    du = np.asarray(du, np.float64)
    dv = np.asarray(dv, np.float64)
    out = np.zeros(np.broadcast(du, dv).shape)
    n = cfg.streak_count
    if n == 0:
        return out
    s0, fall, sig = cfg.streak_scale_px, cfg.streak_falloff, cfg.streak_width_px
    norm = (fall - 1) / s0 / (math.sqrt(2 * math.pi) * sig) / n
    for phi in cfg.streak_angles_rad:
        c, sn = math.cos(phi), math.sin(phi)
        along = du * c + dv * sn
        across = dv * c - du * sn
        w = norm * (1 + np.maximum(along, 0.0) / s0) ** (-fall) * np.exp(-0.5 * (across / sig) ** 2)
        out += np.where(along >= 0, w, 0.0)
    return out


def streak_length_px(total_lux: float, need_lux: float, cfg: LedOpticsConfig) -> float:
    """Distance along a ray at which the spike's peak illuminance falls to ``need_lux`` (0 if never)."""
    n = cfg.streak_count
    if n == 0 or cfg.streak_fraction <= 0 or total_lux <= 0:
        return 0.0
    s0, fall, sig = cfg.streak_scale_px, cfg.streak_falloff, cfg.streak_width_px
    peak = total_lux * cfg.streak_fraction * (fall - 1) / s0 / (math.sqrt(2 * math.pi) * sig) / n
    if peak <= need_lux:
        return 0.0
    return min(s0 * ((peak / need_lux) ** (1 / fall) - 1), float(cfg.streak_max_length_px))


def _ray_pixels(u: float, v: float, phi: float, s_from: float, s_to: float, half_width: float,
                width: int, height: int) -> np.ndarray:
    """Flat indices of the pixels within ``half_width`` of a ray between distances ``s_from`` and ``s_to``."""
    c, sn = math.cos(phi), math.sin(phi)
    x_major = abs(c) >= abs(sn)
    # Walk the major axis one pixel at a time; cover the band across it on the minor axis.
    cm, cn = (c, sn) if x_major else (sn, c)
    p_m, p_n = (u, v) if x_major else (v, u)
    a, b = p_m + s_from * cm, p_m + s_to * cm
    major = np.arange(math.floor(min(a, b)), math.ceil(max(a, b)) + 1)
    centre = p_n + (major - p_m) * cn / cm
    hw = int(math.ceil(half_width / abs(cm))) + 1
    minor = np.round(centre)[:, None].astype(np.int64) + np.arange(-hw, hw + 1)[None, :]
    major = np.broadcast_to(major[:, None], minor.shape)
    xs, ys = (major, minor) if x_major else (minor, major)
    ok = (xs >= 0) & (xs < width) & (ys >= 0) & (ys < height)
    return (ys[ok] * width + xs[ok]).astype(np.int64)


def footprint(
    uv: np.ndarray, total_lux: float, scene_lux: np.ndarray, width: int, height: int,
    cfg: LedOpticsConfig, cutoff_log: float | None = None, e_floor_lux: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Pixels one LED lights and the illuminance it adds to each.

    Args:
        uv: (2,) sub-pixel LED centre (x column, y row).
        total_lux: scene-referred illuminance summed over all pixels (from :func:`image_leds`).
        scene_lux: (H*W,) scene illuminance per pixel (for the log-change cut-off).
        width, height: image size.
        cfg: optics parameters.
        cutoff_log: smallest kept log change (default ``cfg.cutoff_log``).
        e_floor_lux: darkest scene illuminance, which sizes the search square (default: the minimum of
            ``scene_lux``; pass it when imaging many LEDs on one scene to compute it once).

    Returns:
        ``(pix, lux)``: (K,) int64 flat pixel indices and (K,) float64 added illuminance, K may be 0.
    """
    cut = cfg.cutoff_log if cutoff_log is None else cutoff_log
    if total_lux <= 0 or not np.all(np.isfinite(uv)):
        return np.zeros(0, np.int64), np.zeros(0)
    (x0, x1, y0, y1), rays = _footprint_extent(uv, total_lux, scene_lux, width, height, cfg, cut, e_floor_lux)
    u, v = float(uv[0]), float(uv[1])
    parts = []
    if x1 >= x0 and y1 >= y0:
        XX, YY = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1))
        parts.append((YY * width + XX).ravel().astype(np.int64))
    parts += rays
    if not parts:
        return np.zeros(0, np.int64), np.zeros(0)
    pix = np.unique(np.concatenate(parts)) if len(parts) > 1 else parts[0]
    if len(pix) == 0:
        return np.zeros(0, np.int64), np.zeros(0)
    w = total_lux * psf_weights((pix % width) - u, (pix // width) - v, cfg)
    keep = np.log1p(w / scene_lux[pix]) >= cut
    return pix[keep].astype(np.int64), w[keep]


def _footprint_extent(uv: np.ndarray, total_lux: float, scene_lux: np.ndarray, width: int, height: int,
                      cfg: LedOpticsConfig, cut: float, e_floor_lux: float | None
                      ) -> tuple[tuple[int, int, int, int], list[np.ndarray]]:
    """Where one LED's footprint can reach: the square ``(x0, x1, y0, y1)`` and the ray pixels beyond it.

    The square's radius is where the halo alone still exceeds the cut-off against the darkest scene
    illuminance within ``max_radius_px`` of the LED (the square never reaches farther); each diffraction
    spike reaching beyond it is rasterised as far as it can pass the cut-off against ``e_floor_lux`` (the
    darkest scene of the image, as the spikes are not bounded by the radius).
    """
    if e_floor_lux is None:
        e_floor_lux = scene_floor_lux(scene_lux)
    need = (math.exp(cut) - 1.0) * e_floor_lux
    u, v = float(uv[0]), float(uv[1])
    R = int(cfg.max_radius_px)
    cu, cv = int(math.floor(u)), int(math.floor(v))
    xs0, xs1, ys0, ys1 = max(cu - R, 0), min(cu + R + 1, width - 1), max(cv - R, 0), min(cv + R + 1, height - 1)
    need_sq = need
    if xs1 >= xs0 and ys1 >= ys0:
        local = float(scene_lux.reshape(height, width)[ys0:ys1 + 1, xs0:xs1 + 1].min())
        need_sq = (math.exp(cut) - 1.0) * max(local, e_floor_lux)
    a = cfg.halo_radius_px
    peak_halo = cfg.halo_fraction * total_lux * 0.5 / (math.pi * a * a)
    r_halo = a * math.sqrt(max((peak_halo / need_sq) ** (2 / 3) - 1, 0.0)) if peak_halo > need_sq else 0.0
    r = int(min(cfg.max_radius_px, max(4.0 * cfg.psf_sigma_px + 2, r_halo + 1)))
    x0, x1 = max(int(math.floor(u)) - r, 0), min(int(math.floor(u)) + r + 1, width - 1)
    y0, y1 = max(int(math.floor(v)) - r, 0), min(int(math.floor(v)) + r + 1, height - 1)
    length = streak_length_px(total_lux, need, cfg)
    rays = []
    if length > r:
        rays = [_ray_pixels(u, v, float(phi), r - 1.0, length + 1.0, 3.0 * cfg.streak_width_px, width, height)
                for phi in cfg.streak_angles_rad]
    return (x0, x1, y0, y1), rays


class FootprintImager:
    """Footprints of many LEDs on one scene image in one numba call (``kernels.emission.footprints_kernel``).

    The same pixels and weights (to rounding) as :func:`footprint`, which stays the readable reference,
    LED by LED. Holds a per-pixel scratch (make one per image size and reuse it).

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
                   cutoff_log: float | None = None, e_floor_lux: float | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixels every LED lights.

        Args:
            uv: (N, 2) sub-pixel LED centres (NaN: not visible); total_lux: (N,) from :func:`image_leds`.
            scene_lux: (H*W,) scene illuminance; cutoff_log: default ``cfg.cutoff_log``.
            e_floor_lux: darkest scene illuminance, which bounds the rays (default: the minimum of
                ``scene_lux``).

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
        scene = np.asarray(scene_lux, np.float64)
        need = (math.exp(cut) - 1.0) * e_floor_lux
        while True:
            if self._out is None or len(self._out[0]) < self._cap:  # kept between calls (copied out)
                self._out = (np.empty(self._cap, np.int64), np.empty(self._cap, np.int64),
                             np.empty(self._cap, np.float64))
            out_pix, out_led, out_w = self._out
            n = ke.footprints_kernel(uv, total, scene, self.width, self.height, float(cut), float(need), self._op,
                                     self._cos, self._sin, self._mark, self._stamp, out_pix, out_led, out_w)
            self._stamp += len(uv)
            if n >= 0:
                return out_pix[:n].copy(), out_led[:n].copy(), out_w[:n].copy()
            self._cap *= 4


def footprint_fast(
    uv: np.ndarray, total_lux: float, scene_lux: np.ndarray, width: int, height: int,
    cfg: LedOpticsConfig, cutoff_log: float | None = None, e_floor_lux: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`footprint` of one LED computed by the numba kernel (:class:`FootprintImager`)."""
    pix, _, w = FootprintImager(width, height, cfg).footprints(
        np.asarray(uv, np.float64)[None, :], np.array([float(total_lux)]), scene_lux, cutoff_log, e_floor_lux)
    return pix, w


def optics_params(cfg: LedOpticsConfig) -> np.ndarray:
    """The footprint kernel's parameter vector (:mod:`evlc_sim.kernels.emission` indices)."""
    from ..kernels import emission as ke

    p = np.zeros(ke.N_OPTICS)
    p[ke.O_SIGMA] = cfg.psf_sigma_px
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
    """The darkest scene illuminance (at least 1e-3 lux), which :func:`footprint` sizes its square by."""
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
