"""Writing benchmark and study results: one JSON file per run, atomically, with a line saying where."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from evlc_sim.io.atomic import atomic_write_text


def write_json(out_dir: str | Path, name: str, obj: Any, *, announce: bool = True) -> Path:
    """Write ``obj`` as indented JSON to ``out_dir / name`` (created if needed) under a temporary name.

    Returns:
        The path written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    atomic_write_text(path, json.dumps(obj, indent=1, default=float) + "\n")
    if announce:
        print(f"wrote {path}")
    return path
