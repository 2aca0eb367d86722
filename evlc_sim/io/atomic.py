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


def check_output(path: str | Path, *, folder: bool = False, option: str = "--out") -> Path:
    """Check, before any work, that ``path`` can be written: not a folder (for a file) or a file (for a folder),
    and its nearest existing parent a folder this user may write in (missing parents are created later).

    Raises:
        EvlcError: naming the option, the path and what to change.
    """
    path = Path(path)
    if folder and path.exists() and not path.is_dir():
        raise EvlcError(f"{option} {path}: exists and is not a folder; choose another {option}")
    if not folder and path.is_dir():
        raise EvlcError(f"{option} {path}: is a folder; give a file name")
    parent = path.absolute().parent
    while not os.path.lexists(parent):
        parent = parent.parent
    if not parent.is_dir():
        raise EvlcError(f"{option} {path}: {parent} is not a folder; choose another {option}")
    try:  # a real probe: permission bits do not tell for root, read-only mounts or /proc
        fd, probe = tempfile.mkstemp(prefix=".tmp-probe-", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise EvlcError(f"{option} {path}: cannot write in {parent} ({exc.strerror or exc}); choose another "
                        f"{option}") from None
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def tmp_name(path: Path) -> Path:
    """A sibling temporary name for ``path`` (unique per process)."""
    return path.with_name(f".tmp-{os.getpid()}-{path.name}")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it to ``path`` if the block succeeds, else delete it."""
    path = Path(path)
    tmp = tmp_name(path)
    if not path.parent.is_dir():
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise EvlcError(f"{path}: cannot create its folder ({exc.strerror or exc})") from None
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


def check_sequence_output(path: str | Path, *, overwrite: bool = False, marker: str = "sequence.yaml") -> Path:
    """The checks of :func:`atomic_dir`, to run before a long job: ``path`` may be created, or replaced
    (``overwrite``) when it is a folder holding ``marker``.

    Raises:
        EvlcError: if ``path`` exists and may not be replaced, or cannot be written (:func:`check_output`).
    """
    path = Path(path)
    if os.path.lexists(path):
        if not overwrite:
            raise EvlcError(f"output {path} already exists; choose another --out or pass --overwrite")
        if not (path.is_dir() and (path / marker).is_file()):
            raise EvlcError(f"refusing to replace {path}: it exists and is not a sequence folder written by evlc-sim")
    return check_output(path, folder=True)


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
    path = check_sequence_output(path, overwrite=overwrite, marker=marker)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{path.name}-", dir=path.parent))
    tmp.chmod(0o777 & ~_umask())  # mkdtemp makes it 0700; the finished folder gets the user's umask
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


@contextmanager
def staged_dir(path: str | Path) -> Iterator[Path]:
    """Write files into a temporary sibling folder and move them into ``path`` when the block succeeds.

    ``path`` may exist (files of the same names are replaced, one ``os.replace`` each, others are kept); if
    it does not, the whole folder is renamed into place. A failed block leaves ``path`` as it was.
    """
    path = Path(path)
    check_output(path, folder=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{path.name}-", dir=path.parent))
    tmp.chmod(0o777 & ~_umask())
    try:
        yield tmp
        if not path.exists():
            os.replace(tmp, path)
        else:
            for f in sorted(tmp.iterdir()):
                os.replace(f, path / f.name)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
