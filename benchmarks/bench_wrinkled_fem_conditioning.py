"""Condition of the Newton systems of the fem wrinkled state from ε ≈ ε_c down to ε = 1e-11.

ci −2 mesh, y-even class, start ``sine3``: at the returned minimum, the 1-norm condition estimate of
the Jacobi-scaled Hessian (what Newton factorizes) and of the unscaled one, and the achieved relative
Newton decrement.

    python benchmarks/bench_wrinkled_fem_conditioning.py
"""

from __future__ import annotations

import time

import scipy.sparse as sp
import scipy.sparse.linalg as spla

from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as wr
from solvers.fem.linalg import condition_estimate


def main() -> None:
    mesh = [wr.wrinkle_nodes(8.0, Resolution("ci", -2))]
    for eps in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11):
        scene = Scene(state="wrinkled", eps=eps, start="sine3")
        t0 = time.perf_counter()
        cs = wr.solve_class(scene, mesh, 1)
        H = cs.problem.hessian(cs.result.q)
        try:
            cond_unscaled = condition_estimate(H, spla.splu(sp.csc_matrix(H)).solve)
        except RuntimeError:
            cond_unscaled = float("nan")
        print(f"eps={eps:.0e}: converged={cs.result.converged} its={cs.result.iterations} "
              f"decrement={cs.result.decrement:.1e} cond(scaled)={cs.condition:.2e} "
              f"cond(unscaled)={cond_unscaled:.2e} gain={cs.planar_energy - cs.energy:.3e} "
              f"t={time.perf_counter() - t0:.1f}s")


if __name__ == "__main__":
    main()
