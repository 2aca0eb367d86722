"""Atomic outputs: write under a temporary name, rename when complete.

A crash never leaves a file or folder that looks finished: partial outputs carry a ``.tmp-`` name that no
reader accepts.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import EvlcError


def tmp_name(path: Path) -> Path:
    """A sibling temporary name for ``path`` (unique per process)."""
    return path.with_name(f".tmp-{os.getpid()}-{path.name}")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it to ``path`` if the block succeeds, else delete it."""
    path = Path(path)
    tmp = tmp_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


@contextmanager
def atomic_dir(path: str | Path, *, overwrite: bool = False, marker: str = "sequence.yaml") -> Iterator[Path]:
    """Build a folder under a temporary name and move it to ``path`` when the block succeeds.

    Args:
        path: the final folder.
        overwrite: replace an existing folder, but only one that holds ``marker`` (one we made).
        marker: file name that identifies a folder this project wrote.

    Raises:
        EvlcError: if ``path`` exists and may not be replaced.
    """
    path = Path(path)
    if path.exists():
        if not overwrite:
            raise EvlcError(f"output {path} already exists; choose another --out or pass --overwrite")
        if not (path / marker).is_file():
            raise EvlcError(f"refusing to replace {path}: it exists and is not a sequence folder written by evlc-sim")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{path.name}-", dir=path.parent))
    try:
        yield tmp
        if path.exists():
            old = path.with_name(f".old-{os.getpid()}-{path.name}")
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
