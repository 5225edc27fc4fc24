"""One class solve (y-even) of the benchmark scene (t/W = 4e-5, T̃ = 0.01, L̃ = 8) and its Newton history,
one line per iteration: U − U_final, decrement, shift μ, step α.

The ad hoc script `fhist.py` of benchmarks/RESULTS_wrinkled_fem.md §7 (session of 2026-12-15, idle
machine; the numbers entered in commit 09d8c6d, the script in b145a9e), moved here verbatim (only put
under a ``__main__`` guard, so that importing it runs nothing).  Run from the repository root:

    python benchmarks/wrinkled_fem_newton_history.py LEVEL [START]      # §7: LEVEL = 0

NOTE: it drives (and some variants monkeypatch) the fem wrinkled solver's internals as they were in
that session; names or signatures may have moved since — check them against the commit above
(`git worktree add /tmp/wt <commit>`) before rerunning.  Heavy: minutes per solve on 2 cores.
"""
# ruff: noqa: E401, E501, E702, F401 -- kept verbatim (an ad hoc script's style)
import sys, time, math, numpy as np
from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as W

if __name__ == "__main__":
    lev = int(sys.argv[1]); start = sys.argv[2] if len(sys.argv) > 2 else "default"
    scene = Scene.from_thickness(4e-5, T=0.01, nu=0.4, state='wrinkled', L=8.0, start=start)
    mesh = W.wrinkle_nodes(scene.L, Resolution('ci', lev))
    t0 = time.perf_counter()
    cs = W.solve_class(scene, [mesh], 1)
    print("wall", time.perf_counter() - t0, cs.result.converged, cs.result.iterations, cs.result.message)
    U0 = cs.energy
    for i, h in enumerate(cs.result.history):
        print(f"{i:3d} U-Ufin={h['U']-U0: .3e} dec={h['decrement']:.2e} mu={h['mu']:.1e} alpha={h['alpha']:.3g}")
