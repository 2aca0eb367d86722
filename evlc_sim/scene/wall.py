"""Scenes: where the LEDs are and how bright the rest of the world looks to each pixel.

A scene gives the LED set (ID, microcontroller, position, emission axis), the scene-referred
illuminance seen by every event-camera pixel from a camera pose, and an occlusion test. The static wall
scene here is analytic (a flat wall with a board, evenly lit at ``lux``); MuJoCo scenes implement the same
interface with rendering and depth tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import look_at

N_MCUS = 8
LEDS_PER_MCU = 5


def led_id_table(num_bits: int, n: int = N_MCUS * LEDS_PER_MCU) -> np.ndarray:
    """The project's fixed table of ``n`` distinct LED IDs for a word length (an odd-multiplier bijection)."""
    mask = (1 << num_bits) - 1
    k = np.arange(n, dtype=np.int64)
    return ((k * 0x9E37 + 0x1235) & mask).astype(np.int64)


@dataclass(frozen=True)
class LedSpec:
    """One LED marker: ``led_id``, microcontroller ``mcu``, world ``position`` (m) and emission ``normal``."""

    led_id: int
    mcu: int
    position: tuple[float, float, float]
    normal: tuple[float, float, float]


@dataclass(frozen=True)
class StaticSceneConfig:
    """The static scenario: 4 LEDs at the corners of a board on a wall, the recorder on a tripod.

    Attributes:
        board_size_m: side of the square board carrying the corner LEDs.
        board_center_m: centre of the board on the wall (the wall is the plane y = 0, facing +y).
        distance_m: distance from the board centre to the event camera.
        azimuth_deg: horizontal viewing angle from the wall normal.
        elevation_deg: vertical viewing angle (positive = camera above the board).
        wall_albedo: reflectance of the wall (scene illuminance = lux * albedo).
        target_site: MuJoCo scenes: the site the tripod camera looks at (its z axis is the board normal
            from which ``azimuth_deg`` and ``elevation_deg`` are measured).
    """

    board_size_m: float = 0.5
    board_center_m: tuple[float, float, float] = (0.0, 0.0, 1.5)
    distance_m: float = 3.0
    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0
    wall_albedo: float = 0.6
    target_site: str = "aprilgrid_center"


class StaticWallScene:
    """Analytic scene of :class:`StaticSceneConfig`; LEDs on MCU 0 with IDs from :func:`led_id_table`."""

    def __init__(self, cfg: StaticSceneConfig, lux: float, num_bits: int) -> None:
        self.cfg = cfg
        self.lux = lux
        ids = led_id_table(num_bits)
        c = np.asarray(cfg.board_center_m)
        h = cfg.board_size_m / 2
        corners = [c + np.array([sx * h, 0.0, sz * h]) for sx, sz in ((-1, 1), (1, 1), (1, -1), (-1, -1))]
        self.leds = [LedSpec(int(ids[k]), 0, tuple(map(float, p)), (0.0, 1.0, 0.0)) for k, p in enumerate(corners)]

    def camera_pose(self) -> np.ndarray:
        """(4, 4) world-from-event-camera pose of the tripod."""
        az, el = np.radians(self.cfg.azimuth_deg), np.radians(self.cfg.elevation_deg)
        c = np.asarray(self.cfg.board_center_m)
        d = self.cfg.distance_m
        eye = c + d * np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)])
        return look_at(eye, c)

    def scene_lux(self, T_world_cam: np.ndarray, width: int, height: int) -> np.ndarray:
        """(H*W,) scene-referred illuminance per pixel: the evenly lit wall."""
        return np.full(width * height, self.lux * self.cfg.wall_albedo, dtype=np.float64)

    def occluded(self, positions_w: np.ndarray, T_world_cam: np.ndarray) -> np.ndarray:
        """(N,) bool: nothing occludes the wall LEDs in this scene."""
        return np.zeros(len(positions_w), dtype=bool)

    @property
    def positions(self) -> np.ndarray:
        return np.array([l.position for l in self.leds])

    @property
    def normals(self) -> np.ndarray:
        return np.array([l.normal for l in self.leds])
