"""Benchmark of the fem wrinkled state: t/W = 4e-5, T̃ = 0.01, L̃ = 8, ν = 0.4 (Part II, Sec. III: the
thickest sheet of the paper's range), on a resolution ladder of the ``ci`` tier.

For each level: wall time, certificate, λ (zero crossings of ζ(0, y) nearest y = 0, Part II Sec. V),
A = max |ζ(0, y)|, U, the gain U_plane − U on the same mesh, rows per wavelength λ/h_across, and each
branch (y-parity class).  The relative change to the finest level is the convergence study behind
``solvers.fem.wrinkled.ROWS_NEEDED``.

    python benchmarks/bench_wrinkled_fem.py [--levels -2 -1 0] [--start default] [--eps-ratio R]

(``--eps-ratio R`` replaces the thickness by ε = R·1e-6, the ci scenes' ε_c convention.)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from solvers.api import Resolution, Scene
from solvers.fem.wrinkled import solve_wrinkled
from solvers.fem.wrinkled.field import wrinkle_count


def centre_observables(sol) -> tuple[float, float]:
    """(λ, A) of ζ(0, y): λ = |y⁺ − y⁻|, the zero crossings bracketing the crest nearest the centre
    (``wrinkled.field.wrinkle_count``, the harness's rule for both parities), A = max |ζ(0, y)|."""
    y = np.linspace(-0.5, 0.5, 20001)
    z = sol.sample_displacement(np.zeros_like(y), y)[2]
    return wrinkle_count(y, z)[0], float(np.abs(z).max())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", type=int, nargs="+", default=[-2, -1, 0])
    ap.add_argument("--start", default="default")
    ap.add_argument("--eps-ratio", type=float, default=None)
    ap.add_argument("--tier", default="ci")
    args = ap.parse_args()
    if args.eps_ratio is None:
        scene = Scene.from_thickness(4e-5, T=0.01, nu=0.4, state="wrinkled", L=8.0, start=args.start)
    else:
        scene = Scene(state="wrinkled", eps=args.eps_ratio * 1e-6, T=0.01, nu=0.4, L=8.0, start=args.start)
    print(f"scene: eps = {scene.eps:.6e}, T = {scene.T}, L = {scene.L}, nu = {scene.nu}, "
          f"start = {scene.start}")
    rows = []
    for lev in args.levels:
        res = Resolution(args.tier, lev)
        t0 = time.perf_counter()
        sol = solve_wrinkled(scene, res)
        wall = time.perf_counter() - t0
        lam, A = centre_observables(sol)
        gain = sol.reference_planar_energy - sol.energy
        d = sol.diagnostics
        rows.append((lev, lam, A, sol.energy, gain))
        print(f"\n{res.key()}: nx = {d['nx']:.0f}, ny = {d['ny']:.0f}, wall {wall:.1f} s, "
              f"converged = {sol.meta.converged}, n_dofs (classes) = {sol.meta.n_dofs}")
        print(f"  certificate: {sol.certificate}")
        print(f"  lambda = {lam:.6f}, A = {A:.6e}, U = {sol.energy:.12e}, U_plane - U = {gain:.6e}, "
              f"rows per lambda = {lam / sol.h_across:.2f}, "
              f"eps_c(mesh) = {d.get('eps_c_mesh', float('nan')):.4e}")
        print(f"  condition(scaled Hessian) = {d['condition_scaled_hessian']:.3e}, "
              f"decrement = {d['newton_decrement']:.2e}, "
              f"full-space gradient = {d['full_space_gradient']:.2e}")
        for b in sol.branches:
            print(f"  branch {b.label}: U = {b.energy:.12e}, lambda = {b.wavelength:.5f}, "
                  f"half-waves = {b.n_wrinkles}, certified = {b.certified}, n_negative = {b.n_negative}")
        print("  " + ", ".join(f"{k} = {v:.4g}" for k, v in d.items()
                               if k.startswith(("iterations", "wall"))))
    if len(rows) > 1:
        lev_f, lam_f, A_f, U_f, g_f = rows[-1]
        print(f"\nrelative change to the finest level ({lev_f:+d}):")
        for lev, lam, A, U, g in rows[:-1]:
            print(f"  level {lev:+d}: lambda {abs(lam / lam_f - 1):.2e}, A {abs(A / A_f - 1):.2e}, "
                  f"U {abs(U / U_f - 1):.2e}, U_plane - U {abs(g / g_f - 1):.2e}")


if __name__ == "__main__":
    main()
