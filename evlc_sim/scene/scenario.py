"""Scenarios: which scene, where the recorder is, how it moves.

The paper's four motion types (Sec. 3.2) map to scenes and trajectories:

| scenario | scene (``scenes/``) | recorder |
|---|---|---|
| ``static`` | ``wall_markers`` | tripod at ``static.distance_m`` from the AprilGrid board, at an angle |
| ``translation-z`` | ``wall_markers`` | walking along the optic axis towards the wall, about 15 m -> 2 m |
| ``translation-xyz`` | ``wall_markers`` | walking parallel to the wall and up/down, facing the markers |
| ``rotation`` | ``floor_markers`` | standing 2-3 m from floor markers, rotating about the camera centre |
| ``dynamic`` | ``objects`` | free walk among boxes and tables carrying 35 LEDs |

Trajectories come from :func:`evlc_sim.scene.trajectory.make_trajectory` with the geometry anchors set in the
scenario YAMLs (``configs/scenarios/``) from the scene geometry documented in ``scenes/README.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from ..errors import EvlcError
from ..geometry import look_at
from .wall import StaticSceneConfig, StaticWallScene

Scenario = Literal["static", "translation-z", "translation-xyz", "rotation", "dynamic"]
SCENARIOS: tuple[str, ...] = get_args(Scenario)
#: The scene each scenario uses by default.
DEFAULT_SCENES = {"static": "wall_markers", "translation-z": "wall_markers", "translation-xyz": "wall_markers",
                  "rotation": "floor_markers", "dynamic": "objects"}


@dataclass(frozen=True)
class SceneConfig:
    """The world of a sequence.

    Attributes:
        name: a shipped scene (``wall_markers``, ``floor_markers``, ``objects``) or a path to an MJCF
            file; empty takes the scenario's default scene.
        backend: ``"mujoco"`` (rendered scene, scene-edge events, frames) or ``"analytic"`` (the flat,
            evenly lit wall of :class:`evlc_sim.scene.wall.StaticWallScene`: static scenario only, no
            rendering, no frames; fast LED-only studies).
    """

    name: str = ""
    backend: Literal["mujoco", "analytic"] = "mujoco"


def build_scene(scenario: str, cfg: SceneConfig, static: StaticSceneConfig, lux: float, num_bits: int):
    """The scene object of a sequence (a :class:`~evlc_sim.scene.mujoco.MujocoScene` or the analytic wall)."""
    if cfg.backend == "analytic":
        if scenario != "static":
            raise EvlcError(f"scene.backend 'analytic' only supports the static scenario, not {scenario!r}; "
                            "use scene.backend=mujoco")
        return StaticWallScene(static, lux, num_bits)
    from .mujoco import MujocoScene

    return MujocoScene(cfg.name or DEFAULT_SCENES[scenario], num_bits)


def tripod_pose(scene: Any, static: StaticSceneConfig) -> np.ndarray:
    """(4, 4) world-from-event-camera pose of the tripod of the static scenario.

    The camera looks at the target site from ``distance_m`` along the target's normal (its z axis)
    turned by ``azimuth_deg`` about the world vertical and raised by ``elevation_deg``.
    """
    if isinstance(scene, StaticWallScene):
        return scene.camera_pose()
    T = scene.site_pose(static.target_site)
    c, n = T[:3, 3], T[:3, 2]
    az, el = np.radians(static.azimuth_deg), np.radians(static.elevation_deg)
    Rz = np.array([[np.cos(az), -np.sin(az), 0.0], [np.sin(az), np.cos(az), 0.0], [0.0, 0.0, 1.0]])
    h = Rz @ n
    h[2] = 0.0
    if np.linalg.norm(h) < 1e-9:
        raise EvlcError(f"static: the target site {static.target_site!r} faces up or down; use a wall target")
    h /= np.linalg.norm(h)
    eye = c + static.distance_m * (np.cos(el) * h + np.sin(el) * np.array([0.0, 0.0, 1.0]))
    return look_at(eye, c)


def body_twist(trajectory: Any, t_us: float) -> np.ndarray:
    """(6,) body twist [w (world, rad/s), v (world, m/s)] at ``t_us``: analytic when the trajectory has it."""
    if getattr(trajectory, "is_static", False):
        return np.zeros(6)
    tw = getattr(trajectory, "twist", None)
    if tw is not None:
        return np.asarray(tw(np.array([t_us], dtype=np.float64)))[0]
    # Central difference of the poses (stand-ins without an analytic twist).
    h = 50.0
    T0, T1 = trajectory.pose(np.array([t_us - h, t_us + h]))
    v = (T1[:3, 3] - T0[:3, 3]) / (2 * h * 1e-6)
    dR = T1[:3, :3] @ T0[:3, :3].T
    ang = np.arccos(np.clip((np.trace(dR) - 1) / 2, -1.0, 1.0))
    axis = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])
    s = np.linalg.norm(axis)
    w = axis / s * ang / (2 * h * 1e-6) if s > 1e-12 else np.zeros(3)
    return np.concatenate([w, v])
