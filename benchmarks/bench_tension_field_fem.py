"""Benchmark (not a test) of the FEM tension-field state: macro-observables, cost, and their spread.

Run:  flock /tmp/ribbon-heavy.lock python benchmarks/bench_tension_field_fem.py [--finest LEVEL]
      [--budget SECONDS] [--skip-extras]

``tf.solve`` (continuation on the smoothed density, planar initial guess) at each level; ``--budget``
overrides the default wall-time bound (``tf.default_time_budget``) for the levels above 0.

Prints, for the paper's scene (L̃ = 8, ν = 0.4, T̃ = 0.01, load control, clamped):
  1. a refinement table (ci tier, levels −3 … finest): converged?, Newton iterations, residual, wall
     time, x*_TFT, U_TFT, compression violation max(0, −σ_min)/T̃, Δ̃_TFT(0), Φ²_TFT(0) (both ways),
     and the planar references x*_plane, U_plane on the same mesh;
  2. the spread of the observables over initial guesses (planar, zero, two seeded contractions);
  3. the exponent of Δ̃_TFT(0) in T̃ (T̃ = 0.005, 0.01, 0.02).
Error measure for "to 1e-3": |X(level) − X(finest)| / |X(finest)|, X ∈ {x*_TFT, U_TFT}; the
compression violation is exactly 0 by construction of the relaxed stress (checked, not estimated).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from solvers.api import Resolution, Scene
from solvers.fem import tension_field as tf

KEYS = ("x_star", "U", "compression_violation", "Delta_0", "Phi2_slaving_0", "Phi2_strain_0")


def row(sol, wall: float) -> str:
    s, m = sol.diagnostics, sol.meta
    its = "+".join(str(st["iterations"]) for st in m.extra["stages"]) or str(m.iterations)
    return (f"| {sol.resolution.key()} | {m.extra['n_triangles']} | {m.converged} | {m.iterations} ({its})"
            f" | {m.residual:.1e} | {wall:.1f} | {s['x_star']:.5f} | "
            f"{s['U']:.9e} | {s['compression_violation']:.1e} | {s['Delta_0']:.5f} | "
            f"{s['Phi2_slaving_0']:.5f} | "
            f"{s['Phi2_strain_0']:.5f} | {s['x_star_plane']:.5f} | {s['U_plane']:.9e} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--finest", type=int, default=-1)
    ap.add_argument("--budget", type=float, default=None)
    ap.add_argument("--skip-extras", action="store_true")
    args = ap.parse_args()
    scene = Scene(state="tension_field")
    print("## Refinement (ci tier; Newton iterations: total (per continuation stage η = 1e-1 … 1e-6))\n")
    print("| res | triangles | converged | Newton its | exact residual | wall s | x*_TFT | U_TFT | viol/T | "
          "Δ̃(0) | Φ²(0) slaving | Φ²(0) strain | x*_plane | U_plane |")
    print("|" + "---|" * 14)
    sols = {}
    for lev in range(-3, args.finest + 1):
        t = time.perf_counter()
        budget = args.budget if (args.budget is not None and lev > 0) else None
        sol = tf.solve_tension_field(scene, Resolution("ci", lev), time_budget=budget)
        sols[lev] = sol
        print(row(sol, time.perf_counter() - t), flush=True)
    fin = sols[args.finest]
    print("\nRelative differences to the finest level:")
    for lev, sol in sols.items():
        d = {k: abs(sol.diagnostics[k] - fin.diagnostics[k]) / abs(fin.diagnostics[k])
             for k in ("x_star", "U", "Delta_0")}
        print(f"  level {lev:+d}: " + ", ".join(f"{k} {v:.1e}" for k, v in d.items()))
    levs = sorted(sols)
    print("\nObserved order in h from successive differences d_k = |X(k+1) − X(k)|, p = log2(d_k / d_{k+1}):")
    for k in ("x_star", "U", "Delta_0", "Phi2_slaving_0", "Phi2_strain_0"):
        d = [abs(sols[b].diagnostics[k] - sols[a].diagnostics[k]) for a, b in zip(levs[:-1], levs[1:])]
        p = [np.log2(d[i] / d[i + 1]) if d[i + 1] > 0 else float("nan") for i in range(len(d) - 1)]
        print(f"  {k}: differences " + ", ".join(f"{v:.2e}" for v in d) + "; orders "
              + ", ".join(f"{v:.2f}" for v in p))
    print("\n## Schedule independence at the finest level (continuation η = 1e-1, 1e-3, 1e-5, 1e-7)\n")
    alt = tf.solve_tension_field(scene, Resolution("ci", args.finest), etas=(1e-1, 1e-3, 1e-5, 1e-7),
                                 time_budget=args.budget if args.finest > 0 else None)
    print(f"  converged={alt.meta.converged} its={alt.meta.iterations} res={alt.meta.residual:.1e} "
          + " ".join(f"{k}: rel diff "
                     f"{abs(alt.diagnostics[k] - fin.diagnostics[k]) / abs(fin.diagnostics[k]):.1e}"
                     for k in ("x_star", "U", "Delta_0", "Phi2_strain_0")))
    if args.skip_extras:
        return
    print("\n## Profiles at the finest level: Φ² foot near the end of the wrinkled zone (right half)\n")
    x, P2s = fin.profiles["Phi2_strain"]
    _, P2d = fin.profiles["Phi2_slaving"]
    x_end = fin.scene.L / 2 - fin.diagnostics["x_star"]  # end of the wrinkled zone on the midline
    for dist in (0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2):
        xi = x_end - dist
        print(f"  distance {dist:4.2f} from x = L/2 − x*: Φ²_strain = {np.interp(xi, x, P2s):.6f}, "
              f"Φ²_slaving = {np.interp(xi, x, P2d):.6f}")
    sel = (x > x_end - 0.6) & (x < x_end - 0.05) & (P2s > 0)
    if sel.sum() >= 3:
        k = np.polyfit(np.log(x_end - x[sel]), np.log(P2s[sel]), 1)[0]
        print(f"  local exponent of Φ²_strain vs distance on [0.05, 0.6]: {k:.3f} (linear foot: 1)")
    print("\n## Initial-guess spread (ci-2)\n")
    res = Resolution("ci", -2)
    vals = []
    for label, kw, sc in (("planar", {}, scene), ("zero", {"initial": "zero"}, scene),
                          ("seed 1", {}, scene.replace(seed=1)), ("seed 2", {}, scene.replace(seed=2))):
        t = time.perf_counter()
        sol = tf.solve_tension_field(sc, res, **kw)
        vals.append([sol.diagnostics[k] for k in KEYS])
        print(f"  {label:7s} converged={sol.meta.converged} its={sol.meta.iterations} "
              f"res={sol.meta.residual:.1e} "
              f"wall={time.perf_counter() - t:.1f}s "
              + " ".join(f"{k}={sol.diagnostics[k]:.6g}" for k in KEYS))
    v = np.array(vals)
    print("  spread (max−min): " + " ".join(f"{k}={np.ptp(v[:, i]):.2e}" for i, k in enumerate(KEYS)))
    print("\n## Δ̃_TFT(0) versus T̃ (ci-2)\n")
    Ts = np.array([0.005, 0.01, 0.02])
    D = []
    for T in Ts:
        sol = tf.solve_tension_field(scene.replace(T=float(T)), res)
        D.append(sol.diagnostics["Delta_0"])
        print(f"  T={T}: converged={sol.meta.converged} Delta_0={sol.diagnostics['Delta_0']:.8g} "
              f"Delta_0/T={sol.diagnostics['Delta_0'] / T:.8g} x*={sol.diagnostics['x_star']:.6f}")
    slope = np.polyfit(np.log(Ts), np.log(D), 1)[0]
    print(f"  fitted exponent d ln Δ̃(0) / d ln T̃ = {slope:.6f}")


if __name__ == "__main__":
    main()
