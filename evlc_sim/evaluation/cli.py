"""``evlc-sim evaluate``: the quick suite (optional) and the report, with the wall time of each stage."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..errors import EvlcError
from ..io.atomic import atomic_write_text


def run_evaluate(args: argparse.Namespace) -> int:
    """Run ``evlc-sim evaluate`` from parsed arguments; prints the report's path, claims and timings."""
    from .quick import quick_entries, select, write_suite
    from .report import evaluate_suite

    out = Path(args.out)
    t0 = time.perf_counter()
    if args.quick:
        if args.scale <= 0:
            raise EvlcError(f"--scale must be positive, got {args.scale}")
        suite = Path(args.suite) if args.suite else out / "suite"
        entries = select(quick_entries(args.scale), args.cells)
        write_suite(entries, suite, args.seed, progress=not args.quiet, errors=args.errors)
    elif args.suite is None:
        raise EvlcError("give a SUITE_DIR, or --quick to generate the quick suite")
    else:
        suite = Path(args.suite)
    t1 = time.perf_counter()
    cmd = "evlc-sim evaluate " + ((f"--quick --scale {args.scale:g} --seed {args.seed} "
                                  + (f"--cells '{args.cells}' " if args.cells else "")
                                  + (f"--errors {args.errors} " if args.errors else "")) if args.quick else f"{suite} ")
    header = f"Command: `{cmd}--out {out} --warp {args.warp} --gate {args.gate}`\n"
    r = evaluate_suite(suite, out, args.warp, args.gate, progress=not args.quiet, header=header)
    t2 = time.perf_counter()
    timing = f"generation {t1 - t0:.0f} s, evaluation {t2 - t1:.0f} s, total {t2 - t0:.0f} s"
    atomic_write_text(out / "report.md", (out / "report.md").read_text() + f"\nWall time: {timing}.\n")
    for c in r["claims"]:
        print(f"{({True: 'holds', False: 'FAILS', None: 'no data'})[c['holds']]:8s} {c['claim']} ({c['detail']})")
    print(f"wrote {out}/report.md and the tables (.md, .json, .png) beside it; {timing}")
    return 0
