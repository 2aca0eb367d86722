"""The quick suite of ``evlc-sim evaluate --quick``: a few short sequences of the cells the paper's tables need.

* the detection table's 18 cells (translation-z, translation-xyz, rotation x high, medium, low x 1200,
  600 lx) as analytic-wall moving sequences (:mod:`evlc_sim.synth.moving`: LEDs, noise and readout on the
  hand-held trajectory, no rendering, no scene edges, no frames), so they take seconds each;
* the static cells (3 sensitivities x 600, 1200, 30 000 lx, ``configs/scenarios/static-*.yaml``) rendered
  with MuJoCo (scene events and frames for the event-rate figure and the ArUco baseline), plus the low
  sensitivity at 8 and 14 m for the effective-distance figure;
* the rotation cells at 1200 lx rendered (frames for the events-versus-frames table) and the dynamic cells
  at 1200 lx rendered (scene events for the event-rate figure), the shortest of all: rendering the busy
  high-sensitivity scenes costs minutes per simulated second.

Every sequence's seed is :func:`evlc_sim.runner.unit_seed` of the suite seed and the sequence's name (as
in ``evlc-sim suite``), so adding sequences does not change the others. ``evlc-sim evaluate SUITE_DIR`` also
takes a suite written by ``evlc-sim suite`` (every folder with a ``sequence.yaml``).
"""

from __future__ import annotations

import fnmatch
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import configs_dir
from ..errors import EvlcError
from ..runner import unit_seed
from .paper import Cell

SENSITIVITIES = ("high", "medium", "low")


@dataclass(frozen=True)
class SuiteEntry:
    """One sequence of a suite.

    Attributes:
        cell: its motion x sensitivity x lux cell.
        duration_s: its length.
        rendered: True: the MuJoCo scenario ``configs/scenarios/<motion>-<sensitivity>-<lux>.yaml``;
            False: the analytic wall (static) or the analytic wall on the cell's hand-held trajectory.
        overrides: ``key=value`` config overrides (e.g. ``static.distance_m=8``).
        tag: suffix of the name (e.g. ``8m``).
    """

    cell: Cell
    duration_s: float
    rendered: bool
    overrides: tuple[str, ...] = field(default_factory=tuple)
    tag: str = ""

    @property
    def name(self) -> str:
        return self.cell.name + (f"-{self.tag}" if self.tag else "")


def quick_entries(scale: float = 1.0) -> list[SuiteEntry]:
    """The quick suite (see the module docstring); ``scale`` multiplies every duration."""
    out: list[SuiteEntry] = []
    for motion in ("translation-z", "translation-xyz", "rotation"):
        for s in SENSITIVITIES:
            for lux in (1200.0, 600.0):
                out.append(SuiteEntry(Cell(motion, s, lux), 0.3 * scale, False))
    for s in SENSITIVITIES:
        for lux in (600.0, 1200.0, 30000.0):
            out.append(SuiteEntry(Cell("static", s, lux), 0.2 * scale, True))
    for lux in (600.0, 1200.0, 30000.0):
        for d in (8, 14):
            out.append(SuiteEntry(Cell("static", "low", lux), 0.2 * scale, True, (f"static.distance_m={d}",),
                                  f"{d}m"))
    for motion in ("rotation", "dynamic"):
        for s in SENSITIVITIES:
            out.append(SuiteEntry(Cell(motion, s, 1200.0), 0.1 * scale, True, tag="rendered"))
    return out


def select(entries: list[SuiteEntry], cells: str | None) -> list[SuiteEntry]:
    """The entries whose names match one of the comma-separated names or shell patterns of ``cells``.

    Raises:
        EvlcError: if a pattern matches no entry (the message lists the names).
    """
    if not cells:
        return entries
    pats = [c.strip() for c in cells.split(",") if c.strip()]
    for p in pats:
        if not any(fnmatch.fnmatchcase(e.name, p) for e in entries):
            raise EvlcError(f"--cells: {p!r} matches no quick-suite sequence; the names are "
                            f"{', '.join(e.name for e in entries)}")
    return [e for e in entries if any(fnmatch.fnmatchcase(e.name, p) for p in pats)]


def write_entry(entry: SuiteEntry, folder: Path, suite_seed: int = 0, progress: bool = False,
                errors: str | None = None) -> dict[str, Any]:
    """Generate one suite sequence into ``folder / entry.name`` with the error profile ``errors`` of
    ``configs/errors/`` (default ``realistic``, as the paper's cells: the quick suite stands for the recordings,
    on the analytic wall too); returns the writer's summary."""
    from ..io.writer import write_sequence
    from ..synth.config import resolve_config
    from ..synth.moving import write_moving_sequence

    out = folder / entry.name
    seed = unit_seed(suite_seed, entry.name)
    c = entry.cell
    over = list(entry.overrides) + [f"errors.profile={errors or 'realistic'}"]
    if not entry.rendered and c.motion != "static":
        return write_moving_sequence(out, c.motion, c.sensitivity, c.lux, entry.duration_s, seed,
                                     config_overrides=over, progress=progress)
    cfg_file = None
    if entry.rendered:
        cfg_file = configs_dir() / "scenarios" / f"{c.motion}-{c.sensitivity}-{c.lux:g}.yaml"
    else:
        over.append("scene.backend=analytic")
    cfg = resolve_config(c.motion, c.sensitivity, c.lux, entry.duration_s, seed, cfg_file, over)
    return write_sequence(cfg, out, overwrite=True, progress=progress)


def write_suite(entries: list[SuiteEntry], folder: str | Path, suite_seed: int = 0,
                progress: bool = True, errors: str | None = None) -> dict[str, Any]:
    """Generate ``entries`` into ``folder`` one after the other; returns names and wall times."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    done: list[dict[str, Any]] = []
    for i, e in enumerate(entries):
        t0 = time.perf_counter()
        if progress:
            print(f"[{i + 1}/{len(entries)}] generating {e.name} ({e.duration_s:g} s, "
                  f"{'rendered' if e.rendered else 'analytic'}) ...", flush=True)
        s = write_entry(e, folder, suite_seed, errors=errors)
        done.append({"name": e.name, "events": s["events"], "wall_s": time.perf_counter() - t0})
    return {"folder": str(folder), "sequences": done}
