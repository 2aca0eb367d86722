"""The one place that decides numba flags.

fastmath stays off (the sensor kernels compare floating crossing times against integer microsecond
boundaries, and the decoder's open intervals must match Prophesee's rule exactly). Caching is on by
default to keep CLI start-up short; set ``EVLC_SIM_NUMBA_CACHE=0`` to turn it off (for example when many
processes share one install and the cache directory is read-only).

Parallel kernels run on numba's OpenMP layer, whose idle workers spin by default (GNU OpenMP: a few
milliseconds after every parallel loop). The generator runs a renderer thread and a frame-camera thread
beside the kernels on a few cores, so spinning workers take their CPU: ``OMP_WAIT_POLICY`` defaults to
``PASSIVE`` here (idle workers sleep; set it in the environment to override). It is read when the OpenMP
runtime loads, at numba's first parallel launch, so it is set on import, before any kernel runs. Thread
scheduling never changes a result.
"""

from __future__ import annotations

import os

import numba

CACHE = os.environ.get("EVLC_SIM_NUMBA_CACHE", "1") != "0"
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def njit(*args, **kwargs):
    """``numba.njit`` with the project's flags (no fastmath, cache as configured)."""
    kwargs.setdefault("cache", CACHE)
    kwargs.setdefault("fastmath", False)
    kwargs.setdefault("nogil", True)
    return numba.njit(*args, **kwargs)
