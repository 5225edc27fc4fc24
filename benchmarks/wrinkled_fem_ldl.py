"""Modified-LDLᵀ Newton (``solvers.fem.newton_ldl``) against the shifted Newton (``newton.minimize``) on
fem's wrinkled class solves: iterations, factorizations (tried / failed), convergence, U, CPU s.

    python benchmarks/wrinkled_fem_ldl.py [CASES] [METHODS]

CASES: comma-separated ``eps:level:L[:tier]`` (tier ci unless given), default the seven scenes of
``wrinkled_fem_factorization_counts.py``; METHODS: comma-separated of ``shifted``, ``ldl``, ``ldl+nc``
(default all three).  One JSON line per (case, y-class, method).  Counts are load-independent; CPU
seconds (this process, all threads) only mean something on an idle machine.
"""

from __future__ import annotations

import json
import sys
import time

from solvers.api import Resolution, Scene
from solvers.fem import newton, newton_ldl
from solvers.fem import wrinkled as W
from solvers.fem.wrinkled import class_solve

CASES = "1e-7:-1:8,2e-7:-1:8,4e-7:-1:8,2e-7:-1:16,1.5873e-8:-1:8,1e-7:0:8,2e-7:0:8"
METHODS = {
    "shifted": newton.minimize,
    "ldl": newton_ldl.minimize_ldl,
    "ldl+nc": lambda *a, **k: newton_ldl.minimize_ldl(*a, negative_curvature=True, **k),
}


def main() -> None:
    cases = sys.argv[1] if len(sys.argv) > 1 else CASES
    methods = (sys.argv[2] if len(sys.argv) > 2 else ",".join(METHODS)).split(",")
    for case in cases.split(","):
        eps, lev, L, *tier = case.split(":")
        scene = Scene(state="wrinkled", eps=float(eps), T=0.01, nu=0.4, L=float(L))
        mesh = W.wrinkle_nodes(scene.L, Resolution(tier[0] if tier else "ci", int(lev)))
        for py in (1, -1):
            for name in methods:
                class_solve.minimize = METHODS[name]  # the module that calls it
                c0, w0 = time.process_time(), time.perf_counter()
                cs = W.solve_class(scene, [mesh], py)
                r = cs.result
                print(json.dumps({"case": case, "py": py, "method": name, "its": r.iterations,
                                  "fact": r.factorizations, "failed": r.failed_factorizations,
                                  "converged": r.converged, "U": repr(cs.energy),
                                  "cpu": round(time.process_time() - c0, 1),
                                  "wall": round(time.perf_counter() - w0, 1), "msg": r.message[:80]}),
                      flush=True)


if __name__ == "__main__":
    main()
