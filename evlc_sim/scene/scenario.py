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
from typing import Literal, get_args

from ..errors import EvlcError
from .base import Scene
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
        texture_contrast: scale of the log contrast of the scene's textures and material colours (marker
            prints, floor tiles, posters, boxes) towards their brightest value (:func:`evlc_sim.scene.mujoco.scale_texture_contrast`);
            1 keeps the MJCF's colours. The rate calibration (``configs/calibration/``) sets it per scene.
        surface_contrast: the same scale for the room surfaces only (floor tiles, walls, trim, posters, doors,
            boxes, tables), the printed boards and the LED hardware keeping their reflectances
            (:data:`evlc_sim.scene.mujoco.MARKER_MATERIALS`); applied before ``texture_contrast``. The rotation
            scenario sets it (docs/model.md, "Room surfaces").
    """

    name: str = ""
    backend: Literal["mujoco", "analytic"] = "mujoco"
    texture_contrast: float = 1.0
    surface_contrast: float = 1.0

    def __post_init__(self) -> None:
        if not 0 < self.texture_contrast <= 10:
            raise ValueError(f"texture_contrast must be in (0, 10], got {self.texture_contrast}")
        if not 0 < self.surface_contrast <= 10:
            raise ValueError(f"surface_contrast must be in (0, 10], got {self.surface_contrast}")


def build_scene(scenario: str, cfg: SceneConfig, static: StaticSceneConfig, lux: float, num_bits: int) -> Scene:
    """The scene object of a sequence (a :class:`~evlc_sim.scene.mujoco.MujocoScene` or the analytic wall)."""
    if cfg.backend == "analytic":
        if scenario != "static":
            raise EvlcError(f"scene.backend 'analytic' only supports the static scenario, not {scenario!r}; "
                            "use scene.backend=mujoco")
        return StaticWallScene(static, lux, num_bits)
    from .mujoco import MujocoScene

    return MujocoScene(cfg.name or DEFAULT_SCENES[scenario], num_bits, cfg.texture_contrast, cfg.surface_contrast)
