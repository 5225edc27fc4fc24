"""Peak resident memory of fem wrinkled ci 0 solves in one process (ε = 2e-7; L̃ = 8, 4, 16 in turn), with
glibc's default allocator or with a fixed mmap threshold (RESULTS_wrinkled_fem.md §13, issue 22).

    python benchmarks/memory_fem_wrinkled_sequence.py plain|mmap

Prints the resident size after each solve, the peak so far (``ru_maxrss``) and the CPU seconds.
"""

from __future__ import annotations

import ctypes
import resource
import sys
import time

from repro.executors import release_freed_memory
from solvers import get_solver
from solvers.api import Resolution, Scene

M_MMAP_THRESHOLD = -3  # glibc's mallopt parameter


def resident_mb() -> int:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) // 1024 for line in f if line.startswith("VmRSS"))


def main() -> None:
    if sys.argv[1:] == ["mmap"]:
        print("mallopt", ctypes.CDLL("libc.so.6").mallopt(M_MMAP_THRESHOLD, 256 * 1024))
    fem = get_solver("fem")
    c0 = time.process_time()
    for L in (8.0, 4.0, 16.0):
        sol = fem.solve(Scene(state="wrinkled", eps=2e-7, L=L), Resolution("ci", 0))
        del sol
        release_freed_memory()
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024
        print(f"L = {L:g}: resident after {resident_mb()} MB, peak so far {peak} MB", flush=True)
    print(f"cpu {time.process_time() - c0:.1f} s")


if __name__ == "__main__":
    main()
