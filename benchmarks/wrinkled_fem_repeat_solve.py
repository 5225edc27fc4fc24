"""`solve_wrinkled` REPEATS times in one process (the second and later with the Hessian structures
cached), printing wall time, U, the certificate and the iteration count.

The ad hoc script `one.py` of benchmarks/RESULTS_wrinkled_fem.md §10 (session of 2026-12-20; before: main
at 1739c3c, after: d60558b), moved here verbatim (only put under a ``__main__`` guard, so that importing
it runs nothing).  Run from the repository root:

    python benchmarks/wrinkled_fem_repeat_solve.py EPS LEVEL [L] [REPEATS]   # §10: 2e-7 0 8 2

NOTE: it drives (and some variants monkeypatch) the fem wrinkled solver's internals as they were in
that session; names or signatures may have moved since — check them against the commit above
(`git worktree add /tmp/wt <commit>`) before rerunning.  Heavy: minutes per solve on 2 cores.
"""
# ruff: noqa: E401, E501, E702 -- kept verbatim (an ad hoc script's style)
import sys, time
from solvers.api import Resolution, Scene
from solvers.fem.wrinkled import solve_wrinkled

if __name__ == "__main__":
    eps = float(sys.argv[1]); lev = int(sys.argv[2]); L = float(sys.argv[3]) if len(sys.argv) > 3 else 8.0
    scene = Scene(state='wrinkled', eps=eps, T=0.01, nu=0.4, L=L)
    for rep in range(int(sys.argv[4]) if len(sys.argv) > 4 else 1):
        t0 = time.perf_counter(); sol = solve_wrinkled(scene, Resolution('ci', lev)); w = time.perf_counter() - t0
        c = sol.certificate
        print(f"eps={eps} lev={lev} wall={w:.2f} U={sol.energy:.15e} cert={c.certified} nneg={c.n_negative} grad={c.gradient_norm:.3e} its={sol.meta.iterations}")
