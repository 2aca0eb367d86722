"""Fast moving sequences for the localization evaluation and tests (no rendering).

The MuJoCo scenarios (``configs/scenarios/``) render scene edges and frames but take minutes per simulated
second. This module writes the analytic static wall scene (4 LEDs on a 0.5 m board, evenly lit wall)
with the recorder moving along a hand-held trajectory of :mod:`evlc_sim.scene.trajectory` (``rotation``,
``translation-xyz``, ``translation-z``), through the real generator and writer
(:func:`evlc_sim.io.writer.write_sequence` with a ``trajectory``). The sequence's ``sequence.yaml`` records the
scenario as ``static`` plus an ``evaluate.moving`` note in ``gt/moving.json``; the localization reads the
motion type from that note only through its ``--warp`` argument, never from ground truth.

Run ``python -m evaluate.moving --kind rotation --sensitivity medium --duration 2 --out DIR``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


KINDS = ("rotation", "translation-xyz", "translation-z")

#: Milder motions than the trajectory defaults, so that the 4 LEDs stay in view of the 8 mm lens.
DEFAULT_OVERRIDES: dict[str, dict[str, Any]] = {
    "rotation": {"rotation_amplitude_deg": (8.0, 5.0, 10.0), "rotation_rate_hz": (0.5, 0.4, 0.6)},
    "translation-xyz": {"amplitude_m": (0.6, 0.3, 0.8)},
    "translation-z": {"start_distance_m": 8.0, "end_distance_m": 2.5},
}


def moving_trajectory(kind: str, cfg, overrides: dict[str, Any]):
    """The hand-held trajectory of ``kind`` in front of the analytic wall of ``cfg`` (a resolved config)."""
    from evlc_sim.synth.generator import wall_trajectory

    return wall_trajectory(kind, cfg, overrides)


def write_moving_sequence(out: str | Path, kind: str, sensitivity: str = "medium", lux: float = 1200.0,
                          duration_s: float = 2.0, seed: int = 0, *, overrides: dict[str, Any] | None = None,
                          progress: bool = False) -> dict[str, Any]:
    """Write one moving sequence (see the module docstring) and return the generator's summary."""
    from evlc_sim.errors import EvlcError
    from evlc_sim import resolve_config, write_sequence

    if kind not in KINDS:
        raise EvlcError(f"unknown kind {kind!r}; choose one of {', '.join(KINDS)}")
    ov = dict(DEFAULT_OVERRIDES[kind], **(overrides or {}))
    cfg = resolve_config("static", sensitivity, lux, duration_s, seed, overrides=["scene.backend=analytic"])
    s = write_sequence(cfg, out, overwrite=True, progress=progress, trajectory=moving_trajectory(kind, cfg, ov))
    (Path(out) / "gt" / "moving.json").write_text(json.dumps({"kind": kind, "trajectory": {
        k: list(v) if isinstance(v, tuple) else v for k, v in ov.items()}}, indent=1) + "\n")
    return s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evaluate.moving", description=__doc__.split("\n\n")[0])
    ap.add_argument("--kind", choices=KINDS, default="rotation")
    ap.add_argument("--sensitivity", choices=["low", "medium", "high"], default="medium")
    ap.add_argument("--lux", type=float, default=1200.0)
    ap.add_argument("--duration", type=float, default=2.0, metavar="S")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True, metavar="DIR")
    a = ap.parse_args(argv)
    s = write_moving_sequence(a.out, a.kind, a.sensitivity, a.lux, a.duration, a.seed, progress=True)
    print(f"wrote {a.out}: {s['events']:,} events ({s['event_rate_mev_s']:.3f} Mev/s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
