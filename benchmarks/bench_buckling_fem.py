"""Benchmark and convergence study of the fem ``buckling`` state (ε_c at L̃ = 8, ν = 0.4).

Run:  ``flock /tmp/ribbon-heavy.lock python benchmarks/bench_buckling_fem.py``   (≈ 3 min on 2 cores)

Sections (levels of the ``ci`` tier; each level halves the mesh size):
  plate    — plate mesh refined (graded and uniform), prestress fixed at the finest planar level;
  planar   — planar mesh refined, plate mesh fixed;
  solve    — ``buckling.solve`` as shipped (both refined together): ε_c, wall time, observables;
  form     — full bending form vs the pure Laplacian ∫(Δζ)² under plate refinement;
  aspect   — ε_c against L̃;
  elements — BFS / Argyris / Morley against a Legendre–Ritz reference on the tension-dominated plate.
For three successive levels the observed order is p = log₂(Δ₁/Δ₂) and the Richardson estimate
ε_∞ = ε₂ + Δ₂/(2^p − 1); it is reported only when Δ₁, Δ₂ have the same sign (else "n/a").
"""

from __future__ import annotations

import math
import time

from solvers.api import Resolution, Scene
from solvers.fem import buckling as bk

SCENE = Scene(state="buckling", L=8.0, nu=0.4, T=0.01, n_modes=4)
_PRESTRESS: dict[tuple[float, int], object] = {}


def prestress(L: float, level: int):
    if (L, level) not in _PRESTRESS:
        _PRESTRESS[L, level] = bk.planar_prestress(SCENE.replace(L=L), Resolution("ci", level))[0]
    return _PRESTRESS[L, level]


def richardson(values: list[float]) -> tuple[float, float]:
    e0, e1, e2 = values[-3:]
    d1, d2 = e1 - e0, e2 - e1
    if d2 == 0 or d1 / d2 <= 0:
        return float("nan"), float("nan")
    p = math.log2(d1 / d2)
    return e2 + d2 / (2.0**p - 1.0), p


def one(L: float, plate_level: int, planar_level: int, mesh: str = "graded", form: str = "full"):
    x, y = bk.plate_nodes(L, Resolution("ci", plate_level), mesh)
    t0 = time.perf_counter()
    th = bk.threshold(L, SCENE.nu, prestress(L, planar_level), x, y, n_modes=2, form=form)
    return th, len(x) - 1, len(y) - 1, time.perf_counter() - t0


def series(tag: str, rows: list[tuple[str, float]]) -> None:
    vals = [v for _, v in rows]
    if len(vals) >= 3:
        einf, p = richardson(vals)
        if math.isnan(einf):
            print(f"  {tag}: Richardson n/a (non-monotone differences)")
        else:
            errs = ", ".join(f"{k}: {abs(v - einf) / einf * 100:.3f}%" for k, v in rows)
            print(f"  {tag}: eps_inf = {einf:.6e}, observed order p = {p:.2f}; estimated errors {errs}")


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--sections", default="plate,planar,solve,form,aspect,elements")
    sections = ap.parse_args().sections.split(",")
    L = SCENE.L
    if "plate" in sections:
        plate_study(L)
    if "planar" in sections:
        planar_study(L)
    if "solve" in sections:
        solve_study()
    if "form" in sections:
        form_study(L)
    if "aspect" in sections:
        aspect_study()
    if "elements" in sections:
        element_study()


def element_study() -> None:
    """Tension-dominated plate (s_xx = 1, s_yy = −0.05, ℓ = 2, clamped/free): elements vs Legendre–Ritz."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the test helpers hold the reference
    from tests.solvers.fem import test_buckling as tb

    print("== elements, tension-dominated plate (ℓ = 2, β = 0.05, ν = 0.4) ==")
    for n in (16, 24, 32):
        print(f"  Ritz n={n:2d}: mu1={tb.ritz_threshold(tb.ELL, tb.NU, 1.0, -tb.BETA, n)[0]:.7e}", flush=True)
    for n in (4, 8, 16, 32):
        p, Qx, Qy = tb.bfs_plate(tb.ELL, n)
        print(f"  BFS     n={n:2d} dofs={Qx.shape[1] * Qy.shape[1]:6d}: "
              f"mu1={tb.bfs_tension_mu(n)[0]:.7e}", flush=True)
    for name, ns in (("argyris", (4, 8, 16)), ("morley", (4, 8, 16, 32, 64))):
        for n in ns:
            mu, nd = tb.skfem_tension_mu(name, n)
            print(f"  {name:7s} n={n:2d} dofs={nd:6d}: mu1={mu[0]:.7e}", flush=True)
    for n in (8, 16, 32):
        print(f"  BFS laplacian-form n={n:2d}: mu1={tb.bfs_tension_mu(n, 'laplacian')[0]:.7e}", flush=True)
    for n in (16, 24):
        mu1 = tb.ritz_threshold(tb.ELL, tb.NU, 1.0, -tb.BETA, n, 'laplacian')[0]
        print(f"  Ritz laplacian-form n={n:2d}: mu1={mu1:.7e}")


def plate_study(L: float) -> None:
    print("== plate refinement (prestress: planar ci+1) ==")
    for mesh, levels in (("graded", (-2, -1, 0, 1)), ("uniform", (-2, -1, 0, 1))):
        rows = []
        for lev in levels:
            th, nx, ny, dt = one(L, lev, 1, mesh)
            rows.append((f"ci{lev:+d}", float(th.mu[0])))
            print(f"  {mesh:7s} ci{lev:+d} nx={nx:4d} ny={ny:3d} dofs={th.n_dofs:6d} eps_c={th.mu[0]:.6e} "
                  f"cert={th.certificate['certified']} eigen_t={dt:5.1f}s", flush=True)
        series(mesh, rows)


def planar_study(L: float) -> None:
    print("== planar refinement (plate: graded ci+0) ==")
    rows = []
    for lev in (-2, -1, 0, 1):
        th, *_ = one(L, 0, lev)
        rows.append((f"ci{lev:+d}", float(th.mu[0])))
        print(f"  planar ci{lev:+d}: eps_c={th.mu[0]:.6e}", flush=True)
    series("planar", rows)


def solve_study() -> None:
    print("== solve() as shipped ==")
    rows = []
    for lev in (-2, -1, 0, 1):
        t0 = time.perf_counter()
        sol = bk.solve(SCENE, Resolution("ci", lev))
        dt = time.perf_counter() - t0
        sc = {k: round(v, 4) for k, v in sol.diagnostics.items() if k != "eps_c"}
        print(f"  ci{lev:+d}: eps_c={sol.spectrum.values[0]:.6e} wall={dt:5.1f}s "
              f"converged={sol.meta.converged} values={[f'{v:.5e}' for v in sol.spectrum.values]} "
              f"kinds={sol.spectrum.kinds}\n      {sc}", flush=True)
        rows.append((f"ci{lev:+d}", float(sol.spectrum.values[0])))
    series("solve", rows)


def form_study(L: float) -> None:
    print("== bending form (prestress planar ci+1) ==")
    for lev in (-1, 0, 1):
        out = []
        for form in ("full", "laplacian"):
            th, *_ = one(L, lev, 1, form=form)
            out.append(f"{form}={th.mu[0]:.6e}")
        print(f"  plate ci{lev:+d}: " + "  ".join(out), flush=True)


def aspect_study() -> None:
    print("== aspect ratio (plate and planar ci+0) ==")
    for L_ in (2.0, 4.0, 8.0, 16.0):
        th, *_ = one(L_, 0, 0)
        print(f"  L={L_:5.1f}: eps_c={th.mu[0]:.6e} cert={th.certificate['certified']}", flush=True)


if __name__ == "__main__":
    main()
