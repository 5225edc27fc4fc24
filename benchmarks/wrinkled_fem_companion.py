"""fem on the fine tiers from a companion mesh (``solvers.fem.wrinkled.eps_chain.companion_mesh``), step by
step: the ε chain of the class PY (1: y-even, -1: y-odd) on a mesh with the x lines of standard XL and the
y lines of standard YL, down to EPS (CAP steps per solve, default ``eps_chain.MAX_ITERATIONS``), then its
minimum prolonged to standard FINE and Newton there, with its history (U − U_final, decrement, shift μ,
step α).  XL = YL = FINE − 1 is nested iteration on the level below.  L̃ = 8, T̃ = 0.01, ν = 0.4.  The
chain's minima are kept in /tmp/s8/ (a rerun reads them back).  Counts, not timings.

    python benchmarks/wrinkled_fem_companion.py EPS XL YL FINE PY [CAP]   # e.g. 3.7e-9 -2 0 0 1
    python benchmarks/wrinkled_fem_companion.py 3.7e-9 -1 -1 0 1 200      # nested, RESULTS §15
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as W
from solvers.fem.linalg import SPDSolver
from solvers.fem.wrinkled import eps_chain as C
from solvers.fem.wrinkled.class_solve import solve_class
from solvers.fem.wrinkled.field import prolong

KEPT = "/tmp/s8"


def main(eps: float, xl: int, yl: int, lf: int, py: int, cap: int = C.MAX_ITERATIONS) -> None:
    scene = Scene(state="wrinkled", L=8.0, nu=0.4, T=0.01, eps=eps)
    mc = (W.wrinkle_nodes(scene.L, Resolution("standard", xl))[0],
          W.wrinkle_nodes(scene.L, Resolution("standard", yl))[1])
    mf = W.wrinkle_nodes(scene.L, Resolution("standard", lf))
    print("companion", [a.size for a in mc], "fine", [a.size for a in mf], flush=True)
    os.makedirs(KEPT, exist_ok=True)
    solver, raw, total = SPDSolver(), None, 0
    for e in C.chain(eps):
        f = f"{KEPT}/mixed_{xl}_{yl}_{py}_{cap}_{e:.4g}.npz"
        if os.path.exists(f):
            raw = dict(np.load(f))
            print("kept", e, flush=True)
            continue
        t0 = time.process_time()
        cs = solve_class(scene.replace(eps=e), [mc], py, solver=solver, start_raw=raw, max_iterations=cap)
        total += cs.result.iterations
        print(f"companion eps={e:.4g} conv={cs.result.converged} it={cs.result.iterations} "
              f"U={cs.energy:.15g} cpu={time.process_time() - t0:.0f}", flush=True)
        raw = cs.raw
        np.savez(f, **raw)
    print("companion chain steps", total, flush=True)
    t0 = time.process_time()
    cs = solve_class(scene, [mf], py, start_raw=prolong(raw, mc, mf), max_iterations=cap)
    r = cs.result
    print(f"fine: it={r.iterations} conv={r.converged} U={cs.energy:.15g} cpu={time.process_time() - t0:.0f} "
          f"fact={r.factorizations} {r.message}", flush=True)
    for i, h in enumerate(r.history):
        if i < 10 or i % 10 == 0:
            print(f"   {i:3d} U-Ufin={h['U'] - cs.energy: .3e} dec={h['decrement']:.2e} mu={h['mu']:.1e} "
                  f"a={h['alpha']:.3g}")


if __name__ == "__main__":
    main(float(sys.argv[1]), *map(int, sys.argv[2:7]))
