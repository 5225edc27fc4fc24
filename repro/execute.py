"""Execution: solve the planned jobs (here, in worker processes or on Dask: ``repro.executors``),
observe, store each as it finishes.

Each scene is solved once per solver and resolution, whatever number of claims use it; finished
observations are stored as they complete, so an interrupted run resumes without losing them.  A solve
that raises, does not converge, or is under-resolved (a wrinkled solve whose 2λ/h is below the rows its
solver needs) becomes an observation with that status; a claim that needs it is INCONCLUSIVE with the
cause (under-resolution: on its finest level, ``repro.verdict.RULES``), and the rest of the sweep goes
on.

Besides its observables and profiles, each solve keeps its fields on its own mesh
(``solution_fields``: nodal u_x, u_y, ζ, per-triangle σ_xx, σ_yy, σ_xy, the tension-field zones, the
buckling modes), stored in ``<tier>/fields/<row key>.npz`` by the submitting process and written out
for ParaView by ``python -m repro export`` (``repro.export``).
"""

from __future__ import annotations

import math
import sys
import time
import traceback
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable

import numpy as np

from repro.archive import pack_solution
from repro.observables import ZONE_SLACK, ZONE_TAUT, ZONE_WRINKLED
from repro.plan import Job
from repro.results import Store
from repro.states import observe, spec
from repro.versions import code_version, solver_version
from solvers import SOLVER_NAMES, get_solver
from solvers.api import Solution

if TYPE_CHECKING:
    from repro.executors import Executor

__all__ = ["SCENE_COLUMNS", "UNDER_RESOLVED", "ZONE_SLACK", "ZONE_WRINKLED", "ZONE_TAUT", "results_dir",
           "versions", "solve_and_observe", "observe_solution", "solution_fields", "job_error_row",
           "run_jobs"]

SCENE_COLUMNS = ("state", "L", "nu", "T", "eps", "loading", "clamp", "n_modes", "seed", "start")

#: Row status of a wrinkled solve whose mesh does not resolve its wavelength (λ/h < rows needed).
UNDER_RESOLVED = "under-resolved"


def results_dir(tier: str, base: Path | str = "results") -> Path:
    return Path(base) / tier


def versions(solvers: Iterable[str] = SOLVER_NAMES) -> dict[str, str]:
    """Code version per solver, computed once per run so that rows and lookups use the same one."""
    return {s: code_version(s) for s in solvers}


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


class _Progress:
    """One line per finished job on stderr, with elapsed time; silent when ``quiet``."""

    def __init__(self, total: int, quiet: bool = False) -> None:
        self.total, self.done, self.t0, self.quiet = total, 0, time.perf_counter(), quiet

    def __call__(self, job: Job, row: dict, cached: bool = False, reobserved: bool = False) -> None:
        self.done += 1
        if self.quiet:
            return
        what = "cached" if cached else f"{row.get('wall_time', 0):6.2f} s {row.get('status')}"
        if reobserved:
            what = f"re-observed (stored solution of {row.get('wall_time', 0):.2f} s) {row.get('status')}"
        if row.get("status") == "ok" and not row.get("converged"):
            what += " NOT CONVERGED"
        print(f"[{self.done:3d}/{self.total}] {time.perf_counter() - self.t0:7.1f} s  {job.label()}  {what}",
              file=sys.stderr, flush=True)


def run_jobs(store: Store, jobs: list[Job], n_workers: int = 1, quiet: bool = False,
             version: dict[str, str] | None = None, executor: Executor | None = None) -> None:
    """Observe every job not already in ``store``; store each as soon as it finishes.

    A job whose solution is stored under its solver's current code (``Store.solution``: only the
    observables changed since) is observed here from that solution, without solving; the others are
    solved by ``executor`` (``repro.executors``: ``LocalExecutor(n_workers)`` by default, or a
    ``DaskExecutor``).  Whichever it is, rows, profiles, fields and solutions are stored here, by this
    process.
    """
    from repro.executors import LocalExecutor

    version = version or versions({j.solver for j in jobs})
    solved_by = {s: solver_version(s) for s in {j.solver for j in jobs}}
    executor = executor if executor is not None else LocalExecutor(n_workers)
    progress = _Progress(len(jobs), quiet)
    todo = []
    for job in jobs:
        # a stored row whose profiles are deleted or damaged is recomputed (Store.reusable)
        row = store.reusable(job.key(version[job.solver]))
        if row is not None:
            progress(job, row, cached=True)
        else:
            todo.append(job)

    def finish(job: Job, row: dict, prof: dict, fields: dict | None = None, packed: bytes | None = None,
               reobserved: bool = False) -> None:
        row["key"], row["code_version"] = job.key(version[job.solver]), version[job.solver]
        row["solve_key"] = job.solve_key(solved_by[job.solver])
        if packed:  # what the solve produced, before anything observed from it
            store.put_solution(row["solve_key"], packed)
        if fields:  # before the row, as the profiles: a stored row has its field (if its solution had one)
            store.put_field(row["key"], fields)
        store.put(row, prof)
        progress(job, row, reobserved=reobserved)

    def reobserve(batch: list[Job]) -> list[Job]:
        """Observe the jobs of ``batch`` that have a stored solution; return the others (to solve)."""
        rest = []
        for job in batch:
            sol = store.solution(job.solve_key(solved_by[job.solver]))
            if sol is None:
                rest.append(job)
                continue
            fields: dict = {}
            row, prof = observe_solution(job, sol, fields)
            finish(job, row, prof, fields, reobserved=True)
        return rest

    executor.run_batch(reobserve(todo), finish)
