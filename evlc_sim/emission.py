"""LED optics: a 5 mm green LED as a point source imaged through the lens onto the pixel grid.

The scene-referred illuminance (lux for a white Lambertian surface, the unit of the sensor model) that an
LED adds to the pixels it lights is ``E_total = I(angle) / d**2 * pi * fx * fy`` spread over the pixels by
the point-spread function, where ``I(angle) = I0 * cos(angle) ** m`` is the emission pattern (``m`` set by
the beam half-angle), ``d`` the distance and ``fx, fy`` the focal lengths in pixels. (Derivation: the flux
through the aperture, ``I / d**2 * pi D**2 / 4``, focused on one pixel of area ``a``, compared with the image
illuminance of a Lambertian surface, ``E * T / (4 N**2)``, with ``N = f / D``; the aperture cancels.)

The PSF is a Gaussian core integrated exactly over each pixel plus a Moffat halo (glare) that makes close or
bright LEDs light many more pixels, as on the real sensor. The footprint keeps the pixels where the LED
changes the log intensity by at least ``cutoff_log``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import erf

from .calibration import CameraCalibration
from .geometry import invert, transform_points


@dataclass(frozen=True)
class LedOpticsConfig:
    """LED emission and lens PSF.

    Attributes:
        luminous_intensity_cd: on-axis luminous intensity of one LED (candela).
        beam_half_angle_deg: angle at which the intensity falls to half.
        psf_sigma_px: standard deviation of the Gaussian PSF core in pixels.
        halo_fraction: share of the LED's flux in the glare halo.
        halo_radius_px: scale of the halo (Moffat alpha, beta = 1.5) in pixels.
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
    cutoff_log: float = 0.05
    box_cutoff_log: float = 0.1
    max_radius_px: int = 40
    near_m: float = 0.05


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
        Array of the same shape: Gaussian core integrated over the pixel area plus the halo sampled at
        the pixel centre.
    """
    s = cfg.psf_sigma_px * math.sqrt(2.0)
    gx = 0.5 * (erf((du + 0.5) / s) - erf((du - 0.5) / s))
    gy = 0.5 * (erf((dv + 0.5) / s) - erf((dv - 0.5) / s))
    a = cfg.halo_radius_px
    beta = 1.5
    halo = (beta - 1) / (math.pi * a * a) * (1 + (du * du + dv * dv) / (a * a)) ** (-beta)
    return (1 - cfg.halo_fraction) * gx * gy + cfg.halo_fraction * halo


def footprint(
    uv: np.ndarray, total_lux: float, scene_lux: np.ndarray, width: int, height: int,
    cfg: LedOpticsConfig, cutoff_log: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Pixels one LED lights and the illuminance it adds to each.

    Args:
        uv: (2,) sub-pixel LED centre (x column, y row).
        total_lux: scene-referred illuminance summed over all pixels (from :func:`image_leds`).
        scene_lux: (H*W,) scene illuminance per pixel (for the log-change cut-off).
        width, height: image size.
        cfg: optics parameters.
        cutoff_log: smallest kept log change (default ``cfg.cutoff_log``).

    Returns:
        ``(pix, lux)``: (K,) int64 flat pixel indices and (K,) float64 added illuminance, K may be 0.
    """
    cut = cfg.cutoff_log if cutoff_log is None else cutoff_log
    if total_lux <= 0 or not np.all(np.isfinite(uv)):
        return np.zeros(0, np.int64), np.zeros(0)
    # Radius where the halo alone still exceeds the cut-off against a dark scene floor.
    e_floor = max(float(np.min(scene_lux)) if scene_lux.size else 1.0, 1e-3)
    need = (math.exp(cut) - 1.0) * e_floor
    a = cfg.halo_radius_px
    peak_halo = cfg.halo_fraction * total_lux * 0.5 / (math.pi * a * a)
    r_halo = a * math.sqrt(max((peak_halo / need) ** (2 / 3) - 1, 0.0)) if peak_halo > need else 0.0
    r = int(min(cfg.max_radius_px, max(4.0 * cfg.psf_sigma_px + 2, r_halo + 1)))
    u, v = float(uv[0]), float(uv[1])
    x0, x1 = max(int(math.floor(u)) - r, 0), min(int(math.floor(u)) + r + 1, width - 1)
    y0, y1 = max(int(math.floor(v)) - r, 0), min(int(math.floor(v)) + r + 1, height - 1)
    if x1 < x0 or y1 < y0:
        return np.zeros(0, np.int64), np.zeros(0)
    xs = np.arange(x0, x1 + 1)
    ys = np.arange(y0, y1 + 1)
    XX, YY = np.meshgrid(xs, ys)
    w = total_lux * psf_weights(XX - u, YY - v, cfg)
    pix = (YY * width + XX).ravel()
    w = w.ravel()
    keep = np.log1p(w / scene_lux[pix]) >= cut
    return pix[keep].astype(np.int64), w[keep]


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
