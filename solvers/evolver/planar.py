r"""Planar (ζ = 0) state of the stretched ribbon, solved by Surface Evolver.

Model (Xin & Davidovitch, Part II, Sec. II, Eqs. 1–3; Part I): minimize SE's ``linear_elastic`` energy
(Green–Lagrange strain, Saint-Venant–Kirchhoff, Eq. S1 of :mod:`solvers.evolver.kinematics`) over in-plane
vertex positions with every vertex on z = 0; load control: rigid grips x = ±(L̃/2 + a), a an SE
``optimizing_parameter``, enthalpy U = E − 2TW a (:mod:`solvers.evolver.datafile`, Eq. D1).

The planar state is mirror symmetric in x and y, and so are the mesh
(:func:`solvers.evolver.mesh.quarter_mesh`, the same near-equilateral mesh dmesh uses), the clamps and the
load, so the quarter [0, L̃/2] × [0, ½] with u_x = 0 on x = 0 and u_y = 0 on y = 0 is exact (the full-sheet
energy is 4× the quarter's); a test solves the full sheet and compares.

SE run: ``hessian_normal off``; Newton (``hessian``) from the flat reference state until the energy change
of a step is ≤ 1e-12 |U|.  ``converged`` also needs SE's largest projected vertex force (``v_force``, which
SE computes at the *start* of a step: checked, it lags one step) to be ≤ √rtol times the clamp force
before the last step, and the gradient recomputed here from the returned vertices (Eq. R1 of
:mod:`solvers.evolver.fields`, which includes the grip) to be ≤ ``rtol`` times the clamp force.
"""

from __future__ import annotations

import time

import numpy as np

from solvers.api import Resolution, Scene, Solution, SolveMeta
from solvers.evolver.datafile import SheetModel, write_datafile
from solvers.evolver.fields import fields, residual
from solvers.evolver.mesh import full_mesh, quarter_mesh
from solvers.evolver.runner import grip_pdelta, require_evolver, run_evolver
from solvers.evolver.scripts import PRELUDE, dump_vertices, newton_loop, result_line

__all__ = ["planar_model", "solve", "solve_planar"]


def planar_model(scene: Scene, resolution: Resolution, quarter: bool = True,
                 mesh: tuple[np.ndarray, np.ndarray] | None = None) -> SheetModel:
    """The in-plane SheetModel of a scene on the quarter (default) or full mesh of the resolution."""
    n = resolution.n_triangles(scene.L)
    X, tri = mesh if mesh is not None else (quarter_mesh(scene.L, n) if quarter else full_mesh(scene.L, n))
    return SheetModel(X, tri, np.zeros((X.shape[0], 3)), scene.L, scene.nu, scene.T, scene.loading,
                      scene.clamp, quarter, planar=True, pdelta=grip_pdelta())


def solve_planar(scene: Scene, resolution: Resolution, *, quarter: bool = True, rtol: float = 1e-9,
                 max_iter: int = 30, timeout: float = 600.0,
                 mesh: tuple[np.ndarray, np.ndarray] | None = None) -> Solution:
    """Planar state through SE (module docstring); ``quarter=False`` solves the mirrored full mesh."""
    require_evolver()
    t0 = time.perf_counter()
    if scene.state != "planar":
        raise ValueError(f"solvers.evolver.planar solves state 'planar', got {scene.state!r}")
    m = planar_model(scene, resolution, quarter, mesh)
    script = PRELUDE + newton_loop(max_iter, 1e-12) + result_line() + dump_vertices() + "quit\n"
    run = run_evolver(write_datafile(m), script, m.X.shape[0], timeout)
    return planar_solution(scene, resolution, m, run, rtol, t0)


def planar_solution(scene: Scene, resolution: Resolution, m: SheetModel, run, rtol: float, t0: float
                    ) -> Solution:
    """Solution from an SE run of a planar SheetModel (shared with the tension-field start)."""
    copies = 4.0 if m.quarter else 1.0
    force_scale = m.T * m.clamp_width * (1 if m.quarter else 2)
    n_iter = len(run.lines["ITER"])
    res_line = run.last("RESULT")
    if run.displacements is None or res_line is None:
        why = "timed out" if run.timed_out else f"evolver exited {run.returncode} without a result"
        meta = SolveMeta("evolver", False, n_iter, float("nan"), 0, time.perf_counter() - t0, why,
                         {"se_wall": run.wall_time, "stdout_tail": run.stdout_tail[-1500:]})
        return Solution(scene=scene, resolution=resolution, meta=meta)
    X = m.X
    u = run.displacements
    rel_res, realized = residual(m, u)
    U_se, grip, fmax = (float(v) for v in res_line[:3])
    last = run.last("ITER")
    de = abs(float(last[2])) if last else float("inf")
    energy_ok = de <= 1e-12 * abs(U_se) and n_iter >= 2
    # SE's v_force is the (projected) force computed at the start of the last Newton step; a step from
    # within √rtol of equilibrium lands within O(rtol) (quadratic convergence), which R1 then confirms.
    force_ok = fmax <= np.sqrt(rtol) * force_scale
    converged = bool(energy_ok and force_ok and rel_res <= rtol)
    msg = "converged" if converged else (
        f"not converged: |dU| = {de:.2e} (tol 1e-12 |U|), SE max|v_force| / force before the last step = "
        f"{fmax / force_scale:.2e} (tol {np.sqrt(rtol):.0e}), "
        f"recomputed |grad U| / force = {rel_res:.2e} (tol {rtol:.0e})")
    f = fields(X, m.triangles, u, m.nu, m.quarter)
    delta_mid = float(-2.0 * f.sample_displacement(np.array([0.0]), np.array([0.5]))[1, 0])
    n_dofs = int(2 * X.shape[0] + (m.loading == "load"))
    meta = SolveMeta(
        solver="evolver", converged=converged, iterations=n_iter, residual=rel_res, n_dofs=n_dofs,
        wall_time=time.perf_counter() - t0, message=msg,
        extra={"domain": "quarter" if m.quarter else "full", "n_triangles_mesh": int(m.triangles.shape[0]),
               "n_triangles_full_equivalent": int(copies * m.triangles.shape[0]),
               "n_triangles_budget": int(resolution.n_triangles(scene.L)), "se_wall": run.wall_time,
               "se_cpu": run.extra.get("cpu_time"), "se_binary": run.extra.get("binary"),
               "se_energy_change": de, "se_max_force": fmax, "grip_displacement": grip,
               "energy_history": [float(r[1]) for r in run.lines["ITER"]],
               "stress_measure": "second Piola-Kirchhoff S = C:E (per facet)",
               "criterion": "last Newton step |dU| <= 1e-12|U|, SE max|v_force| before it <= sqrt(rtol) * "
                            "clamp force, recomputed ||grad U||_2 (Eq. R1) <= rtol * clamp force"},
    )
    return Solution(scene=scene, resolution=resolution, meta=meta, points=X.copy(),
                    triangles=m.triangles.copy(),
                    sample_stress=f.sample_stress, sample_displacement=f.sample_displacement,
                    energy=copies * U_se, realized_tension=realized,
                    diagnostics={"delta_mid": delta_mid, "grip_displacement": grip, "se_wall": run.wall_time})


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """Planar state on the quarter sheet through Surface Evolver; see :func:`solve_planar`."""
    return solve_planar(scene, resolution)
