"""One factorization of the fem wrinkled start's scaled Hessian (indefinite), each kind CHOLMOD offers:
supernodal LLᵀ at shifts μ (fails while Ĥ + μI is indefinite) and simplicial LDLᵀ (exists; its negative
pivots count the negative eigenvalues), CPU seconds each; then the three lowest eigenvalues.

    python benchmarks/wrinkled_fem_factor_kinds.py TIER LEVEL T_OVER_W

(RESULTS_wrinkled_fem.md §13: ``ci 0 4e-5``, the benchmark scene.)  Time it only on an idle machine.
"""

from __future__ import annotations

import sys
import time

import scipy.sparse as sp
import scipy.sparse.linalg as spla
from sksparse.cholmod import CholmodNotPositiveDefiniteError, analyze

from solvers.api import Resolution, Scene
from solvers.fem.fvk import FvKProblem, state_parities
from solvers.fem.linalg import SPDSolver
from solvers.fem.wrinkled import class_solve as C
from solvers.fem.wrinkled import wrinkle_nodes
from solvers.fem.wrinkled.starts import planar_state, relaxed_start, seed_zeta, threshold_mode


def main() -> None:
    tier, level, t = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    sc = Scene.from_thickness(t, state="wrinkled")
    x, y = wrinkle_nodes(sc.L, Resolution(tier, level))
    p = FvKProblem(x, y, nu=sc.nu, T=sc.T, B=sc.bending_modulus, loading=sc.loading,
                   parities=state_parities(1, 1))
    solver = SPDSolver()
    q_plane = planar_state(p, solver)
    _, mode = threshold_mode(p, q_plane)
    cz, _ = seed_zeta(p, sc.start, 1, sc.seed, mode)
    q0 = relaxed_start(p, q_plane, cz, solver)
    S = sp.diags(C._scale(p, "jacobi", None))
    H = sp.csc_matrix(S @ p.hessian(q0) @ S)
    H.sort_indices()
    print(f"unknowns {H.shape[0]}, nonzeros {H.nnz}")
    sym = analyze(H)
    for mu in (0.0, 1e-4, 1e-2, 1e-1, 1.0):
        c0 = time.process_time()
        try:
            sym.cholesky(H + mu * sp.identity(H.shape[0], format="csc"))
            ok = "factored"
        except CholmodNotPositiveDefiniteError:
            ok = "failed (indefinite)"
        print(f"supernodal LLᵀ, μ = {mu:g}: {ok}, {time.process_time() - c0:.3f} s")
    simp = analyze(H, mode="simplicial")
    for _ in range(2):
        c0 = time.process_time()
        F = simp.cholesky(H)
        print(f"simplicial LDLᵀ: {time.process_time() - c0:.3f} s")
    D = F.D()
    print(f"negative pivots {(D < 0).sum()}, min D {D.min():.3g}")
    print("lowest eigenvalues", spla.eigsh(H, k=3, sigma=-5.0, which="LM", return_eigenvectors=False))


if __name__ == "__main__":
    main()
