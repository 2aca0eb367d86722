"""Numba kernels: plain loops over preallocated arrays, jitted in one place (:mod:`._jit`).

Kernels do no validation, allocation policy or I/O; the modules that call them do. Each kernel has a slow,
obviously correct reference in ``tests/reference.py`` that the tests compare it with.
"""
