"""Successful and failed factorizations (count, seconds) per class solve over seven scenes × two
y-classes.  `VAR=A` only has an effect in a copy where `newton.minimize` divides μ by 10 after an
expanded step when VAR=A (one line; not part of the code).

The ad hoc script `var.py` of benchmarks/RESULTS_wrinkled_fem.md §10 (session of 2026-12-20; entered in
commit d60558b), moved here verbatim (only put under a ``__main__`` guard, so that importing it runs
nothing).  Run from the repository root:

    [VAR=A] OPENBLAS_NUM_THREADS=1 python benchmarks/wrinkled_fem_factorization_counts.py [N_CASES]

NOTE: it drives (and some variants monkeypatch) the fem wrinkled solver's internals as they were in
that session; names or signatures may have moved since — check them against the commit above
(`git worktree add /tmp/wt <commit>`) before rerunning.  Heavy: minutes per solve on 2 cores.
"""
# ruff: noqa: E401, E501, E701, E702, F401 -- kept verbatim (an ad hoc script's style)
import sys, time, os
import numpy as np
from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as W
from solvers.fem import linalg as LA

if __name__ == "__main__":
    log = []
    orig = LA.SPDSolver.factor
    def factor(self, K):
        t = time.perf_counter(); f = orig(self, K); log.append((time.perf_counter() - t, f is not None)); return f
    LA.SPDSolver.factor = factor
    cases = [(1e-7, -1, 8.0), (2e-7, -1, 8.0), (4e-7, -1, 8.0), (2e-7, -1, 16.0), (1.5873e-8, -1, 8.0), (1e-7, 0, 8.0), (2e-7, 0, 8.0)]
    if len(sys.argv) > 1: cases = cases[:int(sys.argv[1])]
    tot = 0
    for eps, lev, L in cases:
        scene = Scene(state='wrinkled', eps=eps, T=0.01, nu=0.4, L=L)
        mesh = W.wrinkle_nodes(scene.L, Resolution('ci', lev))
        for py in (1, -1):
            log.clear(); t0 = time.perf_counter()
            cs = W.solve_class(scene, [mesh], py)
            wall = time.perf_counter() - t0; tot += wall
            ok = [t for t, s in log if s]; bad = [t for t, s in log if not s]
            print(f"VAR={os.environ.get('VAR','base')} eps={eps:.3g} lev={lev} L={L} py={py:+d} its={cs.result.iterations:3d} conv={cs.result.converged} ok={len(ok)} ({sum(ok):.1f}s) fail={len(bad)} ({sum(bad):.1f}s) wall={wall:.1f} U={cs.energy:.13e}", flush=True)
    print("total", round(tot, 1))
