"""Nested iteration of the fem wrinkled state on a wavelength-sized ladder (issue 19).

``solve_nested``: the symmetry classes (ζ x-even, y-even / y-odd, and the half-space escape from a
saddle below the minima) are solved on the coarsest level of ``ladder.ladder_levels`` — a
level that already has the rows per period a usable start needs — then the lowest branch (certified
first) is carried to each finer level (``field.prolong``: Hermite interpolation, exact for fields
of the coarse space on a nested fine mesh) and its Newton there is a polish in that branch's own symmetry
space.  On the finest level the state is certified in the full space as in ``driver.solve_wrinkled``
(and escaped from, if it turned into a saddle there).  A coarse λ farther than ``RESEED_TOLERANCE`` from
λ_exp is a reason to re-seed the coarse level with the expected wavelength (``sine<k>`` starts), not to
continue.  The Solution records each level's rows per period, Newton steps, numeric factorizations
(tried, failed) and wall time (``meta.extra["ladder"]`` and ``diagnostics["ladder_*"]``).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from solvers.api import NotSupported, Resolution, Scene, Solution, budget_clock
from solvers.fem.fvk import FvKProblem
from solvers.fem.linalg import SPDSolver
from solvers.fem.newton import RTOL, minimize
from solvers.fem.wrinkled import driver as _driver
from solvers.fem.wrinkled.certificate import CERTIFICATE_RTOL, classify_branches
from solvers.fem.wrinkled.class_solve import (ClassSolve, _scale, energy_scale, in_plane_relaxation,
                                              solve_class)
from solvers.fem.wrinkled.driver import Y_PARITIES, best_branch, finish_wrinkled
from solvers.fem.wrinkled.field import WrinkledField, prolong, wrinkle_count
from solvers.fem.wrinkled.ladder import LadderLevel, expected_wavelength, ladder_levels
from solvers.fem.wrinkled.starts import planar_state

__all__ = ["LADDER_ROWS", "RESEED_TOLERANCE", "refine_branch", "solve_nested"]

#: Rows per period of the levels (coarse to fine): the finest one ``wrinkled.ROWS_NEEDED``.
LADDER_ROWS: tuple[float, ...] = (6.0, 10.8)
#: Relax the in-plane field of the prolonged state exactly for its ζ (``wrinkled.in_plane_relaxation``):
#: the coarse u is in equilibrium with ζ on the coarse mesh only.
RELAX_PROLONGED = True
#: |λ_coarse/λ_exp − 1| beyond which the coarse level is re-seeded with the expected wavelength.
RESEED_TOLERANCE = 0.3


def refine_branch(scene: Scene, branch: ClassSolve, coarse: tuple, level: LadderLevel, *,
                  deadline: float | None = None, scaling: str = "jacobi", rtol: float = RTOL) -> ClassSolve:
    """The branch's state prolonged from the mesh ``coarse`` to ``level`` and minimized there (to the
    relative Newton decrement ``rtol``) in the branch's own symmetry space (its ``FvKProblem.parities``)."""
    t0 = time.perf_counter()
    p = branch.problem
    problem = FvKProblem(level.x, level.y, nu=p.nu, T=p.T, B=p.B, loading=p.loading, parities=p.parities)
    solver = SPDSolver()
    U_plane = problem.enthalpy(planar_state(problem, solver))
    q0 = problem.from_raw(prolong(branch.raw, coarse, (level.x, level.y)))
    if RELAX_PROLONGED:
        q0 = in_plane_relaxation(problem, solver)(q0)
    res = minimize(problem, q0, _scale(problem, scaling, None), energy_scale=energy_scale(scene),
                   deadline=deadline, solver=solver, rtol=rtol)
    return ClassSolve(parity_y=branch.parity_y, label=f"{branch.label} → refined", problem=problem,
                      result=res, raw=problem.raw(res.q), energy=res.energy, planar_energy=U_plane,
                      eps_c=branch.eps_c, wall_time=time.perf_counter() - t0,
                      info={"iterations_mesh_0": float(res.iterations)})


def _record(levels_out: list[dict[str, Any]], level: LadderLevel, solves: list[ClassSolve], wall: float,
            wavelength: float, cpu: float = float("nan")) -> None:
    its = sum(s.result.iterations for s in solves)
    hist = solves[-1].result.history
    to_cert = next((i for i, h in enumerate(hist) if h["mu"] == 0.0 and h["decrement"] <= CERTIFICATE_RTOL),
                   -1)
    fact = sum(s.result.factorizations for s in solves)
    levels_out.append({"nx": level.nx, "ny": level.ny, "rows_per_period": level.rows_per_period,
                       "dofs": sum(s.problem.n for s in solves), "steps": its, "factorizations": fact,
                       "failed_factorizations": sum(s.result.failed_factorizations for s in solves),
                       "wall_time": wall, "cpu_time": cpu, "wavelength": wavelength,
                       "steps_to_certificate_rtol": to_cert,
                       "classes": [s.label for s in solves],
                       "history": [(h["U"], h["decrement"], h["mu"], h["alpha"]) for h in hist]})


def solve_nested(scene: Scene, resolution: Resolution, *, rows: tuple[float, ...] = LADDER_ROWS,
                 x_cells_per_y: float | tuple[float, ...] | None = None, reseed: bool = True,
                 scaling: str = "jacobi", fine_rtol: float = RTOL) -> Solution:
    """The wrinkled state by nested iteration on a λ-sized ladder (module docstring).  ``resolution`` is
    recorded in the Solution; the meshes come from ``rows`` (rows per period per level); the finer levels'
    Newton stops at the relative decrement ``fine_rtol`` (≤ ``wrinkled.CERTIFICATE_RTOL``, which the
    certificate checks)."""
    if not 0.0 < fine_rtol <= CERTIFICATE_RTOL:
        raise ValueError(f"fine_rtol must be in (0, {CERTIFICATE_RTOL:g}], got {fine_rtol!r}")
    if scene.clamp != "clamped":
        raise NotSupported("fem wrinkled: only clamped short edges (u_y = 0) are implemented")
    t0 = time.perf_counter()
    deadline = budget_clock() + _driver.TIME_BUDGET  # CPU seconds of this thread (solvers.api.budget_clock)
    kw = {} if x_cells_per_y is None else {"x_cells_per_y": x_cells_per_y}
    levels = ladder_levels(scene, rows, **kw)
    lam_exp = expected_wavelength(scene)
    out: list[dict[str, Any]] = []
    # coarsest level: every class, the escape, certificates
    lev0 = levels[0]
    mesh0 = (lev0.x, lev0.y)
    tl, cl = time.perf_counter(), time.process_time()
    solves = [solve_class(scene, [mesh0], py, scaling=scaling, deadline=deadline) for py in Y_PARITIES]
    solves, certs, branches = classify_branches(scene, mesh0, solves, scaling=scaling, deadline=deadline)
    best = best_branch(solves, certs)
    lam0 = branches[best].wavelength
    reseeded = 0.0
    if reseed and len(levels) > 1 and not (abs(lam0 / lam_exp - 1.0) <= RESEED_TOLERANCE):
        k = max(1, round(1.0 / (2.0 * lam_exp)))
        seeded = dataclasses.replace(scene, start=f"sine{k}")
        more = [solve_class(seeded, [mesh0], py, scaling=scaling, deadline=deadline) for py in Y_PARITIES]
        more, c2, b2 = classify_branches(scene, mesh0, more, scaling=scaling, deadline=deadline)
        solves, certs, branches = solves + more, certs + c2, branches + b2
        best = best_branch(solves, certs)
        lam0 = branches[best].wavelength
        reseeded = float(k)
    _record(out, lev0, solves, time.perf_counter() - tl, lam0, time.process_time() - cl)
    branch, mesh = solves[best], mesh0
    for lev in levels[1:]:
        tl, cl = time.perf_counter(), time.process_time()
        branch = refine_branch(scene, branch, mesh, lev, deadline=deadline, scaling=scaling, rtol=fine_rtol)
        mesh = (lev.x, lev.y)
        lam = wrinkle_count(*WrinkledField(lev.x, lev.y, branch.raw, scene.nu).center_profile())[0]
        _record(out, lev, [branch], time.perf_counter() - tl, lam, time.process_time() - cl)
    diag: dict[str, float] = {"ladder_levels": float(len(levels)), "ladder_expected_wavelength": lam_exp,
                              "ladder_reseeded_k": reseeded}
    for i, rec in enumerate(out):
        for key in ("nx", "ny", "rows_per_period", "dofs", "steps", "factorizations", "failed_factorizations",
                    "wall_time", "cpu_time", "wavelength"):
            diag[f"ladder_{i}_{key}"] = float(rec[key])
    if len(levels) == 1:
        return finish_wrinkled(scene, resolution, mesh, solves, scaling=scaling, t0=t0, deadline=deadline,
                               extra={"ladder": out}, diagnostics_extra=diag)
    sol = finish_wrinkled(scene, resolution, mesh, [branch], scaling=scaling, t0=t0, deadline=deadline,
                          extra={"ladder": out}, diagnostics_extra=diag)
    return sol
