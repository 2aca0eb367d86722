"""Suites: many sequences over the cells of a dataset table, each seeded from the suite seed and its name.

A suite config (``configs/suite/evlc.yaml`` is the E-VLC counterpart) lists cells, each a per-cell preset
``configs/scenarios/<motion>-<sensitivity>-<lux>.yaml`` with a number of sequences. The sequences are named
``<cell>-<NN>`` (``NN`` from 01) and each gets the seed :func:`evlc_sim.runner.unit_seed` (suite seed,
name), so adding, removing or filtering cells never changes another sequence. :func:`plan_suite` resolves
every sequence's config (with ``scale`` shortening every one and a ``cells`` filter);
:func:`run_suite` generates them through :mod:`evlc_sim.runner` (Dask, resumable), one unit per sequence.

Example::

    suite = load_suite("evlc")
    plan = plan_suite(suite, scale=0.02, cells="static-*,rotation-high-1200")
    results = run_suite(suite, "out/", scale=0.02, cells="static-*", options=RunOptions(workers=2))
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass
from pathlib import Path

from ..config import configs_dir, from_dict, load_yaml, to_dict, write_yaml
from ..errors import EvlcError
from ..runner import RunOptions, Unit, UnitResult, run_units, unit_seed
from .config import SequenceConfig, resolve_config

SUITE_FILE = "suite.yaml"  # OUT/suite.yaml: the suite, scale and filter of the last run into OUT


@dataclass(frozen=True)
class CellEntry:
    """One cell of a suite.

    Attributes:
        cell: name of the per-cell preset ``configs/scenarios/<cell>.yaml`` (e.g. ``static-low-600``).
        sequences: how many sequences of the cell.
        duration_s: length of each sequence before ``scale``, seconds (default: the preset's, which is the
            paper's mean duration for the cell).
    """

    cell: str
    sequences: int = 1
    duration_s: float | None = None

    def __post_init__(self) -> None:
        if self.sequences < 1:
            raise ValueError(f"cell {self.cell}: sequences must be at least 1, got {self.sequences}")
        if self.duration_s is not None and self.duration_s <= 0:
            raise ValueError(f"cell {self.cell}: duration_s must be positive, got {self.duration_s}")


@dataclass(frozen=True)
class SuiteConfig:
    """A suite of sequences.

    Attributes:
        name: the suite's name (a label).
        seed: the suite seed; each sequence's seed is derived from it and the sequence's name.
        cells: the cells and their sequence counts (unique cell names).
        overrides: ``key.sub=value`` settings applied to every sequence (as ``evlc-sim generate --set``).
        raw: also write Prophesee EVT 3.0 events (``prophesee0/events.raw``) in every sequence.
    """

    name: str = "suite"
    seed: int = 0
    cells: tuple[CellEntry, ...] = ()
    overrides: tuple[str, ...] = ()
    raw: bool = False

    def __post_init__(self) -> None:
        names = [c.cell for c in self.cells]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"cells listed twice: {', '.join(dup)}")


@dataclass(frozen=True)
class SuiteSequence:
    """One planned sequence of a suite: its name, cell and fully resolved config (seed included)."""

    name: str
    cell: str
    config: SequenceConfig


def load_suite(path_or_name: str | Path) -> SuiteConfig:
    """Load a suite config from a YAML file, or a shipped one by name (``evlc``: ``configs/suite/evlc.yaml``).

    Raises:
        EvlcError: if the file is missing or holds unknown keys or bad values.
    """
    path = Path(path_or_name)
    if not path.is_file() and path.suffix == "" and "/" not in str(path_or_name):
        shipped = configs_dir() / "suite" / f"{path_or_name}.yaml"
        if not shipped.is_file():
            have = sorted(p.stem for p in (configs_dir() / "suite").glob("*.yaml"))
            raise EvlcError(f"no suite file {path_or_name!r} and no shipped suite of that name; shipped: "
                            f"{', '.join(have)}")
        path = shipped
    return from_dict(SuiteConfig, load_yaml(path))


def available_cells() -> list[str]:
    """The per-cell presets (``configs/scenarios/<motion>-<sensitivity>-<lux>.yaml``)."""
    return sorted(p.stem for p in (configs_dir() / "scenarios").glob("*.yaml") if p.stem.rsplit("-", 1)[-1].isdigit())


def select_cells(suite: SuiteConfig, cells: str | None) -> tuple[CellEntry, ...]:
    """The suite's cells matching ``cells``, comma-separated shell patterns (``static-*,rotation-high-1200``).

    Raises:
        EvlcError: if a pattern matches no cell of the suite.
    """
    if not cells:
        return suite.cells
    patterns = [p.strip() for p in cells.split(",") if p.strip()]
    names = [c.cell for c in suite.cells]
    for p in patterns:
        if not fnmatch.filter(names, p):
            raise EvlcError(f"--cells pattern {p!r} matches no cell of suite {suite.name!r}; its cells: "
                            f"{', '.join(names)}")
    return tuple(c for c in suite.cells if any(fnmatch.fnmatchcase(c.cell, p) for p in patterns))


def plan_suite(suite: SuiteConfig, scale: float = 1.0, cells: str | None = None) -> list[SuiteSequence]:
    """Resolve every sequence of the suite (after the ``cells`` filter), each ``scale`` times its length.

    Raises:
        EvlcError: for a non-positive scale, a cell without a preset, or a bad override.
    """
    if not scale > 0:
        raise EvlcError(f"--scale must be positive, got {scale}")
    have = set(available_cells())
    plan = []
    for entry in select_cells(suite, cells):
        if entry.cell not in have:
            raise EvlcError(f"suite {suite.name!r}: no preset configs/scenarios/{entry.cell}.yaml; cells: "
                            f"{', '.join(sorted(have))}")
        preset_path = configs_dir() / "scenarios" / f"{entry.cell}.yaml"
        base_s = entry.duration_s if entry.duration_s is not None else load_yaml(preset_path).get("duration_s")
        for i in range(entry.sequences):
            name = f"{entry.cell}-{i + 1:02d}"
            dur = round(float(base_s) * scale, 6) if base_s is not None else None
            cfg = resolve_config(config_file=preset_path, duration_s=dur, seed=unit_seed(suite.seed, name),
                                 overrides=list(suite.overrides))
            plan.append(SuiteSequence(name, entry.cell, cfg))
    return plan


def generate_unit(cfg: SequenceConfig, raw: bool, out_dir: Path) -> dict:
    """A runner unit: generate ``cfg`` into the new folder ``out_dir``; a small summary of it."""
    from ..io.writer import write_sequence

    s = write_sequence(cfg, out_dir, raw=raw)
    return {"events": s["events"], "duration_s": s["duration_s"], "event_rate_mev_s": s["event_rate_mev_s"],
            "frames": s["frames"], "annotation_boxes": s["annotation_boxes"], "seed": cfg.seed}


def suite_units(plan: list[SuiteSequence], raw: bool = False) -> list[Unit]:
    """One runner unit per planned sequence (stamped with its resolved config; cost = its duration)."""
    return [Unit(s.name, generate_unit, (s.config, raw), config={"sequence": s.config, "raw": raw},
                 cost=s.config.duration_s) for s in plan]


def run_suite(suite: SuiteConfig, out: str | Path, scale: float = 1.0, cells: str | None = None,
              options: RunOptions = RunOptions(), *, client=None) -> list[UnitResult]:
    """Generate the suite's sequences into ``out/<name>/`` on Dask (see :func:`evlc_sim.runner.run_units`).

    Completed sequences whose config is unchanged are skipped; ``out/suite.yaml`` records the suite, the
    scale, the filter and the sequences of this run.
    """
    plan = plan_suite(suite, scale, cells)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise EvlcError(f"output {out} exists and is not a folder; choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    write_yaml(out / SUITE_FILE, {"suite": to_dict(suite), "scale": scale, "cells": cells,
                                  "sequences": [{"name": s.name, "cell": s.cell, "seed": s.config.seed,
                                                 "duration_s": s.config.duration_s} for s in plan]})
    return run_units(suite_units(plan, suite.raw), out, options, client=client)
