"""The converged value of the branch that the nested solve ends on: its certified minimum carried on.

``solve_nested`` carries the lowest branch of its coarse level to the finer ones, and escapes from a
saddle only on its last level; a branch reached by that escape (ζ free in y) is never refined.  This
script does the nested iteration level by level (``refine_branch``, then ``classify_branches``: the
certificate and, from a saddle, the escape) and carries the *certified* branch of each level to the next,
so that the last levels give the converged value of the branch found on the earlier ones.

    PYTHONPATH=.:benchmarks python benchmarks/wrinkled_fem_nested_escaped.py [--tw 4e-5] [--rows 6 10.8 21.6]
        [--xcells 0.125]

Per level: rows per period, the branch's label, certified, half-waves, λ, A, U_plane − U, and the relative
change of λ, A and U_plane − U to the last level.
"""

from __future__ import annotations

import argparse
import os
import time

from solvers.api import Resolution, Scene, budget_clock
from solvers.fem.wrinkled.certificate import classify_branches
from solvers.fem.wrinkled.class_solve import solve_class
from solvers.fem.wrinkled.driver import Y_PARITIES, best_branch, finish_wrinkled
from solvers.fem.wrinkled.ladder import ladder_levels
from solvers.fem.wrinkled.nested import refine_branch

from bench_wrinkled_fem import centre_observables


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tw", type=float, default=4e-5)
    ap.add_argument("--rows", type=float, nargs="+", default=[6.0, 10.8, 21.6])
    ap.add_argument("--xcells", type=float, default=0.125)
    args = ap.parse_args()
    scene = Scene.from_thickness(args.tw, T=0.01, nu=0.4, state="wrinkled", L=8.0)
    print(f"scene: t/W = {args.tw}, eps = {scene.eps:.6e}, rows = {args.rows}, xcells = {args.xcells}, "
          f"load {os.getloadavg()[0]:.2f}", flush=True)
    deadline = budget_clock() + 4000.0
    levels = ladder_levels(scene, tuple(args.rows), x_cells_per_y=args.xcells)
    rows = []
    branch, mesh = None, None
    for i, lev in enumerate(levels):
        t = time.perf_counter()
        here = (lev.x, lev.y)
        if branch is None:
            solves = [solve_class(scene, [here], py, deadline=deadline) for py in Y_PARITIES]
        else:
            solves = [refine_branch(scene, branch, mesh, lev, deadline=deadline)]
        solves, certs, _ = classify_branches(scene, here, solves, deadline=deadline)
        best = best_branch(solves, certs)
        branch, mesh = solves[best], here
        sol = finish_wrinkled(scene, Resolution("ci", 0), here, [branch], scaling="jacobi", t0=t,
                              deadline=deadline)
        lam, A = centre_observables(sol)
        gain = sol.reference_planar_energy - sol.energy
        rows.append((lev.rows_per_period, branch.label, certs[best][0].certified, lam, A, gain))
        print(f"level {i}: {lev.nx} x {lev.ny}, rows/period {lev.rows_per_period:.2f}, {branch.label}, "
              f"certified {certs[best][0].certified}, lambda {lam:.6f}, A {A:.6e}, U_plane - U {gain:.6e}, "
              f"{time.perf_counter() - t:.1f} s, load {os.getloadavg()[0]:.2f}", flush=True)
    ref = rows[-1]
    for r in rows:
        print(f"rows {r[0]:.2f}: lambda {r[3] / ref[3] - 1:+.2%}, A {r[4] / ref[4] - 1:+.2%}, "
              f"U_plane - U {r[5] / ref[5] - 1:+.2%} against the last level")


if __name__ == "__main__":
    main()
