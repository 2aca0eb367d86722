"""Readout kernel: a finite-bandwidth FIFO between the pixel array and the timestamping output.

Events arrive (pixel stamps, time-sorted) and are served one after another with a service time of
``1 / bandwidth``: the output stamp of event k is ``max(arrival_k, out_(k-1) + service)``, so bursts leave
late. The FIFO holds ``capacity`` events; an arrival that finds it full is dropped, and dropping continues
(in a burst) until the queue drains to ``resume`` events. State persists across calls. The first event
kept after a dropping burst is flagged (the readout's mis-stamp model starts its corrupted spans there).
"""

from __future__ import annotations

import numpy as np

from ._jit import njit
from .rng import uniform


@njit
def fifo_kernel(t_arr, service_us, capacity, resume, ring, state, out_t, keep, first_after):
    """Serve time-sorted arrivals through the FIFO.

    Args:
        t_arr: (N,) float64 arrival times (us).
        service_us: time to read out one event (us).
        capacity: FIFO size in events (>= 1).
        resume: queue length at which a dropping burst ends.
        ring: (capacity,) float64 output times of the events in the queue (ring buffer), in place.
        state: (4,) float64 in place: [last output time, ring head, ring count, dropping flag].
        out_t: (N,) float64 output stamps (us) of kept events.
        keep: (N,) bool, False for dropped events.
        first_after: (N,) bool, True for the first kept event after a dropping burst.

    Returns:
        Number of dropped events in this call.
    """
    last = state[0]
    head = np.int64(state[1])
    count = np.int64(state[2])
    dropping = state[3] != 0.0
    dropped = 0
    for k in range(t_arr.shape[0]):
        a = t_arr[k]
        # Events whose readout finished before this arrival leave the queue.
        while count > 0 and ring[head] <= a:
            head = (head + 1) % capacity
            count -= 1
        first_after[k] = False
        if dropping and count <= resume:
            dropping = False
            # Kept below: the queue is at most ``resume < capacity`` long.
            first_after[k] = True
        if not dropping and count >= capacity:
            dropping = True
        if dropping:
            keep[k] = False
            out_t[k] = a
            dropped += 1
            continue
        o = max(a, last + service_us)
        last = o
        ring[(head + count) % capacity] = o
        count += 1
        keep[k] = True
        out_t[k] = o
    state[0] = last
    state[1] = head
    state[2] = count
    state[3] = 1.0 if dropping else 0.0
    return dropped


@njit
def erc_kernel(t, window_us, target, key, counts_state, keep):
    """Event Rate Controller: in each ``window_us`` window keep about ``target`` events.

    Each event of a window that already holds more than ``target`` arrivals is kept with probability
    ``target / expected``, where ``expected`` is the previous window's arrivals (a one-window-delayed
    controller, like the hardware's count period). Draws are counter-based hashes of (key, event time,
    index within the window), so the result does not depend on how the stream is cut.

    Args:
        t: (N,) int64 time-sorted stamps.
        window_us: count period (200 us on the IMX636).
        target: events to keep per window.
        key: uint64 key.
        counts_state: (3,) int64 in place: [current window index, arrivals in it, arrivals in previous].
        keep: (N,) bool output.
    """
    w_cur = counts_state[0]
    n_cur = counts_state[1]
    n_prev = counts_state[2]
    for k in range(t.shape[0]):
        w = t[k] // window_us
        if w != w_cur:
            n_prev = n_cur if w == w_cur + 1 else 0
            w_cur = w
            n_cur = 0
        n_cur += 1
        expected = max(n_prev, n_cur)
        if expected <= target:
            keep[k] = True
        else:
            keep[k] = uniform(key, np.uint64(w), np.uint64(n_cur)) < target / expected
    counts_state[0] = w_cur
    counts_state[1] = n_cur
    counts_state[2] = n_prev
