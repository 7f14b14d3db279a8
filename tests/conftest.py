"""Suite-wide set-up: every compiled kernel is compiled (or loaded from numba's disk cache)
once, here, before any test runs.

On a fresh checkout nothing is cached yet, and the first process to build the vehicle
compiles the PID, estimator, path and TFL kernels: tens of seconds of CPU. Left to whichever
test comes first, that cost lands inside a daemon start or a flight with a bounded wait.
Building the daemon's vehicle in-process compiles them all and writes the cache, which every
later process (daemons, flights, campaign workers) loads.
"""

from __future__ import annotations

import os

# BLAS on one thread, in this process and in every process a test starts (daemons, CLI runs,
# campaign workers and bench scripts inherit the environment), unless the caller chose
# otherwise. The suite's matrices are tiny (4×4 to 12×12) and OpenBLAS's threads add only
# their hand-offs, which on a busy 2-core machine cost up to 600×: scipy's expm of a 6×6
# matrix took 15.7 ms of wall time instead of 0.025 ms, and every GPI controller built (each
# flight, each daemon start, each campaign sample checked) computes 24 of them. Set here,
# before anything imports numpy.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def pytest_sessionstart(session) -> None:
    from quadsitl.params import ParamTable
    from quadsitl.runtime.daemon import DaemonConfig
    from quadsitl.runtime.wiring import build_vehicle

    build_vehicle(DaemonConfig(), ParamTable())
