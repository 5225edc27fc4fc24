"""Newton steps of fem's ε chain (``solvers.fem.wrinkled.eps_chain``) point by point, for a chain ratio R:
the class PY (1: y-even, -1: y-odd) of L̃ = 8, T̃ = 0.01, ν = 0.4 on the standard tier's LEVEL mesh, from
EPS_TOP down to EPS, each point from the previous minimum with the ci tier's 200-step cap.  Counts, not
timings (the CPU seconds printed are under whatever load there is).

    python benchmarks/wrinkled_fem_chain_ratio.py EPS LEVEL PY R     # e.g. 2e-9 -2 1 1.6
"""

from __future__ import annotations

import sys
import time

from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as W
from solvers.fem.linalg import SPDSolver
from solvers.fem.wrinkled import eps_chain as C
from solvers.fem.wrinkled.class_solve import solve_class


def main(eps: float, level: int, parity_y: int, ratio: float) -> None:
    C.RATIO = ratio
    scene = Scene(state="wrinkled", L=8.0, nu=0.4, T=0.01, eps=eps)
    mesh = W.wrinkle_nodes(scene.L, Resolution("standard", level))
    solver, raw, total, t00 = SPDSolver(), None, 0, time.process_time()
    for e in C.chain(eps):
        t0 = time.process_time()
        cs = solve_class(scene.replace(eps=e), [mesh], parity_y, solver=solver, start_raw=raw)
        total += cs.result.iterations
        print(f"R={ratio} eps={e:.4g} conv={cs.result.converged} it={cs.result.iterations} "
              f"U={cs.energy:.15g} cpu={time.process_time() - t0:.0f}", flush=True)
        raw = cs.raw
    print(f"R={ratio} total steps {total} cpu {time.process_time() - t00:.0f}")


if __name__ == "__main__":
    main(float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]))
