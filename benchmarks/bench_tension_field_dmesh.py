"""Tension-field (ε = 0) state on the dmesh: wall time, mesh and seed dependence, load exponent.

Run (heavy: share the machine):
    flock /tmp/ribbon-heavy.lock python benchmarks/bench_tension_field_dmesh.py refine     # ladder, seeds
    flock /tmp/ribbon-heavy.lock python benchmarks/bench_tension_field_dmesh.py exponent --level 1   # T̃
    flock /tmp/ribbon-heavy.lock python benchmarks/bench_tension_field_dmesh.py speed      # ~32k triangles
    python benchmarks/bench_tension_field_dmesh.py table out.jsonl   # markdown table of the JSON lines

Solver modes (columns ``sym``, ``start``): the default is the quarter-sheet solve on the mirror-symmetric
subspace with a full-space λ_min check (``lam_full``: the smallest eigenvalue over all four symmetry
sectors, must be ≥ −κ = ``nc_tol``) and mesh continuation from the next coarser foldable level
(``wall`` includes those coarser solves); ``none``/``random`` is the earlier full-sheet solve from the
planar state + random ζ₀, kept as the reference.

Scene: L̃ = 8, ν = 0.4, load control, clamped (Part II, Sec. IV); T̃ = 0.01 unless swept.
Observables (one JSON line per solve):
  gain      U_plane − U_TFT on the same mesh (Sec. III, Fig. 5: should be > 0),
  delta     Δ̃(0), width contraction of the planar projection at x = 0 (Eq. 10; expected > νT̃),
  phi2      Φ²(0) measured from the facets (wasted arclength, Eq. P1), phi2_eq9 = ½(∂_yζ)²,
  slaving   Δ̃(0) − νT̃ (Eq. 11: should equal Φ²(0)),
  xstar_sig distance from the clamp where σ_yy(x, 0)/T̃ first falls below 0.01 (end of the taut zone;
            TFT has σ_yy ≥ 0, so the paper's sign change needs a threshold), mean of both clamps,
  xstar_phi distance from the clamp where Φ²(x) first exceeds 0.1 Φ²(0) (slabs of 0.1 W),
  smin      min over triangles of the smaller principal stress / T̃; comp = ⟨max(−s_min, 0)⟩/T̃.
The exponent of Δ̃(0) ∝ T̃^β (Part II, Fig. 6C: 4/5) is fitted with np.polyfit on log–log data; its
uncertainty is the standard error of the slope from the fit residuals.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from solvers.api import Resolution, Scene
from solvers.dmesh.planar import planar_mesh
from solvers.dmesh.tension_field import solve_tension_field

SCENE = Scene(state="tension_field", L=8.0, nu=0.4, T=0.01, loading="load")
TIME_LIMIT = 240.0


def _first_crossing(d: np.ndarray, f: np.ndarray, level: float, below: bool) -> float:
    """Linear root of f(d) − level at its first crossing (f falling below / rising above ``level``)."""
    s = (f - level) * (1.0 if below else -1.0)
    k = int(np.argmax(s < 0))
    if k == 0:
        return float("nan")
    return float(d[k - 1] + (d[k] - d[k - 1]) * s[k - 1] / (s[k - 1] - s[k]))


def observables(sol) -> dict:
    sc = sol.scene
    L, T = sc.L, sc.T
    X = sol.points
    row = np.sort(X[np.abs(X[:, 1]) < 1e-12, 0])
    xs_sig = []
    for side in (1.0, -1.0):
        x = row[::-1] if side > 0 else row
        d = L / 2 - side * x
        s = sol.sample_stress(x, 0 * x)[1] / T
        xs_sig.append(_first_crossing(d, s, 0.01, below=True))
    xb, phi = sol.profiles["phi2_direct"]
    p0 = sol.diagnostics["phi2_direct_center"]
    xs_phi = []
    for side in (1.0, -1.0):
        order = np.argsort(-side * xb)
        xs_phi.append(_first_crossing(L / 2 - side * xb[order], phi[order], 0.1 * p0, below=False))
    m = sol.meta
    chk = m.extra.get("full_space_check") or {}
    return {
        "tier": sol.resolution.tier, "level": sol.resolution.level, "T": T, "seed": sc.seed,
        "sym": m.extra["symmetry"], "start": m.extra["start"], "folded": m.extra["folded"],
        "lam_full": chk.get("lambda_min", m.extra["lambda_min"]), "full_cont": m.extra["full_continuation"],
        "start_wall": round(m.extra["start_wall"], 2),
        "n_tri": m.extra["n_triangles_mesh"], "converged": m.converged, "iters": m.iterations,
        "nc_steps": m.extra["n_negative_curvature_steps"], "residual": m.residual,
        "lambda_min": m.extra["lambda_min"], "nc_tol": m.extra["nc_tol"], "wall": round(m.wall_time, 2),
        "U": sol.energy, "U_plane": sol.diagnostics["U_plane"],
        "gain": sol.diagnostics["U_plane"] - sol.energy,
        "delta": sol.diagnostics["delta_center"], "phi2": p0, "phi2_eq9": sol.diagnostics["phi2_eq9_center"],
        "slaving": sol.diagnostics["slaving_center"], "xstar_sig": float(np.mean(xs_sig)),
        "xstar_phi": float(np.mean(xs_phi)), "smin": sol.diagnostics["min_principal_stress_over_T"],
        "comp": sol.diagnostics["mean_abs_compression_over_T"], "T_real": sol.realized_tension,
        "message": m.message,
    }


def run(scene: Scene, res: Resolution, **kw) -> dict:
    sol = solve_tension_field(scene, res, time_limit=TIME_LIMIT, **kw)
    row = observables(sol)
    print(json.dumps(row), flush=True)
    return row


def refine() -> None:
    run(SCENE, Resolution("ci", -2))  # too coarse to fold (expected: folded = False)
    for res in (Resolution("ci", -1), Resolution("ci", 0), Resolution("ci", 1)):
        for seed in (0, 1, 2):
            run(SCENE.replace(seed=seed), res)
    # reference: the earlier method (full sheet, random start) on the same meshes
    run(SCENE, Resolution("ci", -1), symmetry="none", start="random")
    run(SCENE, Resolution("ci", 0), symmetry="none", start="random")
    # the quarter solve without continuation, to separate the two gains
    run(SCENE, Resolution("ci", 0), start="random")
    run(SCENE, Resolution("ci", 1), start="random")


def exponent(res: Resolution) -> None:
    rows = [run(SCENE.replace(T=T), res) for T in (0.0025, 0.005, 0.01, 0.02, 0.04)]
    T = np.array([r["T"] for r in rows])
    for key in ("delta", "phi2", "slaving", "gain"):
        v = np.array([r[key] for r in rows])
        ok = v > 0
        if ok.sum() < 3:
            print(f"{key}: fewer than 3 positive points", flush=True)
            continue
        (b, a), cov = np.polyfit(np.log(T[ok]), np.log(v[ok]), 1, cov=True)
        print(f"{key}: exponent {b:.4f} ± {math.sqrt(cov[0, 0]):.4f} over T = {T[ok].tolist()}", flush=True)


def speed() -> None:
    """About 32k triangles (the brief's size; Surface Evolver: 13–21 min per load there)."""
    n = 32_000
    mesh = planar_mesh(SCENE.L, n, symmetric=True)  # quarter mesh; its mirror image has ≈ n triangles
    # NOTE: Resolution("ci", 1) (43k-triangle budget) only sets ζ₀ = a₀h, κ = 10⁻⁶T̃/h² and the continuation
    # level (ci 0); its nominal h is 14 % below this mesh's, which makes κ 30 % stricter — immaterial here.
    for seed in (0, 1):
        t = time.perf_counter()
        row = run(SCENE.replace(seed=seed), Resolution("ci", 1), mesh=mesh)
        print(f"speed: {row['n_tri']} triangles, seed {seed}, {time.perf_counter() - t:.1f} s, "
              f"converged={row['converged']}", flush=True)


COLUMNS = ("tier", "level", "T", "seed", "sym", "start", "n_tri", "converged", "folded", "iters", "nc_steps",
           "residual", "lam_full", "nc_tol", "start_wall", "wall", "gain", "delta", "phi2", "slaving",
           "xstar_sig", "xstar_phi", "smin", "comp")


def _fmt(k: str, v) -> str:
    if isinstance(v, (bool, str, int)):
        return str(v)
    if k in ("wall", "start_wall"):
        return f"{v:.1f}"
    if k in ("T",):
        return f"{v:g}"
    if k in ("residual", "lam_full", "nc_tol", "gain", "comp"):
        return f"{v:.2e}"
    return f"{v:.5f}" if k in ("delta", "phi2", "slaving") else f"{v:.4g}"


def table(paths: list[str]) -> None:
    """Markdown table of the JSON lines in ``paths`` (non-JSON lines are printed below it)."""
    rows, other = [], []
    for p in paths:
        with open(p, encoding="utf-8") as fh:
            for raw in fh:
                line = raw.strip()
                if line.startswith("{"):
                    rows.append(json.loads(line))
                elif line:
                    other.append(line)
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS))
    for r in rows:
        if r["sym"] == "none":  # the minimizer's own λ_min is already over the full space
            r["lam_full"] = r["lambda_min"]
        print("| " + " | ".join(_fmt(k, r[k]) for k in COLUMNS) + " |")
    if other:
        print()
        for line in other:
            print("    " + line)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["refine", "exponent", "speed", "all", "table"])
    ap.add_argument("files", nargs="*")
    ap.add_argument("--tier", default="ci")
    ap.add_argument("--level", type=int, default=0)
    a = ap.parse_args()
    if a.what == "table":
        table(a.files)
        sys.exit(0)
    if a.what in ("refine", "all"):
        refine()
    if a.what in ("exponent", "all"):
        exponent(Resolution(a.tier, a.level))
    if a.what in ("speed", "all"):
        speed()
    sys.exit(0)
