"""Benchmark (not a test): one CHOLMOD factorization of the fem wrinkled Hessian, and which BLAS did it.

    python benchmarks/bench_cholmod_blas.py [--level 0] [--shift 1.0] [--repeat 4]
    LD_PRELOAD=/usr/lib/x86_64-linux-gnu/blas/libblas.so.3 python benchmarks/bench_cholmod_blas.py
    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_cholmod_blas.py

The matrix is the Jacobi-scaled Hessian S H S + shift·I of the benchmark scene (t/W = 4e-5, T̃ = 0.01,
L̃ = 8, ν = 0.4; y-even quadrant class) at the relaxed ``sine8`` start on ci ``--level`` — the matrix a
shifted Newton step of ``fem.newton.minimize`` factors (the shift makes it positive definite there).
CHOLMOD's supernodal kernels are dense BLAS calls, so its speed is the BLAS's: Debian's libcholmod links
``libblas.so.3``, which the alternatives system points at the reference (netlib) BLAS unless OpenBLAS
is installed (``.ci/run`` installs ``libopenblas0-pthread``).  ``LD_PRELOAD`` of the netlib library
forces the reference BLAS for comparison; the library that served is printed from /proc/self/maps.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.sparse as sp

from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as W
from solvers.fem.fvk import FvKProblem, state_parities
from solvers.fem.linalg import SPDSolver
from solvers.fem.wrinkled.starts import planar_state, relaxed_start, seed_zeta


def blas_libraries() -> list[str]:
    """The BLAS shared objects mapped into this process (other than NumPy's and SciPy's own)."""
    with open("/proc/self/maps") as fh:
        paths = {line.split()[-1] for line in fh if "blas" in line.lower()}
    libs = {p for p in paths if p.startswith("/")}
    return sorted(p for p in libs if "site-packages" not in p)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--level", type=int, default=0)
    ap.add_argument("--shift", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=4)
    args = ap.parse_args()
    scene = Scene.from_thickness(4e-5, T=0.01, nu=0.4, state="wrinkled", L=8.0, start="sine8")
    x, y = W.wrinkle_nodes(scene.L, Resolution("ci", args.level))
    pb = FvKProblem(x, y, nu=scene.nu, T=scene.T, B=scene.bending_modulus, loading=scene.loading,
                    parities=state_parities(1, 1))
    solver = SPDSolver()
    q = relaxed_start(pb, planar_state(pb, solver), seed_zeta(pb, "sine8", 1, 0, None)[0], solver)
    S = sp.diags(1.0 / np.sqrt(pb.reference_diagonal()))
    H = sp.csr_matrix(S @ pb.hessian(q) @ S) + args.shift * sp.identity(pb.n)
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        ok = solver.factor(H) is not None
        times.append(time.perf_counter() - t0)
    print(f"ci {args.level:+d}: n = {pb.n}, nnz = {H.nnz}, method = {solver.method}, "
          f"positive definite = {ok}")
    print(f"factorization: best {min(times):.3f} s, median {float(np.median(times)):.3f} s of {args.repeat}")
    print("BLAS:", ", ".join(blas_libraries()) or "none mapped")


if __name__ == "__main__":
    main()
