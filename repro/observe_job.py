"""One job, in whichever process runs it: solve, observe, and the row it makes (``repro.execute`` stores it).

``solve_and_observe`` is what a worker (``repro.executors``) runs; ``observe_solution`` turns a solution
— just solved, or read back from the store — into its observation row and profiles; ``solution_fields``
samples its fields for ``Store.put_field``.  A failure of one job becomes a row with status 'error',
never an exception of the sweep.
"""

from __future__ import annotations

import math
import time
import traceback
from typing import Any

import numpy as np

from repro.archive import pack_solution
from repro.plan import Job
from repro.results import SCENE_COLUMNS, UNDER_RESOLVED
from repro.states import observe, spec
from solvers import get_solver
from solvers.api import Solution

__all__ = ["SCENE_COLUMNS", "UNDER_RESOLVED", "job_error_row", "solution_fields", "solve_and_observe",
           "observe_solution"]


def _job_columns(job: Job) -> dict[str, Any]:
    """The columns every row of ``job`` starts with: solver, tier, level, triangle budget, the scene."""
    row: dict[str, Any] = {"solver": job.solver, "tier": job.resolution.tier, "level": job.resolution.level,
                           "n_triangles": job.resolution.n_triangles(job.scene.L)}
    row.update({k: getattr(job.scene, k) for k in SCENE_COLUMNS})
    return row


def job_error_row(job: Job, message: str, wall_time: float = math.nan) -> dict[str, Any]:
    """The row of a job whose solve failed outside the solver (e.g. its Dask worker died)."""
    row = _job_columns(job)
    row.update(status="error", converged=False, iterations=0, residual=math.nan, n_dofs=0,
               wall_time=wall_time, message=message[:500])
    return row


def solution_fields(sol: Solution) -> dict[str, np.ndarray]:
    """The solution's fields on its own mesh, for ``Store.put_field`` ({} when it has no mesh, or no
    field to sample on it).

    Returns
    -------
    points (n, 2) and triangles (m, 3) of ``sol`` (its own mesh: a quarter sheet for the solvers that
    solve one), nodal ``u_x``, ``u_y``, ``zeta`` (n,) from ``sample_displacement`` at the points,
    per-triangle ``sigma_xx``, ``sigma_yy``, ``sigma_xy`` (m,) from ``sample_stress`` at the centroids,
    and the state's own fields (``StateSpec.fields``: for the tension field ``zone`` (m,) int8, 0 slack,
    1 wrinkled, 2 taut, as the observables' ``zone_grid``, ``ZONE_*``); for buckling the
    nodal modes ``mode_<k>`` (max |ζ_k| = 1) and ``eps_eigenvalues``, besides the planar prestress the
    spectrum was computed on.  An array the solution cannot sample is left out.
    """
    if sol.points is None or sol.triangles is None:
        return {}
    pts = np.ascontiguousarray(np.asarray(sol.points, dtype=float)[:, :2])
    tri = np.ascontiguousarray(np.asarray(sol.triangles, dtype=np.int64))
    out: dict[str, np.ndarray] = {"points": pts, "triangles": tri}
    if sol.sample_displacement is not None:
        u = np.asarray(sol.sample_displacement(pts[:, 0], pts[:, 1]), dtype=float)
        out.update(u_x=u[0], u_y=u[1], zeta=u[2])
    if sol.sample_stress is not None:
        cen = pts[tri].mean(axis=1)
        sig = np.asarray(sol.sample_stress(cen[:, 0], cen[:, 1]), dtype=float)
        out.update(sigma_xx=sig[0], sigma_yy=sig[1], sigma_xy=sig[2])
        extra = spec(sol.scene.state).fields
        if extra is not None:
            out.update(extra(sol, sig))
    if sol.spectrum is not None and len(sol.spectrum.values):
        values = np.asarray(sol.spectrum.values, dtype=float)
        out["eps_eigenvalues"] = values
        for k in range(len(values)):
            out[f"mode_{k}"] = np.asarray(sol.spectrum.sample_mode(k, pts[:, 0], pts[:, 1]), dtype=float)
    return out if len(out) > 2 else {}


def solve_and_observe(job: Job, fields: dict | None = None, packed: list[bytes] | None = None
                      ) -> tuple[dict[str, Any], dict]:
    """Solve one job and compute its observables; failures become a row with status 'error'.

    ``fields``: a dict to fill with ``solution_fields`` of the solution (left empty for a failed solve,
    a solution without a mesh, or one whose fields cannot be sampled); ``packed``: a list to receive the
    solution packed for the store (``repro.archive.pack_solution``; nothing for a failed solve).  The row
    and profiles do not depend on either.
    """
    t0 = time.perf_counter()
    try:
        sol = get_solver(job.solver).solve(job.scene, job.resolution)
    except Exception as exc:  # noqa: BLE001 — any failure of one scene must not stop the sweep
        return _error_row(job, exc, time.perf_counter() - t0), {}
    if packed is not None:
        try:
            packed.append(pack_solution(sol))
        except Exception:  # noqa: BLE001 — a solution that cannot be stored is observed all the same
            pass
    return observe_solution(job, sol, fields)


def observe_solution(job: Job, sol: Solution, fields: dict | None = None) -> tuple[dict[str, Any], dict]:
    """The observation row and profiles of ``job`` from its solution (just solved, or read back from the
    store); an error of the observables becomes a row with status 'error'."""
    row = _job_columns(job)
    t0 = time.perf_counter()
    try:
        m = sol.meta
        row.update(converged=bool(m.converged), iterations=int(m.iterations), residual=float(m.residual),
                   n_dofs=int(m.n_dofs), wall_time=float(m.wall_time), message=str(m.message))
        obs, prof = observe(sol)
        bad = [k for k, v in obs.items() if isinstance(v, float) and math.isnan(v)]
        row.update(obs)
        row["status"] = "ok"
        if obs.get("under_resolved") == 1.0 and math.isfinite(obs.get("rows_per_wavelength", math.nan)):
            row["status"] = UNDER_RESOLVED
            row["message"] = (f"under-resolved: λ/h = {obs['rows_per_wavelength']:.3g} rows per wavelength "
                              f"at the centre < {obs['rows_needed']:.3g} needed for 1 % "
                              f"(solver's convergence test)")
        row["nan_observables"] = " ".join(bad)
        if fields is not None:
            _capture_fields(sol, fields)
        return row, prof
    except Exception as exc:  # noqa: BLE001 — a failing observable must not stop the sweep
        return _error_row(job, exc, float(getattr(sol.meta, "wall_time", 0.0)) + time.perf_counter() - t0), {}


def _error_row(job: Job, exc: BaseException, wall_time: float) -> dict[str, Any]:
    tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
    return job_error_row(job, tb, wall_time)


def _capture_fields(sol: Solution, fields: dict) -> None:
    """Fill ``fields`` with the solution's fields; a field that cannot be sampled is left out (export
    reports it as missing), never an error of the solve."""
    try:
        fields.update(solution_fields(sol))
    except Exception:  # noqa: BLE001 — the observation is complete without its field
        fields.clear()
