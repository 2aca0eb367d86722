"""The kernels' Python path: every ``kernel_reference`` test passes again with ``NUMBA_DISABLE_JIT=1``.

numba and CPython differ in places (integer overflow and wrapping, record attribute access), so a kernel
that only ever runs compiled can drift from the code a reader sees. The kernel-versus-reference tests
(small inputs) run here a second time in a subprocess with the JIT off.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="already running without the JIT")
def test_kernel_references_hold_without_jit():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-m", "kernel_reference", "-p", "no:cacheprovider",
                        str(Path(__file__).parent)], env=env, capture_output=True, text=True, timeout=2400)
    tail = r.stdout[-4000:] + r.stderr[-2000:]
    assert r.returncode == 0, tail
    assert " passed" in r.stdout and " failed" not in r.stdout, tail
