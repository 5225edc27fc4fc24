"""CHOLMOD's OpenMP runtime runs one thread unless the user asks for more (``solvers.NATIVE_THREADS``):
its team only spun on 2 cores (benchmarks/bench_omp_threads.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

CHILD = """
import os
import solvers
import numpy as np, scipy.sparse as sp
from solvers.fem.linalg import SPDSolver
A = sp.random(400, 400, 0.02, format="csc", random_state=0)
A = (A @ A.T + 10 * sp.identity(400)).tocsc()
assert SPDSolver().factor(A) is not None
print(len(os.listdir("/proc/self/task")), os.environ["OMP_THREAD_LIMIT"])
"""


def _threads(env_extra: dict[str, str]) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_THREAD_LIMIT", "OPENBLAS_NUM_THREADS",
                                                            "OMP_NUM_THREADS")}
    env.update(env_extra)
    out = subprocess.run([sys.executable, "-c", CHILD], cwd=ROOT, env=env, capture_output=True, text=True,
                         check=True)
    return out.stdout.split()


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="counts threads in /proc")
def test_a_factorization_starts_no_thread_team_by_default():
    # OpenBLAS on one thread too, so that the count is CHOLMOD's OpenMP team alone (4 before the limit)
    n, limit = _threads({"OPENBLAS_NUM_THREADS": "1"})
    assert (int(n), limit) == (1, "1")


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="counts threads in /proc")
def test_the_users_thread_limit_is_kept():
    _, limit = _threads({"OMP_THREAD_LIMIT": "2"})
    assert limit == "2"
