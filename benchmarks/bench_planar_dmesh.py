"""Planar state on the dmesh: wall time and discretization error vs number of triangles.

Run (heavy: share the machine):
    flock /tmp/ribbon-heavy.lock python benchmarks/bench_planar_dmesh.py             # convergence table
    flock /tmp/ribbon-heavy.lock python benchmarks/bench_planar_dmesh.py --linear    # factorization timings
    flock /tmp/ribbon-heavy.lock python benchmarks/bench_planar_dmesh.py --timing    # whole-solve timings

Scene: L̃ = 8, ν = 0.4, T̃ = 0.01, load control, clamped (the paper's planar reference, Part II Fig. 3A).
Observables (distances from the clamp x = L̃/2, along the midline y = 0):
  x*      first zero of σ_yy(x, 0) (linear root of the vertex values),
  x_max   location of the minimum of σ_yy(x, 0) (parabola through the three vertex values around it),
  peak    max(−σ_yy(x, 0))/T̃ (from the same parabola),
  peak_yavg  max(−⟨σ_yy(x, y)⟩_y)/T̃, the width average of Part II Fig. 3B (sampled on a grid near x_max),
  U       enthalpy U = E − 2 T W a.
Levels are Resolution("paper", level), level −5 … 0 (each level ×4 triangles, h/2).  The reference is the
Richardson extrapolation of the two finest levels with the order p observed on the three finest,
q_ref = q₀ + (q₀ − q₋₁)/(2^p − 1); the errors of the coarser levels are then fitted as C hᵖ (np.polyfit on
log–log data) to give the observed order.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from solvers.api import Resolution, Scene
from solvers.dmesh.planar import solve_planar


def midline_observables(sol) -> dict[str, float]:
    """x*, x_max, peak compression/T̃ from σ_yy at the mesh vertices on y = 0 (they form a mesh row)."""
    X = sol.points
    row = np.flatnonzero(np.abs(X[:, 1]) < 1e-12)
    xs = np.sort(X[row, 0])
    d = sol.scene.L / 2 - xs[::-1]  # distance from the clamp, increasing
    s = sol.sample_stress(xs[::-1], 0 * xs)[1] / sol.scene.T
    k = int(np.argmax(s < 0))
    xstar = d[k - 1] + (d[k] - d[k - 1]) * s[k - 1] / (s[k - 1] - s[k])
    i = int(np.argmin(s))
    x3, s3 = d[i - 1 : i + 2], s[i - 1 : i + 2]
    a, b, c = np.polyfit(x3, s3, 2)
    xm = -b / (2 * a)
    # Part II, Fig. 3B plots max_x(−⟨σ_yy(x, y)⟩_y): the width-average, sampled near x_max (midpoint rule)
    dd = np.linspace(max(xm - 0.4, 0.0), xm + 0.4, 161)
    ny = 400
    yy = (np.arange(ny) + 0.5) / ny - 0.5
    Xg, Yg = np.meshgrid(sol.scene.L / 2 - dd, yy, indexing="ij")
    avg = sol.sample_stress(Xg.ravel(), Yg.ravel())[1].reshape(Xg.shape).mean(axis=1) / sol.scene.T
    return {
        "x*": float(xstar),
        "x_max": float(xm),
        "peak": float(-(c - b * b / (4 * a))),
        "peak_yavg": float(-avg.min()),
        "U": float(sol.energy),
    }


def convergence(levels: list[int], scene: Scene) -> None:
    rows = []
    for lev in levels:
        res = Resolution("paper", lev)
        t = time.perf_counter()
        sol = solve_planar(scene, res)
        wall = time.perf_counter() - t
        obs = midline_observables(sol)
        rows.append((lev, sol.meta.extra["n_triangles_full_equivalent"], wall, sol, obs))
        tm = sol.meta.extra["timings"]
        print(f"level {lev:+d}: {rows[-1][1]:>8d} triangles  wall {wall:7.2f} s  "
              f"newton {sol.meta.iterations}  "
              f"residual {sol.meta.residual:.1e}  converged {sol.meta.converged}  "
              + "  ".join(f"{k} {v:.4g}" for k, v in obs.items())
              + "  [" + ", ".join(f"{k} {v:.2f}" for k, v in tm.items()) + "]", flush=True)
    print()
    h = np.array([math.sqrt(r[1]) ** -1 for r in rows])
    if len(rows) < 3:
        return
    for key in ("x*", "x_max", "peak", "peak_yavg", "U"):
        q = np.array([r[4][key] for r in rows])
        d1, d2 = q[-2] - q[-3], q[-1] - q[-2]
        p = math.log(abs(d1 / d2), 2) if d1 * d2 > 0 and d2 != 0 else float("nan")
        ref = q[-1] + d2 / (2**p - 1) if math.isfinite(p) else q[-1]
        err = np.abs(q - ref) / abs(ref)
        fit = np.polyfit(np.log(h[:-1]), np.log(err[:-1]), 1)[0] if np.all(err[:-1] > 0) else float("nan")
        print(f"{key:6s} reference {ref:.8g} (Richardson, p3 = {p:.2f}); observed order (fit over levels "
              f"{levels[0]}..{levels[-2]}) = {fit:.2f}")
        for r, e in zip(rows, err):
            print(f"    {r[1]:>8d} triangles  value {r[4][key]:.8g}  rel.error {e:.2e}")


def linear_solvers(level: int, scene: Scene, repeat: int = 3) -> None:
    """Time factorization + one solve of the reduced K₀ (the dominant cost) per option, ``repeat`` times."""
    import scipy.sparse.linalg as spla

    from solvers.dmesh.newton import make_linear_solver
    from solvers.dmesh.planar import build_planar_problem, planar_mesh
    from solvers.dmesh.stretching import stretching_hessian

    res = Resolution("paper", level)
    pts, tri = planar_mesh(scene.L, res.n_triangles(scene.L))
    prob = build_planar_problem(pts, tri, scene)
    K0 = stretching_hessian(prob.ref, np.zeros((prob.ref.n_vertices, 3)), 1.0, scene.nu, pattern=prob.pattern)
    A = (prob.PT @ K0 @ prob.P).tocsr()
    b = np.zeros(A.shape[0])
    b[-1] = prob.work_rate
    print(f"level {level:+d}: {tri.shape[0]} quarter triangles, {prob.n_unknowns} unknowns")
    for name in ("superlu", "superlu-colamd", "cholmod", "cholmod-metis"):
        times = []
        try:
            for _ in range(repeat):
                s = make_linear_solver(name)
                t = time.perf_counter()
                x = s.factor(A)(b)  # type: ignore[attr-defined]
                times.append(time.perf_counter() - t)
        except ImportError as exc:  # optional dependency missing
            print(f"  {name:16s} unavailable ({exc})")
            continue
        r = np.linalg.norm(A @ x - b) / np.linalg.norm(b)
        print(f"  {name:16s} factor+solve min {min(times):6.2f} s  all {[round(v, 2) for v in times]}  "
              f"rel. residual {r:.1e}", flush=True)
    try:
        import pyamg

        t = time.perf_counter()
        ml = pyamg.smoothed_aggregation_solver(A, symmetry="symmetric", max_coarse=500)
        its: list[int] = []
        x = spla.cg(A, b, rtol=1e-10, maxiter=2000, M=ml.aspreconditioner(),
                    callback=lambda xk: its.append(1))[0]
        print(f"  {'pyamg SA + CG':16s} setup+solve {time.perf_counter() - t:6.2f} s  ({len(its)} CG its, "
              f"rel. residual {np.linalg.norm(A @ x - b) / np.linalg.norm(b):.1e})", flush=True)
    except ImportError:
        print("  pyamg unavailable")


def full_solve_timing(level: int, scene: Scene, solvers: list[str], repeat: int = 3) -> None:
    """Wall time of the whole planar solve, ``repeat`` times per Newton linear-solver option."""
    res = Resolution("paper", level)
    for name in solvers:
        for _ in range(repeat):
            t = time.perf_counter()
            try:
                sol = solve_planar(scene, res, linear_solver=name)
            except ImportError as exc:
                print(f"  {name} unavailable ({exc})")
                break
            tm = {k: round(v, 2) for k, v in sol.meta.extra["timings"].items()}
            print(f"  {name:12s} wall {time.perf_counter() - t:6.2f} s  newton {sol.meta.iterations}  "
                  "residual "
                  f"{sol.meta.residual:.1e}  converged {sol.meta.converged}  {tm}", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--linear", action="store_true", help="time the linear solvers instead")
    ap.add_argument("--timing", nargs="*", metavar="SOLVER",
                    help="time whole solves with these linear solvers")
    ap.add_argument("--level", type=int, default=0, help="level for --linear / --timing")
    ap.add_argument("--levels", type=int, nargs="+", default=[-5, -4, -3, -2, -1, 0])
    ap.add_argument("--T", type=float, default=0.01)
    a = ap.parse_args()
    sc = Scene(L=8.0, nu=0.4, T=a.T, loading="load")
    if a.linear:
        linear_solvers(a.level, sc)
    elif a.timing is not None:
        full_solve_timing(a.level, sc, a.timing or ["auto", "pcg-cholmod", "superlu"])
    else:
        convergence(a.levels, sc)
