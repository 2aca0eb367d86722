"""The E-VLC paper's published numbers, kept as data (``paper_values.yaml``) with their table and row names.

The motion names are the simulator's (``static``, ``translation-z``, ``translation-xyz``, ``rotation``,
``dynamic``); the paper's dataset table has one ``translation`` row for both translation kinds.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from ..errors import EvlcError

MOTIONS: tuple[str, ...] = ("static", "translation-z", "translation-xyz", "rotation", "dynamic")
SENSITIVITIES: tuple[str, ...] = ("high", "medium", "low")


@dataclass(frozen=True)
class Cell:
    """One cell of the paper's design: motion x sensitivity x scene illuminance.

    Attributes:
        motion: one of :data:`MOTIONS`.
        sensitivity: "low", "medium" or "high".
        lux: scene illuminance in lux.
    """

    motion: str
    sensitivity: str
    lux: float

    @property
    def name(self) -> str:
        return f"{self.motion}-{self.sensitivity}-{self.lux:g}"

    @property
    def dataset_motion(self) -> str:
        """The motion's row name in the paper's dataset table (translation kinds share one)."""
        return "translation" if self.motion.startswith("translation") else self.motion

    @staticmethod
    def parse(text: str) -> Cell:
        """``motion/sensitivity/lux``, e.g. ``rotation/high/1200``."""
        parts = text.split("/")
        if len(parts) != 3 or parts[0] not in MOTIONS or parts[1] not in SENSITIVITIES:
            raise EvlcError(f"cell {text!r}: write it as MOTION/SENSITIVITY/LUX with MOTION one of "
                            f"{', '.join(MOTIONS)} and SENSITIVITY one of {', '.join(SENSITIVITIES)}, "
                            "e.g. rotation/high/1200")
        try:
            return Cell(parts[0], parts[1], float(parts[2]))
        except ValueError:
            raise EvlcError(f"cell {text!r}: lux {parts[2]!r} is not a number") from None


def cell_of(seq) -> Cell | None:
    """The cell of a synthetic sequence (``sequence.yaml``; the motion of an analytic-wall moving sequence
    from ``gt/moving.json``), or None for a real one."""
    cfg = (seq.meta or {}).get("config") or {}
    if not cfg.get("scenario"):
        return None
    motion = str(cfg["scenario"])
    moving = Path(seq.path) / "gt" / "moving.json"
    if moving.is_file():
        motion = str(json.loads(moving.read_text()).get("kind", motion))
    if motion not in MOTIONS:
        return None
    return Cell(motion, str(cfg.get("sensitivity", "medium")), float(cfg.get("lux", 1200.0)))


@lru_cache(maxsize=1)
def paper_values() -> dict[str, Any]:
    """The whole data file (tables ``dataset``, ``events_vs_frames``, ``detection``; ``figures``)."""
    text = resources.files("evlc_sim.evaluation").joinpath("paper_values.yaml").read_text()
    return yaml.safe_load(text)


def dataset_row(motion: str, sensitivity: str) -> dict[str, Any] | None:
    """The dataset-table row (tab:dataset) of a motion and sensitivity, with its event rate in Mev/s."""
    m = "translation" if motion.startswith("translation") else motion
    for r in paper_values()["dataset"]["rows"]:
        if r["motion"] == m and r["sensitivity"] == sensitivity:
            return dict(r, event_rate_mev_s=r["events"] / r["duration_s"] / 1e6)
    return None


def detection_value(motion: str, method: str, sensitivity: str, lux: float) -> dict[str, Any] | None:
    """The detection-table entry (tab:detection): ``{"dr", "pose_m"}`` (None where the paper has none)."""
    for r in paper_values()["detection"]["rows"]:
        if (r["motion"], r["method"], r["sensitivity"]) == (motion, method, sensitivity) and r["lux"] == lux:
            return r
    return None


def events_vs_frames_rows(sensitivity: str) -> dict[str, dict[str, Any]]:
    """tab:arucoVsEvent rows of a sensitivity: ``{"event": row, "frame": row}``."""
    return {r["source"]: r for r in paper_values()["events_vs_frames"]["rows"] if r["sensitivity"] == sensitivity}
