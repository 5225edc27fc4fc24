"""Benchmark (not a timed test): Surface Evolver (solver ``se``) beside dmesh on the same scenes and meshes.

For each state and each level of the ``ci`` ladder it solves the scene with SE (solvers.evolver) and then with
dmesh (solvers.dmesh), one after the other (never concurrently), and records wall and CPU time, the
convergence flag, U, and the state's key observable (Δ̃ at x = 0 for planar, Φ²(0) and the fold gain
U_plane − U for the tension field).  CPU time is given because the machine is shared: SE's is the
``evolver`` child's user + system time, dmesh's the Python process time.  Both solvers use the same
near-equilateral mesh (tests/solvers/evolver/test_planar.py::test_mesh_is_the_dmesh_mesh).

Run (minutes on 2 shared cores; one heavy job at a time):

    flock /tmp/ribbon-heavy.lock python benchmarks/bench_se.py --states planar --levels -2 -1 0 1 2
    flock /tmp/ribbon-heavy.lock python benchmarks/bench_se.py --states tension_field --levels -1 0 1

Each row is printed as it finishes (Markdown) and the raw rows go to ``--out`` (JSON, appended).
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import time

import numpy as np

from solvers.api import Resolution, Scene


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _run(solver: str, scene: Scene, res: Resolution) -> dict:
    if solver == "se":
        from solvers.evolver.planar import solve_planar as planar
        from solvers.evolver.tension_field import solve_tension_field as tf
    else:
        from solvers.dmesh.planar import solve_planar as planar
        from solvers.dmesh.tension_field import solve_tension_field as tf
    c0, p0, t0 = _children_cpu(), time.process_time(), time.perf_counter()
    sol = planar(scene, res) if scene.state == "planar" else tf(scene, res)
    wall = time.perf_counter() - t0
    cpu = (_children_cpu() - c0) + (time.process_time() - p0)
    d = sol.diagnostics
    row = {"solver": solver, "state": scene.state, "level": res.level,
           "n_triangles_budget": res.n_triangles(scene.L),
           "wall_s": wall, "cpu_s": cpu, "converged": bool(sol.meta.converged), "residual": sol.meta.residual,
           "iterations": sol.meta.iterations, "energy": sol.energy, "message": sol.meta.message[:160]}
    if sol.energy is None:  # a failed solve (timed out, no result): nothing else to read
        return row
    if scene.state == "planar":
        row["delta_mid"] = d.get("delta_mid")
    else:
        row.update(phi2_center=d.get("phi2_direct_center"),
                   gain=(sol.reference_planar_energy or 0.0) - (sol.energy or 0.0),
                   folded=bool(sol.meta.extra.get("folded")))
        if sol.sample_stress is not None:  # σ_min/T̃ on the harness's 321 × 41 grid: all, and |x| ≤ L̃/2 − 1
            X, Y = np.meshgrid(np.linspace(-scene.L / 2, scene.L / 2, 321), np.linspace(-0.5, 0.5, 41))
            sxx, syy, sxy = sol.sample_stress(X.ravel(), Y.ravel())
            smin = (0.5 * (sxx + syy) - np.sqrt(0.25 * (sxx - syy) ** 2 + sxy**2)) / scene.T
            row["min_principal_over_T"] = float(smin.min())
            row["min_principal_over_T_inner"] = float(smin[np.abs(X.ravel()) <= scene.L / 2 - 1].min())
    if solver == "se":
        row["se_cpu_s"] = float(sol.meta.extra.get("se_cpu") or d.get("se_cpu") or float("nan"))
        row["se_binary"] = sol.meta.extra.get("se_binary")
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--states", nargs="+", default=["planar"], choices=["planar", "tension_field"])
    ap.add_argument("--levels", nargs="+", type=int, default=[-2, -1, 0])
    ap.add_argument("--solvers", nargs="+", default=["se", "dmesh"], choices=["se", "dmesh"])
    ap.add_argument("--out", default="benchmarks/RESULTS_se.json")
    a = ap.parse_args()
    print(f"# bench_se  {time.strftime('%Y-%m-%d %H:%M:%S')}  {platform.node()}  {platform.processor()}")
    print("| state | level | triangles (full) | solver | converged | wall s | CPU s | U | Δ̃(0) or Φ²(0) "
          "| gain | σ_min/T̃ (all; inner) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for state in a.states:
        for lv in a.levels:
            scene = Scene(state=state)
            for s in a.solvers:
                r = _run(s, scene, Resolution("ci", lv))
                rows.append(r)
                key = r.get("delta_mid") if state == "planar" else r.get("phi2_center")
                nan = float("nan")
                v = {k: (nan if r.get(k) is None else r[k])
                     for k in ("energy", "gain", "min_principal_over_T", "min_principal_over_T_inner")}
                print(f"| {state} | ci {lv:+d} | {r['n_triangles_budget']} | {s} | {r['converged']} | "
                      f"{r['wall_s']:.2f} | {r['cpu_s']:.2f} | {v['energy']:.12e} | "
                      f"{nan if key is None else key:.9e} | {v['gain']:.4e} | "
                      f"{v['min_principal_over_T']:.2e}; {v['min_principal_over_T_inner']:.2e} | "
                      f"{r['message'][:60]}",
                      flush=True)
    with open(a.out, "a") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


if __name__ == "__main__":
    main()
