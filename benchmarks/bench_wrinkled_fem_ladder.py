"""Nested iteration on a wavelength-sized ladder (``solvers.fem.wrinkled.nested``), fem wrinkled state.

Per level: nx, ny, rows per period 2λ_exp/h, DOFs, Newton steps, numeric factorizations (tried / failed),
wall time and time per step; then λ, A, U, the gain U_plane − U and the certificate of the result.

    python benchmarks/bench_wrinkled_fem_ladder.py [--tw 4e-5] [--rows 6 10.8] [--xcells 0.25 0.25]
        [--no-reseed] [--L 8] [--T 0.01]
"""

from __future__ import annotations

import argparse
import os
import time

from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as wr
from solvers.fem.wrinkled.ladder import expected_wavelength
from solvers.fem.wrinkled import nested as wn
from solvers.fem.wrinkled.nested import solve_nested

from bench_wrinkled_fem import centre_observables


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tw", type=float, default=4e-5)
    ap.add_argument("--L", type=float, default=8.0)
    ap.add_argument("--T", type=float, default=0.01)
    ap.add_argument("--rows", type=float, nargs="+", default=[6.0, 10.8])
    ap.add_argument("--xcells", type=float, nargs="+", default=None)
    ap.add_argument("--no-reseed", action="store_true")
    ap.add_argument("--start", default="default")
    ap.add_argument("--fine-rtol", type=float, default=1e-9)
    ap.add_argument("--history", action="store_true", help="print the finest level's Newton history")
    ap.add_argument("--budget", type=float, default=None, help="wrinkled.driver.TIME_BUDGET (s) for this run")
    ap.add_argument("--no-relax", action="store_true", help="wrinkled.nested.RELAX_PROLONGED = False")
    args = ap.parse_args()
    if args.no_relax:
        wn.RELAX_PROLONGED = False
    if args.budget is not None:
        wr.driver.TIME_BUDGET = args.budget  # read where it is defined (nested reads driver.TIME_BUDGET)
    scene = Scene.from_thickness(args.tw, T=args.T, nu=0.4, state="wrinkled", L=args.L, start=args.start)
    print(f"scene: t/W = {args.tw}, eps = {scene.eps:.6e}, T = {scene.T}, L = {scene.L}, "
          f"lambda_exp = {expected_wavelength(scene):.5f}, rows = {args.rows}, xcells = {args.xcells}, "
          f"load {os.getloadavg()[0]:.2f}", flush=True)
    t0, c0 = time.perf_counter(), time.process_time()
    xc = None if args.xcells is None else (tuple(args.xcells) if len(args.xcells) > 1 else args.xcells[0])
    sol = solve_nested(scene, Resolution("ci", 0), rows=tuple(args.rows), x_cells_per_y=xc,
                       reseed=not args.no_reseed, fine_rtol=args.fine_rtol)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print("level | nx x ny | rows/period | DOFs | steps (to 1e-7) | fact (failed) | wall s | s/step | "
          "CPU s | CPU s/step | lambda")
    for i, r in enumerate(sol.meta.extra["ladder"]):
        per = r["wall_time"] / max(r["steps"], 1)
        print(f"{i} | {r['nx']} x {r['ny']} | {r['rows_per_period']:.2f} | {r['dofs']} | {r['steps']} "
              f"({r['steps_to_certificate_rtol']}) | "
              f"{r['factorizations']} ({r['failed_factorizations']}) | {r['wall_time']:.1f} | {per:.3f} | "
              f"{r['cpu_time']:.1f} | {r['cpu_time'] / max(r['steps'], 1):.3f} | "
              f"{r['wavelength']:.5f}")
    if args.history:
        hist = sol.meta.extra["ladder"][-1]["history"]
        for k, (U, dec, mu, alpha) in enumerate(hist):
            print(f"  step {k:3d}: U - U_end = {U - sol.energy: .3e}, decrement {dec:.2e}, mu {mu:.1e}, "
                  f"alpha {alpha:g}")
    lam, A = centre_observables(sol)
    gain = sol.reference_planar_energy - sol.energy
    threads = os.environ.get("OPENBLAS_NUM_THREADS")
    print(f"wall {wall:.1f} s, CPU {cpu:.1f} s (OPENBLAS_NUM_THREADS={threads}), "
          f"load {os.getloadavg()[0]:.2f}, converged = {sol.meta.converged}, "
          f"Newton steps on the finest level (all its classes, escape included) = "
          f"{sum(int(v) for k, v in sol.diagnostics.items() if k.startswith('iterations_y_'))}: "
          + ", ".join(f"{k} = {v:.0f}" for k, v in sol.diagnostics.items() if k.startswith("iterations_y_")))
    print(f"lambda = {lam:.6f}, A = {A:.6e}, U = {sol.energy:.13e}, U_plane - U = {gain:.6e}, "
          f"rows per period = {2 * lam / sol.h_across:.2f}")
    print(f"certificate: {sol.certificate}")
    for b in sol.branches:
        print(f"  branch {b.label}: U = {b.energy:.13e}, lambda = {b.wavelength:.5f}, half-waves = "
              f"{b.n_wrinkles}, certified = {b.certified}, n_negative = {b.n_negative}")


if __name__ == "__main__":
    main()
