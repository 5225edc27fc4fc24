"""Peak and retained resident memory of one fem wrinkled solve (issue 22; RESULTS_wrinkled_fem.md §13).

    python benchmarks/memory_fem_wrinkled_one.py LEVEL L [EPS]     (ci tier; EPS default 2e-7)

Prints the peak (``ru_maxrss``), the resident size after the solution is dropped and the C heap trimmed,
and the bytes held by fem's Hessian-structure cache (``ElementAssembler``).  Runs on older commits too
(the cache lived in ``solvers.fem.fvk`` before ``fvk_assembly``): check one out and run this file there.
"""

from __future__ import annotations

import gc
import resource
import sys

from repro.executors import release_freed_memory
from solvers import get_solver
from solvers.api import Resolution, Scene

try:
    from solvers.fem.fvk_assembly import ElementAssembler
except ImportError:  # before the split of solvers/fem/fvk.py
    from solvers.fem.fvk import ElementAssembler


def resident_mb() -> int:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) // 1024 for line in f if line.startswith("VmRSS"))


def main() -> None:
    level, L = int(sys.argv[1]), float(sys.argv[2])
    eps = float(sys.argv[3]) if len(sys.argv) > 3 else 2e-7
    sol = get_solver("fem").solve(Scene(state="wrinkled", eps=eps, L=L), Resolution("ci", level))
    converged = sol.meta.converged
    del sol
    gc.collect()
    release_freed_memory()
    cache = sum(a.nbytes for a in ElementAssembler._cache.values()) // 2**20
    print(f"ci {level:+d}, L = {L:g}, eps = {eps:g}: converged {converged}, "
          f"peak {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024} MB, "
          f"resident after {resident_mb()} MB, structure cache {cache} MB")


if __name__ == "__main__":
    main()
