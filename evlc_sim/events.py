"""The canonical event record and small helpers around it.

One event is ``(x, y, t, p)``: ``x`` the column (0..width-1), ``y`` the row (0..height-1), ``t`` the timestamp
in integer microseconds, ``p`` the polarity (1 = ON / brighter, 0 = OFF / darker). This is the E-VLC
``/raw_events`` convention; every reader returns this dtype and every writer takes it.
"""

from __future__ import annotations

import numpy as np

from .errors import EvlcError

#: Structured dtype of one event: x column, y row (pixels), t (microseconds, int64), p polarity in {0, 1}.
EVENT_DTYPE = np.dtype([("x", "<u2"), ("y", "<u2"), ("t", "<i8"), ("p", "u1")])

#: Ground-truth source codes for events that no LED made (LED events carry the LED id, >= 0).
SOURCE_SCENE = -1
SOURCE_NOISE = -2
SOURCE_HOT_PIXEL = -3


def make_events(x: np.ndarray, y: np.ndarray, t_us: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Pack four 1-D arrays of equal length into an :data:`EVENT_DTYPE` array.

    Args:
        x: (N,) columns in pixels.
        y: (N,) rows in pixels.
        t_us: (N,) timestamps in microseconds (integers, or floats that hold integers).
        p: (N,) polarities, 0 or 1 (booleans accepted).

    Returns:
        (N,) structured array with :data:`EVENT_DTYPE`.

    Raises:
        EvlcError: if the lengths differ.
    """
    n = len(t_us)
    if not (len(x) == len(y) == len(p) == n):
        raise EvlcError(f"event fields have different lengths: x {len(x)}, y {len(y)}, t {n}, p {len(p)}")
    ev = np.empty(n, dtype=EVENT_DTYPE)
    ev["x"] = x
    ev["y"] = y
    ev["t"] = t_us
    ev["p"] = p
    return ev


def check_events(ev: np.ndarray, width: int, height: int, *, what: str = "events") -> None:
    """Check dtype, coordinate ranges, polarity values and time order.

    Args:
        ev: (N,) event array.
        width: sensor width in pixels (x must be < width).
        height: sensor height in pixels (y must be < height).
        what: name used in error messages (e.g. the file name).

    Raises:
        EvlcError: naming the first problem found.
    """
    if ev.dtype != EVENT_DTYPE:
        raise EvlcError(f"{what}: dtype {ev.dtype} is not the event dtype {EVENT_DTYPE}")
    if len(ev) == 0:
        return
    if int(ev["x"].max()) >= width or int(ev["y"].max()) >= height:
        raise EvlcError(
            f"{what}: coordinates out of range for {width}x{height}: max x {int(ev['x'].max())}, "
            f"max y {int(ev['y'].max())}"
        )
    if int(ev["p"].max()) > 1:
        raise EvlcError(f"{what}: polarity must be 0 or 1, found {int(ev['p'].max())}")
    if np.any(np.diff(ev["t"]) < 0):
        raise EvlcError(f"{what}: timestamps go backwards")


def is_time_sorted(ev: np.ndarray) -> bool:
    """True if timestamps never decrease."""
    return bool(len(ev) < 2 or np.all(ev["t"][1:] >= ev["t"][:-1]))


def merge_time_sorted(ev_a: np.ndarray, src_a: np.ndarray, ev_b: np.ndarray,
                      src_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge two time-sorted event streams and their per-event sources into one time-sorted stream.

    Ties keep ``ev_a``'s events first, then ``ev_b``'s, each in its own order, so the result depends only
    on the two inputs (not on how a sequence was cut into windows, as long as both inputs cover the same
    time span).

    Args:
        ev_a, ev_b: (N,), (M,) time-sorted :data:`EVENT_DTYPE` arrays.
        src_a, src_b: (N,), (M,) int32 sources.

    Returns:
        ``(events, source)`` of length N + M.
    """
    if len(ev_b) == 0:
        return ev_a, src_a
    if len(ev_a) == 0:
        return ev_b, src_b
    from .kernels.stream import merge_events

    ev = np.empty(len(ev_a) + len(ev_b), dtype=ev_a.dtype)
    src = np.empty(len(ev), dtype=np.result_type(src_a, src_b))
    merge_events(ev_a, np.asarray(src_a, src.dtype), ev_b, np.asarray(src_b, src.dtype), ev, src)
    return ev, src
