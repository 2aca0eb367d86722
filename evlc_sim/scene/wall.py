"""The analytic scene: a flat wall with a board and 4 corner LEDs, evenly lit at ``lux`` (no rendering).

It implements :class:`evlc_sim.scene.base.Scene` and computes the scene-referred illuminance of every
event-camera pixel and the (empty) occlusion test itself; fast LED-only studies use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import look_at
from .base import LedSpec, led_id_table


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

    name = "analytic_wall"
    rendered = False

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

    def tripod_pose(self, static: StaticSceneConfig | None = None) -> np.ndarray:
        """(4, 4) world-from-event-camera pose of the tripod (this scene's own ``StaticSceneConfig``)."""
        return self.camera_pose()

    def boards(self) -> dict[str, dict]:
        """No printed boards are modelled on the analytic wall."""
        return {}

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
