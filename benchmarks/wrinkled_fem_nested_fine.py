"""fem on the fine tiers, nested (``solvers.fem.wrinkled.eps_chain.solve_class_fine``) step by step: the
ε chain of the class PY (1: y-even, -1: y-odd) on standard COARSE down to EPS, then the minimum prolonged
to standard FINE and Newton there (each solve with newton's 200-step cap), with its history (U − U_final,
decrement, shift μ, step α).  L̃ = 8, T̃ = 0.01, ν = 0.4.  The chain's minima are kept in /tmp/s8/ (a rerun
reads them back).  Counts, not timings.

    python benchmarks/wrinkled_fem_nested_fine.py EPS COARSE FINE PY     # e.g. 1.5e-8 -1 0 1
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

KEPT = "/tmp/s8"


def main(eps: float, lc: int, lf: int, py: int) -> None:
    scene = Scene(state="wrinkled", L=8.0, nu=0.4, T=0.01, eps=eps)
    mc = W.wrinkle_nodes(scene.L, Resolution("standard", lc))
    mf = W.wrinkle_nodes(scene.L, Resolution("standard", lf))
    print("coarse", [a.size for a in mc], "fine", [a.size for a in mf], flush=True)
    os.makedirs(KEPT, exist_ok=True)
    solver, raw = SPDSolver(), None
    for e in C.chain(eps):
        f = f"{KEPT}/chain_{lc}_{py}_{e:.4g}.npz"
        if os.path.exists(f):
            raw = dict(np.load(f))
            print("kept", e, flush=True)
            continue
        t0 = time.process_time()
        cs = solve_class(scene.replace(eps=e), [mc], py, solver=solver, start_raw=raw)
        print(f"coarse eps={e:.4g} conv={cs.result.converged} it={cs.result.iterations} U={cs.energy:.15g} "
              f"cpu={time.process_time() - t0:.0f}", flush=True)
        raw = cs.raw
        np.savez(f, **raw)
    t0 = time.process_time()
    cs = solve_class(scene, [mc, mf], py, start_raw=raw)
    r = cs.result
    print(f"nested: {cs.info} conv={r.converged} U={cs.energy:.15g} cpu={time.process_time() - t0:.0f} "
          f"fact={r.factorizations} {r.message}", flush=True)
    for i, h in enumerate(r.history):
        print(f"   {i:3d} U-Ufin={h['U'] - cs.energy: .3e} dec={h['decrement']:.2e} mu={h['mu']:.1e} "
              f"a={h['alpha']:.3g}")
    np.savez(f"{KEPT}/nested_{lf}_{py}_{eps:.4g}.npz", **cs.raw)


if __name__ == "__main__":
    main(float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]))
