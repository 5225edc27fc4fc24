"""Benchmark (not a test): whole wrinkled solves under three thread settings of the native libraries.

    python benchmarks/bench_omp_threads.py [--solver fem] [--level -1] [--repeat 2] [--variants default ...]

CHOLMOD (Debian's libcholmod, linked against GNU OpenMP) starts a team of OpenMP threads at its first
numeric factorization even with ``OMP_NUM_THREADS=1`` (it asks for its own thread count); only
``OMP_THREAD_LIMIT`` caps it.  Each variant runs one solve of the benchmark scene (t/W = 4e-5, T̃ = 0.01,
L̃ = 8, ν = 0.4) in a fresh process, one after the other, and prints wall time, CPU time of the whole
process (every thread), the threads the process had at the end, and U (the variants must agree).
Run it alone on the machine (``uptime`` before and after).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

#: "default" is what a process had before ``solvers.NATIVE_THREADS`` (no limit); since then a process
#: with no variable set gets OMP_THREAD_LIMIT=1, i.e. the "omp_limit1" row.
VARIANTS = {
    "default": {"OMP_THREAD_LIMIT": "64"},
    "blas1": {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"},
    "omp_limit1": {"OMP_THREAD_LIMIT": "1"},
    "blas1+omp_limit1": {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "OMP_THREAD_LIMIT": "1"},
}

CHILD = """
import json, os, resource, sys, time
from solvers import get_solver
from solvers.api import Resolution, Scene
scene = Scene.from_thickness(4e-5, state="wrinkled", T=0.01)
w, c = time.perf_counter(), time.process_time()
sol = get_solver(sys.argv[1]).solve(scene, Resolution("ci", int(sys.argv[2])))
print(json.dumps({"wall": time.perf_counter() - w, "cpu": time.process_time() - c,
                  "threads": len(os.listdir("/proc/self/task")), "converged": bool(sol.meta.converged),
                  "iterations": int(sol.meta.iterations), "U": float(sol.energy)}))
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--solver", default="fem")
    ap.add_argument("--level", type=int, default=-1)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--variants", nargs="*", default=list(VARIANTS), choices=list(VARIANTS))
    a = ap.parse_args()
    print(f"load before: {os.getloadavg()[0]:.2f}")
    for rep in range(a.repeat):
        for name in a.variants:
            env = VARIANTS[name]
            full = {k: v for k, v in os.environ.items()
                    if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_THREAD_LIMIT")}
            full.update(env)
            out = subprocess.run([sys.executable, "-c", CHILD, a.solver, str(a.level)], env=full,
                                 capture_output=True, text=True, check=True).stdout.strip().splitlines()[-1]
            print(json.dumps({"variant": name, "repeat": rep, **json.loads(out)}), flush=True)
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
