"""Benchmark (not a test): do the two tension-field routes converge to the same x*_TFT and U_TFT?

Run:  flock /tmp/ribbon-heavy.lock python -u benchmarks/bench_tension_field_cross.py

Default scene (L̃ = 8, ν = 0.4, load control, clamped).  For each solve, the harness's own observables
(``repro.states.observe``, the same code for both solvers): x*_TFT = the first distance from the
clamp where the smaller principal stress σ₂ on the midline falls below θ·T̃, for θ = 1e-5 (the harness's
``TAUT_THRESHOLD``) and larger θ (to show how the definition matters); the energy gain
(U_plane − U_TFT)/|U_plane| on the same mesh; U_TFT/T̃²; Δ̃(0)/T̃.  Rows: fem on ci −1 … +1, dmesh on
ci −1 … +2 at T̃ = 0.01, and dmesh at T̃ = 1e-4 (its small-strain limit: the Green–Lagrange terms are
O(T̃)) on ci 0, +1.  Wall times: the shared 2-core machine.
"""

from __future__ import annotations

import time

import numpy as np

from repro.observables import N_S, TAUT_THRESHOLD, first_crossing, sigma2_mid
from repro.states import observe
from solvers import get_solver
from solvers.api import Resolution, Scene

THETAS = (TAUT_THRESHOLD, 1e-3, 1e-2)
RUNS = [("fem", 0.01, lv) for lv in (-1, 0, 1)] + [("dmesh", 0.01, lv) for lv in (-1, 0, 1, 2)] \
    + [("dmesh", 1e-4, lv) for lv in (0, 1)]


def main() -> None:
    print("| solver | T̃ | level | triangles | converged | wall s | "
          + " | ".join(f"x*(θ={t:g})" for t in THETAS)
          + " | gain fraction | U/T̃² | Δ̃(0)/T̃ |")
    print("|" + "---|" * (9 + len(THETAS) - 3 + 3))
    for name, T, lev in RUNS:
        sc = Scene(state="tension_field", T=T)
        res = Resolution("ci", lev)
        t0 = time.perf_counter()
        sol = get_solver(name).solve(sc, res)
        wall = time.perf_counter() - t0
        o, _ = observe(sol)
        s = np.linspace(0.0, sc.L / 2, N_S)
        v = sigma2_mid(sol, s)
        xs = [first_crossing(lambda t: sigma2_mid(sol, t), s, v, th) for th in THETAS]
        gain = (o["U_plane"] - o["U"]) / abs(o["U_plane"])
        print(f"| {name} | {T:g} | {lev:+d} | {res.n_triangles(sc.L)} | {sol.meta.converged} | {wall:.1f} | "
              + " | ".join(f"{x:.4f}" for x in xs)
              + f" | {gain:.3e} | {o['U_over_T2']:.5f} | {o['delta_center_over_T']:.4f} |", flush=True)


if __name__ == "__main__":
    main()
