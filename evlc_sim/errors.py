"""The one exception type for user errors.

Every problem a user can fix (a bad config key, a folder that is not a sequence, an output that already
exists, a corrupt file) raises :class:`EvlcError` with a message that says what is wrong and how to fix it.
The CLI prints that message on one line and exits non-zero; anything else is a bug.
"""

from __future__ import annotations


class EvlcError(Exception):
    """A user error: bad input, bad config, or a file that cannot be used.

    The message is complete on its own (what is wrong, where, and what to do), so the CLI can print it as
    ``evlc-sim: error: <message>`` with no traceback.
    """
