"""The one place that decides numba flags.

fastmath stays off (the sensor kernels compare floating crossing times against integer microsecond
boundaries, and the decoder's open intervals must match Prophesee's rule exactly). Caching is on by
default to keep CLI start-up short; set ``EVLC_SIM_NUMBA_CACHE=0`` to turn it off (for example when many
processes share one install and the cache directory is read-only).
"""

from __future__ import annotations

import os

import numba

CACHE = os.environ.get("EVLC_SIM_NUMBA_CACHE", "1") != "0"


def njit(*args, **kwargs):
    """``numba.njit`` with the project's flags (no fastmath, cache as configured)."""
    kwargs.setdefault("cache", CACHE)
    kwargs.setdefault("fastmath", False)
    kwargs.setdefault("nogil", True)
    return numba.njit(*args, **kwargs)
