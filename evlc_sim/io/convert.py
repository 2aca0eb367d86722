"""Streamed conversion between Prophesee RAW (EVT 3.0 / 2.0) and the E-VLC ``events.hdf5`` layout.

Both directions read in chunks of :data:`CHUNK_EVENTS` events, so memory stays bounded whatever the file
size; the output is written under a temporary name and renamed when complete. Triggers are carried over
(HDF5 ``/trigger/{t,type}`` <-> RAW EXT_TRIGGER on channel 0); out-of-order timestamps are kept in arrival
order (the HDF5 side records ``n_backwards``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ..calibration import MAX_IMAGE_SIDE
from ..errors import EvlcError
from .atomic import atomic_path, check_output
from .events_h5 import EventsFile, EventsWriter
from .files import regular_file
from .raw import RawFile, RawWriter

CHUNK_EVENTS = 1 << 21
H5_SUFFIXES = (".hdf5", ".h5")


def _progress(done: int, total: int, enabled: bool) -> None:
    if enabled and total:
        sys.stderr.write(f"\r  {done / 1e6:9.2f} / {total / 1e6:.2f} M events ({100 * done / total:5.1f}%)")
        sys.stderr.flush()


def raw_to_hdf5(src: str | Path, dst: str | Path, width: int = 1280, height: int = 720, *,
                evt: str | None = None, progress: bool = False) -> dict:
    """Convert a RAW file to ``events.hdf5`` (E-VLC layout with ``/ms_to_idx``).

    Returns:
        Counts: events, triggers, backwards stamps, skipped events.
    """
    with RawFile(src, width, height, evt=evt, progress=progress) as f:
        trig_t, trig_k = f.triggers()
        with atomic_path(dst) as tmp:
            with EventsWriter(tmp, width, height, writer="evlc-sim convert", allow_unsorted=True) as w:
                for i0 in range(0, f.n_events, CHUNK_EVENTS):
                    w.append(f.read(i0, i0 + CHUNK_EVENTS))
                    _progress(min(i0 + CHUNK_EVENTS, f.n_events), f.n_events, progress)
                w.append_triggers(trig_t, trig_k)
                w.close()
        if progress:
            sys.stderr.write("\n")
        return {"events": f.n_events, "triggers": len(trig_t), "n_backwards": f.n_backwards,
                "skipped_out_of_range": f.n_bad_xy, "notes": list(f.notes)}


def hdf5_to_raw(src: str | Path, dst: str | Path, width: int = 1280, height: int = 720, *,
                evt: str = "3.0", progress: bool = False) -> dict:
    """Convert an ``events.hdf5`` (evlc-sim or real E-VLC) to a Prophesee RAW file (EVT 3.0 by default)."""
    with EventsFile(src, width, height, progress=progress) as f:
        trig_t, trig_k = f.triggers()
        with RawWriter(dst, width, height, evt=evt, triggers=(trig_t, trig_k)) as w:
            for i0 in range(0, f.n_events, CHUNK_EVENTS):
                w.append(f.read(i0, i0 + CHUNK_EVENTS))
                _progress(min(i0 + CHUNK_EVENTS, f.n_events), f.n_events, progress)
        if progress:
            sys.stderr.write("\n")
        return {"events": f.n_events, "triggers": len(trig_t), "n_backwards": f.n_backwards,
                "skipped_out_of_range": f.n_out_of_range, "notes": list(f.notes)}


def convert(src: str | Path, dst: str | Path, width: int = 1280, height: int = 720, *, evt: str | None = None,
            overwrite: bool = False, progress: bool = False) -> dict:
    """Convert between RAW and HDF5, the direction given by the suffixes.

    Args:
        src, dst: input and output files (``.raw`` <-> ``.hdf5``/``.h5``).
        evt: RAW encoding: of the input when its header lacks one, of the output (default ``"3.0"``).
        overwrite: replace an existing output.

    Raises:
        EvlcError: for unknown suffixes, the same type on both sides, or an existing output.
    """
    src, dst = Path(src), Path(dst)
    if not regular_file(src, "input event file"):
        raise EvlcError(f"{src}: no such event file")
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= MAX_IMAGE_SIDE:
            raise EvlcError(f"--{name} must be an integer 1..{MAX_IMAGE_SIDE} (pixels), got {v!r}")
    if os.path.lexists(dst) and not overwrite:
        raise EvlcError(f"output {dst} already exists; choose another --out or pass --overwrite")
    check_output(dst)
    if src.resolve() == dst.resolve():
        raise EvlcError(f"{src}: input and output are the same file")
    s, d = src.suffix.lower(), dst.suffix.lower()
    if s == ".raw" and d in H5_SUFFIXES:
        return raw_to_hdf5(src, dst, width, height, evt=evt, progress=progress)
    if s in H5_SUFFIXES and d == ".raw":
        return hdf5_to_raw(src, dst, width, height, evt=evt or "3.0", progress=progress)
    raise EvlcError(f"cannot convert {src.name} to {dst.name}: give a .raw input and an .hdf5/.h5 output, or the "
                    "reverse")
