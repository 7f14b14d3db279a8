"""Every quadsitl process runs BLAS on one thread unless its caller chose otherwise
(``quadsitl.cli.one_blas_thread``): what numpy's OpenBLAS reads when the command loads it."""

from __future__ import annotations

import os
import subprocess
import sys

from quadsitl.cli import BLAS_THREAD_VARS

# what the command's process sees once the entry point is imported and numpy is loaded
PROBE = ("import os, quadsitl.cli, numpy; "
         "print(' '.join(os.environ[v] for v in quadsitl.cli.BLAS_THREAD_VARS))")


def _probe(env: dict[str, str]) -> list[str]:
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                         timeout=60, check=True)
    return out.stdout.split()


def test_one_thread_by_default() -> None:
    env = {k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARS}
    assert _probe(env) == ["1"] * len(BLAS_THREAD_VARS)


def test_the_callers_choice_is_kept() -> None:
    env = {k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARS}
    env["OPENBLAS_NUM_THREADS"] = "2"
    assert _probe(env) == ["2", "1", "1"]
