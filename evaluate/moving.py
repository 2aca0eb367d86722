"""Fast moving sequences for the localization evaluation and tests (no rendering).

The MuJoCo scenarios (``configs/scenarios/``) render scene edges and frames but take minutes per simulated
second. This module writes the analytic static wall scene (4 LEDs on a 0.5 m board, evenly lit wall)
with the recorder moving along a hand-held trajectory of :mod:`evlc_sim.scene.trajectory` (``rotation``,
``translation-xyz``, ``translation-z``), through the real generator and writer
(:func:`evlc_sim.io.writer.write_sequence` with a ``trajectory``). The sequence's ``sequence.yaml`` records the
scenario as ``static`` plus the motion in ``gt/moving.json``; the localization reads the
motion type from that note only through its ``--warp`` argument, never from ground truth.

Run ``python -m evaluate.moving --kind rotation --sensitivity medium --duration 2 --out DIR``.
"""

from __future__ import annotations

import argparse

from evlc_sim.synth.moving import KINDS, write_moving_sequence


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
