"""ε continuation for fem's wrinkled class solves: each ε of a decreasing sweep started from the previous
ε's minimum on the same mesh, against the solver's own start (the threshold mode), counted in Newton
steps and factorizations (tried / failed); the minimum reached (U, half-waves across) says whether the
continuation stayed on the branch the own start finds.

    python benchmarks/wrinkled_fem_eps_continuation.py [TIER:]LEVEL EPS1,EPS2,... [L]

(TIER ci unless given, e.g. ``standard:-1``.)

One JSON line per (ε, y-class, start).  Counts are load-independent.
"""

from __future__ import annotations

import json
import sys
import time

from solvers.api import Resolution, Scene
from solvers.fem.fvk import FvKProblem
from solvers.fem.wrinkled import class_solve as C
from solvers.fem.wrinkled import wrinkle_nodes
from solvers.fem.wrinkled.field import WrinkledField, wrinkle_count


def pattern(p: FvKProblem, res, mesh) -> tuple[float, int]:
    """(λ, half-waves across) of ζ(0, y) (``wrinkled.field.wrinkle_count``)."""
    lam, n = wrinkle_count(*WrinkledField(mesh[0], mesh[1], p.raw(res.q), 0.0).center_profile())
    return float(lam), int(n)


def main() -> None:
    tier, _, level_text = sys.argv[1].rpartition(":")
    tier, level = tier or "ci", int(level_text)
    epss = [float(e) for e in sys.argv[2].split(",")]
    L = float(sys.argv[3]) if len(sys.argv) > 3 else 8.0
    prev: dict[int, dict] = {}
    for eps in epss:
        scene = Scene(state="wrinkled", eps=eps, T=0.01, nu=0.4, L=L)
        mesh = wrinkle_nodes(scene.L, Resolution(tier, level))
        for py in (1, -1):
            runs = [("own", None)] + ([("continued", prev[py])] if py in prev else [])
            for start, raw in runs:
                c0 = time.process_time()
                if raw is None:
                    cs = C.solve_class(scene, [mesh], py)
                    p, res = cs.problem, cs.result
                else:
                    cs = C.solve_class(scene, [mesh], py, start_raw=raw)  # from the previous ε's minimum
                    p, res = cs.problem, cs.result
                print(json.dumps({"eps": eps, "tier": tier, "level": level, "py": py, "start": start,
                                  "its": res.iterations,
                                  "fact": res.factorizations, "failed": res.failed_factorizations,
                                  "converged": res.converged, "U": repr(res.energy),
                                  "lambda_half_waves": pattern(p, res, mesh),
                                  "cpu": round(time.process_time() - c0, 1)}), flush=True)
                if start == "own":
                    own_raw = p.raw(res.q)
            prev[py] = own_raw  # continue from the own-start minimum (the branch the solver reports)


if __name__ == "__main__":
    main()
