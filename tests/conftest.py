"""Suite-wide set-up: every compiled kernel is compiled (or loaded from numba's disk cache)
once, here, before any test runs.

On a fresh checkout nothing is cached yet, and the first process to build the vehicle
compiles the PID, estimator, path and TFL kernels: tens of seconds of CPU. Left to whichever
test comes first, that cost lands inside a daemon start or a flight with a bounded wait.
Building the daemon's vehicle in-process compiles them all and writes the cache, which every
later process (daemons, flights, campaign workers) loads.
"""

from __future__ import annotations

from quadsitl.cli import one_blas_thread

# BLAS on one thread in this process and every process a test starts, as in every quadsitl
# process (``quadsitl.cli.one_blas_thread``, which says why); before anything imports numpy.
one_blas_thread()


def pytest_sessionstart(session) -> None:
    from quadsitl.params import ParamTable
    from quadsitl.runtime.daemon import DaemonConfig
    from quadsitl.runtime.wiring import build_vehicle

    build_vehicle(DaemonConfig(), ParamTable())
