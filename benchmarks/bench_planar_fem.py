"""Accuracy and cost of the fem planar state versus mesh size (a script, not a timed test).

Observables of the planar state at L̃ = 8, ν = 0.4, T̃ = 0.01, load control (Part II, Fig. 2; Part I):

  * x*      distance from the clamp where σ_yy changes sign (tensile next to the clamp, compressive beyond),
  * x_max   distance from the clamp of the maximal compression −σ_yy,
  * peak    max(−σ_yy)/T̃,
  * U       enthalpy (units of Y W²),

each for the midline σ_yy(x, 0) and for the width average ⟨σ_yy⟩_y(x).  The error of each is measured
against a Richardson extrapolation from three solves with the default grading whose mesh size halves
twice, up to the paper's density (tier "paper": 6.95e5 triangles on the L̃ = 8 sheet), with the order
observed from the same three solves.  Also compares the sparse solvers of the reduced system.

Usage (heavy: run under the shared lock)::

    flock /tmp/ribbon-heavy.lock python benchmarks/bench_planar_fem.py [--quick] [--no-solvers]

The profile observables need the profile to be smooth: the sampled stress of a P2 solution is piecewise
linear and discontinuous across elements, so x_max (a stationary point) is taken from a least-squares
Chebyshev fit of the sampled profile over d ∈ [D_LO, D_HI], which averages the element-scale jumps
(O(h²)) instead of landing on one of them; x* and the peak are taken from the same fit.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev as C

from solvers.api import TIERS, Resolution, Scene, Solution

__all__ = ["midline_syy", "width_average_syy", "ProfileObservables", "profile_observables", "observables"]

#: Window of distances from the clamp (units of W) over which the profile is fitted; it holds x* and
#: x_max at L̃ = 8, ν = 0.4 and keeps clear of the clamp line (d = 0) and the symmetry line.
D_LO, D_HI = 0.2, 1.8
FIT_DEGREE = 24
N_SAMPLES = 1200

_GAUSS_Y, _GAUSS_W = np.polynomial.legendre.leggauss(4)


def midline_syy(sol: Solution, d: np.ndarray) -> np.ndarray:
    """σ_yy(L̃/2 − d, 0): transverse stress on the midline at distance d from the clamp (units of Y)."""
    d = np.asarray(d, dtype=float)
    return sol.sample_stress(sol.scene.L / 2.0 - d, np.zeros_like(d))[1]


def width_average_syy(sol: Solution, d: np.ndarray, n_panels: int = 128) -> np.ndarray:
    """⟨σ_yy⟩_y = ∫_{−1/2}^{1/2} σ_yy(L̃/2 − d, y) dy, composite 4-point Gauss–Legendre (units of Y).

    Panels are graded like cos-spacing towards y = ±1/2, where the stress varies fastest.
    """
    d = np.atleast_1d(np.asarray(d, dtype=float))
    edges = -0.5 * np.cos(np.linspace(0.0, np.pi, n_panels + 1))
    a, b = edges[:-1], edges[1:]
    yq = (0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * _GAUSS_Y[None]).ravel()
    wq = (0.5 * (b - a)[:, None] * _GAUSS_W[None]).ravel()
    X = np.repeat(sol.scene.L / 2.0 - d, yq.size)
    Y = np.tile(yq, d.size)
    return sol.sample_stress(X, Y)[1].reshape(d.size, yq.size) @ wq


@dataclass(frozen=True)
class ProfileObservables:
    """x*, x_max (units of W), peak compression max(−σ_yy)/T̃ and the rms residual of the fit / T̃."""

    x_star: float
    x_max: float
    peak: float
    fit_rms: float


def profile_observables(sol: Solution, profile=midline_syy) -> ProfileObservables:
    """x*, x_max and peak compression of σ_yy(d) from a Chebyshev least-squares fit over [D_LO, D_HI]."""
    T = sol.scene.T
    d = np.linspace(D_LO, D_HI, N_SAMPLES)
    v = profile(sol, d) / T
    fit = C.Chebyshev.fit(d, v, FIT_DEGREE, domain=[D_LO, D_HI])
    rms = float(np.sqrt(np.mean((fit(d) - v) ** 2)))
    roots = fit.roots()
    roots = np.sort(roots[(np.abs(roots.imag) < 1e-9) & (roots.real > D_LO) & (roots.real < D_HI)].real)
    x_star = float(roots[0]) if roots.size else float("nan")
    crit = fit.deriv().roots()
    crit = crit[(np.abs(crit.imag) < 1e-9) & (crit.real > x_star) & (crit.real < D_HI)].real
    if crit.size:
        j = int(np.argmin(fit(crit)))
        x_max, peak = float(crit[j]), float(-fit(crit[j]))
    else:
        x_max = peak = float("nan")
    return ProfileObservables(x_star=x_star, x_max=x_max, peak=peak, fit_rms=rms)


def observables(sol: Solution) -> dict[str, float]:
    """All benchmark observables of one solution, as a flat dict."""
    mid = profile_observables(sol, midline_syy)
    avg = profile_observables(sol, width_average_syy)
    return {
        "x_star_mid": mid.x_star,
        "x_max_mid": mid.x_max,
        "peak_mid": mid.peak,
        "x_star_avg": avg.x_star,
        "x_max_avg": avg.x_max,
        "peak_avg": avg.peak,
        "U": float(sol.energy),
        "fit_rms_mid": mid.fit_rms,
        "fit_rms_avg": avg.fit_rms,
    }


OBSERVABLES = ("x_star_mid", "x_max_mid", "peak_mid", "x_star_avg", "x_max_avg", "peak_avg", "U")


def _solve_timed(scene: Scene, res: Resolution, **kw) -> tuple[Solution, float]:
    from solvers.fem.planar import solve_planar

    t0 = time.perf_counter()
    sol = solve_planar(scene, res, **kw)
    return sol, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="stop at tier standard (no paper-tier reference)")
    ap.add_argument("--no-solvers", action="store_true", help="skip the linear-solver comparison")
    ap.add_argument("--smoke", action="store_true", help="tiny ladder (seconds), to check the script")
    args = ap.parse_args()
    scene = Scene(state="planar", L=8.0, nu=0.4, T=0.01, loading="load", clamp="clamped")
    # Densities (fraction of the paper's): ci−2 … ci+1 = 1/1024 … 1/16, standard = 1/8, paper−1 = 1/4,
    # standard+1 = 1/2, paper = 1.  Each level halves h.
    ladder = [Resolution("ci", lv) for lv in (-2, -1, 0, 1)]
    ladder += [Resolution("standard", 0), Resolution("paper", -1)]
    if args.smoke:
        ladder = [Resolution("ci", lv) for lv in (-3, -2, -1)]
        args.quick = True
    if not args.quick:
        ladder += [Resolution("standard", 1), Resolution("paper", 0)]
    rows = []
    for res in ladder:
        sol, wall = _solve_timed(scene, res)
        obs = observables(sol)
        rows.append((res, sol, wall, obs))
        print(f"# solved {res.key():>10s}  {sol.meta.n_dofs:8d} dofs  {wall:7.2f} s", flush=True)

    # Reference: Richardson extrapolation from three solves whose h halves twice (ci+1 → paper−1 → paper,
    # or ci+0 → ci+1 → paper−1 with --quick), with the order observed from the same three.
    # Key: log2 of the density relative to the paper's (−4, −2, 0 for ci+1, paper−1, paper).
    by_density = {round(np.log2(TIERS[res.tier] * 4.0**res.level)): obs for res, _, _, obs in rows}
    finest = max(by_density)
    trio = [by_density[finest - 4], by_density[finest - 2], by_density[finest]]
    ref: dict[str, float] = {}
    order: dict[str, float] = {}
    for k in OBSERVABLES:
        f1, f2, f3 = (o[k] for o in trio)
        num, den = f2 - f1, f3 - f2
        p = np.log(num / den) / np.log(2.0) if den != 0 and num / den > 0 else float("nan")
        # Use the observed order if it is plausible; otherwise P2's nominal order 2 for these quantities.
        p_use = p if np.isfinite(p) and 0.5 < p < 6 else 2.0
        order[k] = p
        ref[k] = f3 + (f3 - f2) / (2.0**p_use - 1.0)

    print("\n## Reference (Richardson extrapolation, h ratio 2)\n")
    print("| observable | finest | reference | observed order | finest − reference |")
    print("|---|---|---|---|---|")
    for k in OBSERVABLES:
        fin = by_density[finest][k]
        print(f"| {k} | {fin:.8g} | {ref[k]:.8g} | {order[k]:.2f} | {fin - ref[k]:.2e} |")

    print("\n## Relative error vs DOFs (load control, L̃ = 8, ν = 0.4, T̃ = 0.01, default grading, quarter)")
    print("\nwall = mesh + assembly + solve + Solution (not the observables).\n")
    head = "| resolution | triangles (full) | DOFs | wall [s] | " + " | ".join(OBSERVABLES) + " |"
    print(head)
    print("|" + "---|" * (4 + len(OBSERVABLES)))
    for res, sol, wall, obs in rows:
        errs = " | ".join(f"{abs(obs[k] - ref[k]) / abs(ref[k]):.1e}" for k in OBSERVABLES)
        print(f"| {res.key()} | {res.n_triangles(scene.L)} | {sol.meta.n_dofs} | {wall:.2f} | {errs} |")

    if not args.quick:
        # Independent mesh family: refined towards the free edges too (the corner singularity), at the
        # paper's density.  Its distance from the reference bounds what Richardson cannot see.
        from solvers.fem.mesh import Grading

        cross = Grading(c_x=0.1, q_x=1.0, c_y=0.05, q_y=0.7, growth_x=0.0, cells_ratio=1.5)
        sol, wall = _solve_timed(scene, Resolution("paper", 0), grading=cross)
        obs = observables(sol)
        print(f"\n## Cross-check: paper density, another grading ({cross})\n")
        print("| observable | value | relative difference from reference |")
        print("|---|---|---|")
        for k in OBSERVABLES:
            print(f"| {k} | {obs[k]:.8g} | {abs(obs[k] - ref[k]) / abs(ref[k]):.1e} |")

    print("\n## P3 elements (same meshes, same reference)\n")
    print(head)
    print("|" + "---|" * (4 + len(OBSERVABLES)))
    for res in [Resolution("ci", lv) for lv in ((-3,) if args.smoke else (-1, 0, 1))]:
        sol, wall = _solve_timed(scene, res, element="P3")
        obs = observables(sol)
        errs = " | ".join(f"{abs(obs[k] - ref[k]) / abs(ref[k]):.1e}" for k in OBSERVABLES)
        print(f"| P3 {res.key()} | {res.n_triangles(scene.L)} | {sol.meta.n_dofs} | {wall:.2f} | {errs} |")

    print("\n## Values\n")
    print("| resolution | " + " | ".join(OBSERVABLES) + " |")
    print("|" + "---|" * (1 + len(OBSERVABLES)))
    for res, _, _, obs in rows:
        print(f"| {res.key()} | " + " | ".join(f"{obs[k]:.7g}" for k in OBSERVABLES) + " |")

    if not args.no_solvers:
        _compare_solvers(scene, smoke=args.smoke)


def _compare_solvers(scene: Scene, smoke: bool = False) -> None:
    """Time the reduced-system solve alone for each linear solver on a ladder of sizes."""
    import scipy.sparse as sp

    from solvers.fem import planar

    print("\n## Linear solvers (reduced system only; median of 3, 1 run above 2e5 DOFs)\n")
    labels = {"splu": "splu (MMD_AT_PLUS_A)", "spsolve": "spsolve (COLAMD)",
              "cholmod": "CHOLMOD (scikit-sparse)", "pyamg-cg": "CG + pyamg SA"}
    print("| resolution | DOFs | " + " | ".join(f"{labels[m]} [s]" for m in planar.LINEAR_SOLVERS)
          + " | max rel. diff |")
    print("|---|---|" + "---|" * len(planar.LINEAR_SOLVERS) + "---|")
    captured: dict[str, tuple[sp.csr_matrix, np.ndarray]] = {}
    original = planar._solve_spd

    def capture(A, b, method):
        captured["sys"] = (A, b)
        return original(A, b, method)

    sizes = (Resolution("ci", 0), Resolution("ci", 1), Resolution("standard", 0), Resolution("standard", 1))
    if smoke:
        sizes = (Resolution("ci", -2),)
    for res in sizes:
        planar._solve_spd = capture
        try:
            planar.solve_planar(scene, res)
        finally:
            planar._solve_spd = original
        A, b = captured["sys"]
        times, sols = {}, {}
        for m in planar.LINEAR_SOLVERS:
            ts = []
            for _ in range(3 if A.shape[0] < 200_000 else 1):
                t0 = time.perf_counter()
                try:
                    z = original(A, b, m)
                except ImportError:
                    z = None
                ts.append(time.perf_counter() - t0)
            times[m] = float(np.median(ts)) if z is not None else float("nan")
            sols[m] = z
        zs = [z for z in sols.values() if z is not None]
        diff = max(np.linalg.norm(z - zs[0]) / np.linalg.norm(zs[0]) for z in zs)
        cells = " | ".join(f"{times[m]:.3f}" for m in planar.LINEAR_SOLVERS)
        print(f"| {res.key()} | {A.shape[0]} | {cells} | {diff:.1e} |", flush=True)


if __name__ == "__main__":
    main()
