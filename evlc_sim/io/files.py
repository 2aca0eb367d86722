"""Input files at the door: a regular file or nothing, and text that is text.

A folder, a dangling symlink or a symlink loop in place of a sequence file is refused (not read as "absent"),
so a damaged folder is never silently taken for a different kind of sequence.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import EvlcError


def regular_file(path: Path, what: str = "file") -> bool:
    """True if ``path`` is a regular file (symlinks followed), False if nothing is there.

    Raises:
        EvlcError: if something else is in its place (a folder, a dangling symlink or a symlink loop), so that
            a damaged folder is not silently read as one without that file.
    """
    if not os.path.lexists(path):
        return False
    try:
        st = path.stat()
    except OSError as exc:
        raise EvlcError(f"{path}: the {what} is a broken symlink ({exc.strerror}); restore the file or remove "
                        "the link") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise EvlcError(f"{path}: the {what} is {kind}; put the file there or remove it")
    return True


def read_text(path: Path, what: str) -> str:
    """The text of ``path`` (UTF-8).

    Raises:
        EvlcError: if it cannot be read or is not text.
    """
    try:
        return path.read_text()
    except OSError as exc:
        raise EvlcError(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise EvlcError(f"{path}: the {what} is not text (binary data?); restore the file") from None
