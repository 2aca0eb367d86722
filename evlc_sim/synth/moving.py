"""Fast moving sequences (no rendering): the analytic static wall scene (4 LEDs on a 0.5 m board, evenly
lit wall) with the recorder moving along a hand-held trajectory of :mod:`evlc_sim.scene.trajectory`
(``rotation``, ``translation-xyz``, ``translation-z``), through the real generator and writer
(:func:`evlc_sim.io.writer.write_sequence` with a ``trajectory``).

The MuJoCo scenarios (``configs/scenarios/``) render scene edges and frames but take minutes per simulated
second. The sequence's ``sequence.yaml`` records the scenario as ``static`` plus the motion in
``gt/moving.json``; the localization reads the motion type from that note only through its ``warp``
argument, never from ground truth. Used by ``python -m evaluate.moving`` and the quick suite of
``evlc-sim evaluate --quick``.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..calibration import default_calibration
from ..scene.trajectory import Trajectory, TrajectoryConfig, make_trajectory
from .config import SequenceConfig

KINDS = ("rotation", "translation-xyz", "translation-z")

#: Milder motions than the trajectory defaults, so that the 4 LEDs stay in view of the 8 mm lens.
DEFAULT_OVERRIDES: dict[str, dict[str, Any]] = {
    "rotation": {"rotation_amplitude_deg": (8.0, 5.0, 10.0), "rotation_rate_hz": (0.5, 0.4, 0.6)},
    "translation-xyz": {"amplitude_m": (0.6, 0.3, 0.8)},
    "translation-z": {"start_distance_m": 8.0, "end_distance_m": 2.5},
}


def wall_trajectory(kind: str, cfg: SequenceConfig, overrides: dict[str, Any] | None = None) -> Trajectory:
    """A hand-held trajectory of ``kind`` in front of the analytic wall of ``cfg`` (a resolved config).

    The trajectory looks at the board centre from ``cfg.static.distance_m``; ``overrides`` replace fields
    of :class:`~evlc_sim.scene.trajectory.TrajectoryConfig`. Its draws come from the generator's own
    trajectory stream (child 5 of the seed), so a kind keeps its draws. Pass it to
    :class:`~evlc_sim.synth.generator.SequenceGenerator` (or ``write_sequence(..., trajectory=...)``).
    """
    sc = cfg.static
    tcfg = replace(TrajectoryConfig(), kind=kind, target_m=tuple(sc.board_center_m), distance_m=sc.distance_m,
                   **(overrides or {}))
    rng = np.random.default_rng(np.random.SeedSequence(cfg.seed).spawn(6)[5])
    body_from_cam = default_calibration(cfg.calibration).event.body_from_cam
    return make_trajectory(tcfg, cfg.duration_s, rng, body_from_cam)


def write_moving_sequence(out: str | Path, kind: str, sensitivity: str = "medium", lux: float = 1200.0,
                          duration_s: float = 2.0, seed: int = 0, *, overrides: dict[str, Any] | None = None,
                          config_overrides: list[str] | None = None, progress: bool = False) -> dict[str, Any]:
    """Write one moving sequence (see the module docstring) and return the generator's summary.

    ``overrides`` change the trajectory; ``config_overrides`` are ``key=value`` config overrides (e.g.
    ``errors.profile=realistic``).
    """
    from ..errors import EvlcError
    from ..io.writer import write_sequence
    from .config import resolve_config

    if kind not in KINDS:
        raise EvlcError(f"unknown kind {kind!r}; choose one of {', '.join(KINDS)}")
    ov = dict(DEFAULT_OVERRIDES[kind], **(overrides or {}))
    cfg = resolve_config("static", sensitivity, lux, duration_s, seed, overrides=["scene.backend=analytic", *(config_overrides or [])])
    s = write_sequence(cfg, out, overwrite=True, progress=progress, trajectory=wall_trajectory(kind, cfg, ov))
    (Path(out) / "gt" / "moving.json").write_text(json.dumps({"kind": kind, "trajectory": {
        k: list(v) if isinstance(v, tuple) else v for k, v in ov.items()}}, indent=1) + "\n")
    return s
