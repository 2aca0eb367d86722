"""What every scene provides: its LED markers and the :class:`Scene` protocol.

A scene gives the LED set (ID, microcontroller, position, emission axis), a tripod pose for the static
scenario, its printed boards (ground truth), and whether it is rendered. The analytic wall
(:mod:`evlc_sim.scene.wall`) computes the scene illuminance and occlusion itself; MuJoCo scenes
(:mod:`evlc_sim.scene.mujoco`) render them (colour and depth) through a camera renderer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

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


class Scene(Protocol):
    """The interface the generator uses; :class:`~evlc_sim.scene.wall.StaticWallScene` and
    :class:`~evlc_sim.scene.mujoco.MujocoScene` implement it.

    Attributes:
        name: the scene's name (``gt/scene.json``).
        rendered: True for a rendered scene (scene-edge events and frames come from a renderer); False for
            an analytic one, which provides ``scene_lux(T_world_cam, width, height)`` and
            ``occluded(positions_w, T_world_cam)`` itself.
        leds: the LED markers, in ID-table order.
    """

    name: str
    rendered: bool
    leds: list[LedSpec]

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) float64 LED positions in world metres."""
        ...

    @property
    def normals(self) -> np.ndarray:
        """(N, 3) float64 unit emission axes."""
        ...

    def tripod_pose(self, static: Any) -> np.ndarray:
        """(4, 4) world-from-event-camera pose of the static scenario's tripod (a ``StaticSceneConfig``)."""
        ...

    def boards(self) -> dict[str, dict[str, Any]]:
        """Ground truth of the printed boards in the scene (``gt/scene.json``'s ``boards``), by body name."""
        ...
