"""CHOLMOD orderings and modes on the scaled ci 0 Hessian of the benchmark scene (3 factorizations each),
then which ones detect an indefinite matrix, at shifts 0, 1e-6, 1e-3.  Needs scikit-sparse.

The ad hoc script `ord5.py` of benchmarks/RESULTS_wrinkled_fem.md §7 (session of 2026-12-15, idle machine;
the numbers entered in commit 09d8c6d, the script in b145a9e), moved here verbatim (only put under a
``__main__`` guard, so that importing it runs nothing).  Run from the repository root:

    python benchmarks/wrinkled_fem_cholmod_orderings.py

NOTE: it drives (and some variants monkeypatch) the fem wrinkled solver's internals as they were in
that session; names or signatures may have moved since — check them against the commit above
(`git worktree add /tmp/wt <commit>`) before rerunning.
One planar solve and 24 factorizations of the ci 0 Hessian.
"""
# ruff: noqa: E401, E501, E701, E702, E741 -- kept verbatim (an ad hoc script's style)
import time, numpy as np, scipy.sparse as sp
from sksparse.cholmod import analyze
from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as W
from solvers.fem.fvk import FvKProblem, state_parities
from solvers.fem.linalg import SPDSolver
from solvers.fem.wrinkled.starts import planar_state

if __name__ == "__main__":
    scene = Scene.from_thickness(4e-5, T=0.01, nu=0.4, state='wrinkled', L=8.0)
    x, y = W.wrinkle_nodes(8.0, Resolution('ci', 0))
    p = FvKProblem(x, y, nu=scene.nu, T=scene.T, B=scene.bending_modulus, loading=scene.loading, parities=state_parities(1, 1))
    q = planar_state(p, SPDSolver())
    q[p.slices["zeta"]] += 1e-4 * np.random.default_rng(0).standard_normal(p.slices["zeta"].stop - p.slices["zeta"].start)
    s = 1/np.sqrt(p.reference_diagonal()); S = sp.diags(s)
    H = sp.csr_matrix(S @ p.hessian(q) @ S); print("nnz", H.nnz)
    K = sp.csc_matrix(H + 1.0*sp.identity(p.n, format="csr")); K.sort_indices(); print("nnz K", K.nnz)
    for om, mode in [("default","supernodal"),("nesdis","simplicial"),("metis","supernodal"),("nesdis","supernodal"),("amd","supernodal")]:
        a = analyze(K, ordering_method=om, mode=mode)
        ts=[]
        for r in range(3):
            t=time.perf_counter(); f = a.cholesky(K)
            if mode=="simplicial": f.D()
            ts.append(time.perf_counter()-t)
        print(om, mode, ["%.3f"%v for v in ts])
    from sksparse.cholmod import CholmodNotPositiveDefiniteError
    I = sp.identity(p.n, format="csr")
    for shift in [0.0, 1e-6, 1e-3]:
        K = sp.csc_matrix(H + shift*I); K.sort_indices()
        for om, mode in [("default","supernodal"),("nesdis","supernodal"),("metis","supernodal")]:
            a = analyze(K, ordering_method=om, mode=mode)
            t=time.perf_counter()
            try:
                a.cholesky(K); ok=True
            except CholmodNotPositiveDefiniteError:
                ok=False
            print("shift", shift, om, mode, ok, "%.3f"%(time.perf_counter()-t))
