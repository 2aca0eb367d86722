"""Event rates by source of the paper's cells, synthesised in memory, and the rates of recorded sequences.

:func:`synthetic_rates` runs the generator over one cell's shipped config (``configs/scenarios/
<motion>-<sensitivity>-<lux>.yaml`` when there is one, else the scenario and sensitivity presets) for a
short time and counts its events by ground-truth source, window by window, without writing anything; the
frame camera is off (it draws from its own generator, so the events are those of the full config).
:func:`recorded_rate` streams the events of a recorded (or written synthetic) sequence through
:func:`evlc_sim.io.source.open_events` and gives their mean rate. :func:`paper_rate` is the paper's per-cell
mean (events / duration of the dataset table's row).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from types import MappingProxyType

from ..config import configs_dir
from ..errors import EvlcError
from ..events import SOURCE_SCENE
from ..io import layout
from ..io.source import open_events
from .paper import Cell, dataset_row

#: The cells of the paper's dataset table at 1200 lux that the calibration fits (translation: the Z kind).
PAPER_CELLS: tuple[Cell, ...] = tuple(Cell(m, s, 1200.0) for m in ("static", "translation-z", "rotation", "dynamic")
                                      for s in ("low", "medium", "high"))

#: Shortest run per motion (s) of every synthetic rate compared with the paper's, by the fit of
#: ``evlc-sim calibrate`` and by ``python -m evaluate.rates`` alike: the shipped rotation moves for 0.68 s and
#: holds for 0.32 s (``configs/scenarios/rotation.yaml``), so its rate over a moment of a shift or a hold is
#: not the sequence's, and it is taken over one whole move-and-hold cycle.
MOTION_DURATION_S: Mapping[str, float] = MappingProxyType({"rotation": 1.0})

#: Runs per walk leg of the motions whose rate changes along the sequence, by the fit and by
#: ``python -m evaluate.rates`` alike: the shipped translation-z walks from 13.5 m to 2 m in a 10.6 s leg
#: and back (a ping-pong), its rate rising some tenfold towards the wall, so its rate is the time-weighted
#: mean of this many short runs spread evenly over the leg (:func:`cell_windows`), not that of its start.
WALK_WINDOWS: Mapping[str, int] = MappingProxyType({"translation-z": 6})


@dataclass(frozen=True)
class Window:
    """One run of a cell's rate estimate: ``duration_s`` of its shipped sequence from ``start_s`` on.

    Attributes:
        start_s: time into the shipped trajectory at which the run starts, s.
        duration_s: simulated time, s.
        weight: the run's share of the cell's rate (the windows' weights sum to 1).
    """

    start_s: float
    duration_s: float
    weight: float


def leg_weights(leg_s: float, sequence_s: float, n: int) -> list[float]:
    """Shares of a ping-pong sequence's time spent in each of ``n`` equal parts of its leg.

    The walk goes out over ``[0, leg_s]`` (phase = time), back over ``[leg_s, 2 leg_s]`` (phase = ``2 leg_s
    - t``, the same distances and speeds in reverse), and so on; a sequence of ``sequence_s`` ends part way
    through a leg, so the parts of the leg are not covered equally often.

    Args:
        leg_s: one leg, s (> 0).
        sequence_s: the sequence, s (> 0).
        n: parts of the leg (>= 1).

    Returns:
        ``n`` weights summing to 1 (time in part i over ``sequence_s``).
    """
    if not (leg_s > 0 and sequence_s > 0 and n >= 1):
        raise EvlcError(f"leg_weights needs leg_s > 0, sequence_s > 0, n >= 1, got {leg_s}, {sequence_s}, {n}")
    edges = [leg_s * i / n for i in range(n + 1)]
    out = [0.0] * n
    k = 0
    while k * leg_s < sequence_s:
        covered = min(sequence_s - k * leg_s, leg_s)  # time walked in leg k
        lo, hi = (0.0, covered) if k % 2 == 0 else (leg_s - covered, leg_s)  # its phases
        for i in range(n):
            out[i] += max(0.0, min(hi, edges[i + 1]) - max(lo, edges[i]))
        k += 1
    return [w / sequence_s for w in out]


def cell_windows(cell: Cell, duration_s: float, motion_duration_s: Mapping[str, float] | None = None,
                 walk_windows: Mapping[str, int] | None = None) -> tuple[Window, ...]:
    """The runs whose weighted rate estimates a cell's whole shipped sequence's mean rate.

    A motion of ``walk_windows`` (default :data:`WALK_WINDOWS`; translation-z): its leg (``start_distance_m``
    to ``end_distance_m``, :func:`~evlc_sim.scene.trajectory.translation_z_leg_s`) cut into that many equal
    parts, a run of ``duration_s`` centred on each part's middle (started that far into the walk, as the
    shipped sequence is there), weighted by the share of the shipped sequence (its config's ``duration_s``,
    the paper's mean sequence) spent in that part (:func:`leg_weights`). Any other motion: one run of
    :func:`cell_duration` from the start.

    Args:
        cell: the cell.
        duration_s: the requested time per run, s.
        motion_duration_s: shortest run per motion, s (default :data:`MOTION_DURATION_S`).
        walk_windows: windows per leg of the walking motions (default :data:`WALK_WINDOWS`; 0 or a missing
            motion: one run from the start).
    """
    n = int((WALK_WINDOWS if walk_windows is None else walk_windows).get(cell.motion, 0))
    d = cell_duration(cell, duration_s, motion_duration_s)
    if n < 1:
        return (Window(0.0, d, 1.0),)
    if cell.motion != "translation-z":
        raise EvlcError(f"windows along a walk are defined for translation-z, not {cell.motion}")
    from ..scene.trajectory import translation_z_leg_s

    full = cell_config(cell, None, 0)
    leg = translation_z_leg_s(full.trajectory)
    if d * n > leg:
        raise EvlcError(f"{n} runs of {d:g} s do not fit in the {leg:.2f} s leg of {cell.name}")
    weights = leg_weights(leg, full.duration_s, n)
    return tuple(Window(round(leg * (i + 0.5) / n - d / 2, 6), d, w) for i, w in enumerate(weights))


def sampling_text(windows: Sequence[Window]) -> str:
    """How a cell's rate was sampled, in words (``"0.1 s"``, ``"6 x 0.1 s at 0.83, ..., 9.63 s"``)."""
    if len(windows) == 1 and windows[0].start_s == 0:
        return f"{windows[0].duration_s:g} s"
    return f"{len(windows)} x {windows[0].duration_s:g} s at {', '.join(f'{w.start_s:.2f}' for w in windows)} s"


def cell_duration(cell: Cell, duration_s: float, motion_duration_s: Mapping[str, float] | None = None) -> float:
    """The simulated time (s) of a cell's rate run: ``duration_s``, at least its motion's shortest run.

    Args:
        cell: the cell.
        duration_s: the requested time per cell, s.
        motion_duration_s: shortest run per motion, s (default :data:`MOTION_DURATION_S`).
    """
    least = MOTION_DURATION_S if motion_duration_s is None else motion_duration_s
    return max(float(duration_s), float(least.get(cell.motion, 0.0)))


def longer_runs(duration_s: float, motion_duration_s: Mapping[str, float] | None = None,
                walk_windows: Mapping[str, int] | None = None) -> str:
    """The motions whose cells are not one run of ``duration_s``, in words (``"rotation 1 s; translation-z 6 runs
    over its leg, time-weighted"``; empty if none).

    Args:
        duration_s: the requested time per cell, s.
        motion_duration_s: shortest run per motion, s (default :data:`MOTION_DURATION_S`).
        walk_windows: runs per leg of the walking motions (default :data:`WALK_WINDOWS`).
    """
    least = MOTION_DURATION_S if motion_duration_s is None else motion_duration_s
    walks = WALK_WINDOWS if walk_windows is None else walk_windows
    parts = (", ".join(f"{m} {d:g} s" for m, d in least.items() if d > duration_s),
             ", ".join(f"{m} {n} runs over its leg, time-weighted" for m, n in walks.items() if n > 0))
    return "; ".join(p for p in parts if p)


def parse_walk_windows(n: int | None, base: Mapping[str, int] | None = None) -> dict[str, int]:
    """``--walk-windows N`` over ``base`` (default :data:`WALK_WINDOWS`): runs per translation-z leg (None: as
    ``base``).

    Raises:
        EvlcError: for N outside 0..50.
    """
    out = dict(WALK_WINDOWS if base is None else base)
    if n is not None:
        if not 0 <= n <= 50:
            raise EvlcError(f"--walk-windows must be in 0..50, got {n}")
        out["translation-z"] = int(n)
    return out


def parse_motion_durations(items: Sequence[str], base: Mapping[str, float] | None = None) -> dict[str, float]:
    """``MOTION=S`` items over ``base`` (default :data:`MOTION_DURATION_S`): the shortest run per motion.

    Raises:
        EvlcError: for a malformed item, a motion outside the paper's table or a time outside 0..60 s.
    """
    out = dict(MOTION_DURATION_S if base is None else base)
    motions = {c.motion for c in PAPER_CELLS}
    for item in items:
        motion, sep, val = item.partition("=")
        try:
            sec = float(val)
        except ValueError:
            sec = float("nan")
        if not sep or motion not in motions or not 0 <= sec <= 60:
            raise EvlcError(f"--motion-duration wants MOTION=SECONDS with a motion of {sorted(motions)} and "
                            f"0..60 s, got {item!r}")
        out[motion] = sec
    return out


@dataclass(frozen=True)
class CellRates:
    """Event rates of one synthetic run of a cell, in Mev/s.

    Attributes:
        cell: the cell's name (``motion-sensitivity-lux``).
        duration_s: simulated time.
        total, led, scene, noise: rates of all events and of those from LEDs, scene edges, noise and hot
            pixels.
        wall_s: wall time of the run.
        sampling: how the rate was sampled (:func:`sampling_text`; one run from the start: its length).
        windows: number of runs averaged (1: one run from the start; a walk's runs spread over its leg).
    """

    cell: str
    duration_s: float
    total: float
    led: float
    scene: float
    noise: float
    wall_s: float
    sampling: str = ""
    windows: int = 1

    def to_dict(self) -> dict[str, float | str]:
        return asdict(self)


def cell_rates(cell: Cell, duration_s: float, seed: int, knobs: Mapping[str, float] | None = None,
               motion_duration_s: Mapping[str, float] | None = None, walk_windows: Mapping[str, int] | None = None,
               progress: Callable[[float], None] | None = None) -> CellRates:
    """A cell's rate as the fit and ``python -m evaluate.rates`` compare it with the paper's.

    The weighted mean of :func:`synthetic_rates` over :func:`cell_windows` (one run from the start for most
    motions; translation-z: runs spread over its leg, time-weighted as the shipped sequence spends its time).

    Args:
        cell, duration_s, seed, knobs: as :func:`synthetic_rates`.
        motion_duration_s, walk_windows: as :func:`cell_windows`.
        progress: called with the fraction done.

    Returns:
        The rates; ``duration_s`` is the simulated time of all runs, ``wall_s`` their wall time.
    """
    wins = cell_windows(cell, duration_s, motion_duration_s, walk_windows)
    if len(wins) == 1 and wins[0].start_s == 0:
        return synthetic_rates(cell, wins[0].duration_s, seed, knobs, progress=progress)
    acc = {"total": 0.0, "led": 0.0, "scene": 0.0, "noise": 0.0}
    wall = sim = 0.0
    for i, w in enumerate(wins):
        frac = (lambda f, i=i: progress((i + f) / len(wins))) if progress is not None else None
        r = synthetic_rates(cell, w.duration_s, seed, knobs, start_s=w.start_s, progress=frac)
        for k in acc:
            acc[k] += w.weight * getattr(r, k)
        wall += r.wall_s
        sim += r.duration_s
    return CellRates(cell.name, sim, acc["total"], acc["led"], acc["scene"], acc["noise"], wall,
                     sampling_text(wins), len(wins))


def paper_rate(cell: Cell) -> float:
    """The paper's mean event rate of the cell's motion and sensitivity (dataset table), Mev/s.

    Raises:
        EvlcError: if the table has no such row.
    """
    row = dataset_row(cell.motion, cell.sensitivity)
    if row is None:
        raise EvlcError(f"the paper's dataset table has no row for {cell.motion} / {cell.sensitivity}")
    return float(row["event_rate_mev_s"])


def cell_config(cell: Cell, duration_s: float | None, seed: int, knobs: Mapping[str, float] | None = None,
                overrides: Sequence[str] = ()):
    """The resolved config of a cell's short run (its shipped preset file when there is one, frames off).

    Args:
        cell: the cell.
        duration_s: simulated time in seconds (None: the shipped config's).
        seed: the seed.
        knobs: calibration knobs instead of the shipped calibration's (None: the shipped ones).
        overrides: further ``key=value`` overrides.
    """
    from ..synth.config import resolve_config

    path = configs_dir() / "scenarios" / f"{cell.name}.yaml"
    over = ["frame_camera.enabled=false", *overrides]
    if path.is_file():
        return resolve_config(None, None, None, duration_s, seed, path, over, knobs=dict(knobs) if knobs else knobs)
    return resolve_config(cell.motion, cell.sensitivity, cell.lux, duration_s, seed, None, over,
                          knobs=dict(knobs) if knobs else knobs)


def synthetic_rates(cell: Cell, duration_s: float, seed: int, knobs: Mapping[str, float] | None = None,
                    overrides: Sequence[str] = (), progress: Callable[[float], None] | None = None,
                    start_s: float = 0.0) -> CellRates:
    """Synthesise ``duration_s`` of a cell in memory and count its events by source.

    Args:
        cell, duration_s, seed, knobs, overrides: as :func:`cell_config`.
        progress: called with the fraction done after every window.
        start_s: start this far into the shipped sequence's trajectory (s; the camera's pose and speed there,
            :class:`~evlc_sim.synth.generator.SequenceGenerator`'s ``start_s``); 0: from its start.

    Returns:
        The rates.
    """
    from ..synth.generator import SequenceGenerator

    cfg = cell_config(cell, duration_s, seed, knobs, overrides)
    w0 = time.perf_counter()
    n = {"total": 0, "led": 0, "scene": 0}
    path_s = None if start_s == 0 else max(cell_config(cell, None, seed, knobs, overrides).duration_s,
                                           start_s + cfg.duration_s)
    with SequenceGenerator(cfg, start_s=start_s, path_duration_s=path_s) as gen:
        while not gen.done:
            src = gen.step().source
            n["total"] += len(src)
            n["led"] += int((src >= 0).sum())
            n["scene"] += int((src == SOURCE_SCENE).sum())
            if progress is not None:
                progress(gen.t_us / gen.t_end_us)
    d = cfg.duration_s
    noise = n["total"] - n["led"] - n["scene"]
    return CellRates(cell.name, d, n["total"] / d / 1e6, n["led"] / d / 1e6, n["scene"] / d / 1e6,
                     noise / d / 1e6, time.perf_counter() - w0,
                     f"{d:g} s" if start_s == 0 else f"{d:g} s at {start_s:g} s")


def recorded_rate(path: str | Path, window_us: int = 100_000) -> float:
    """Mean event rate (Mev/s) of a recorded sequence: events over the span of their timestamps, streamed.

    Args:
        path: an event file (``.raw``, ``.hdf5``) or a sequence folder in the E-VLC layout.
        window_us: read window.

    Raises:
        EvlcError: if there is no event file or it holds fewer than two distinct timestamps.
    """
    p = Path(path)
    if p.is_dir():
        cands = [p / layout.EVENTS, p / layout.EVENTS_RAW]
        found = [c for c in cands if c.is_file()]
        if not found:
            raise EvlcError(f"{p}: no {layout.EVENTS} or {layout.EVENTS_RAW} in the folder")
        p = found[0]
    if not p.is_file():
        raise EvlcError(f"{p}: no such event file")
    with open_events(p) as src:
        n, t0, t1 = 0, None, None
        for _, _, ev in src.iter_windows(window_us):
            if len(ev):
                n += len(ev)
                t0 = int(ev["t"][0]) if t0 is None else t0
                t1 = int(ev["t"][-1])
    if t0 is None or t1 is None or t1 <= t0:
        raise EvlcError(f"{p}: needs events over some time to give a rate")
    return n / ((t1 - t0) / 1e6) / 1e6
