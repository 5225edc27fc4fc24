"""Execution: solve the planned jobs (in worker processes if asked), observe, store each as it finishes.

Each scene is solved once per solver and resolution, whatever number of claims use it; finished
observations are stored as they complete, so an interrupted run resumes without losing them.  A solve
that raises, does not converge, or is under-resolved (a wrinkled solve whose λ/h is below the rows its
solver needs) becomes an observation with that status; every claim that needs it is INCONCLUSIVE with
the cause, and the rest of the sweep goes on.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import signal
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Iterable

from repro.observables import observe
from repro.plan import Job, planar_twin
from repro.results import ResultsCorrupt, Store, code_version
from solvers import SOLVER_NAMES, get_solver

__all__ = ["SCENE_COLUMNS", "UNDER_RESOLVED", "results_dir", "versions", "solve_and_observe", "run_jobs"]

SCENE_COLUMNS = ("state", "L", "nu", "T", "eps", "loading", "clamp", "n_modes", "seed", "start")

#: Row status of a wrinkled solve whose mesh does not resolve its wavelength (λ/h < rows needed).
UNDER_RESOLVED = "under-resolved"


def results_dir(tier: str, base: Path | str = "results") -> Path:
    return Path(base) / tier


def versions(solvers: Iterable[str] = SOLVER_NAMES) -> dict[str, str]:
    """Code version per solver, computed once per run so that rows and lookups use the same one."""
    return {s: code_version(s) for s in solvers}


def solve_and_observe(job: Job, planar_profile: dict | None = None) -> tuple[dict[str, Any], dict]:
    """Solve one job and compute its observables; failures become a row with status 'error'."""
    row: dict[str, Any] = {"solver": job.solver, "tier": job.resolution.tier, "level": job.resolution.level,
                           "n_triangles": job.resolution.n_triangles(job.scene.L)}
    row.update({k: getattr(job.scene, k) for k in SCENE_COLUMNS})
    t0 = time.perf_counter()
    try:
        sol = get_solver(job.solver).solve(job.scene, job.resolution)
        m = sol.meta
        row.update(converged=bool(m.converged), iterations=int(m.iterations), residual=float(m.residual),
                   n_dofs=int(m.n_dofs), wall_time=float(m.wall_time), message=str(m.message))
        obs, prof = observe(sol, planar_profile)
        bad = [k for k, v in obs.items() if isinstance(v, float) and math.isnan(v)]
        row.update(obs)
        row["status"] = "ok"
        if obs.get("under_resolved") == 1.0 and math.isfinite(obs.get("rows_per_wavelength", math.nan)):
            row["status"] = UNDER_RESOLVED
            row["message"] = (f"under-resolved: λ/h = {obs['rows_per_wavelength']:.3g} rows per wavelength at "
                              f"the centre < {obs['rows_needed']:.3g} needed for 1 % (solver's convergence test)")
        row["nan_observables"] = " ".join(bad)
        return row, prof
    except Exception as exc:  # noqa: BLE001 — any failure of one scene must not stop the sweep
        tb = traceback.format_exception_only(type(exc), exc)[-1].strip()
        row.update(status="error", converged=False, iterations=0, residual=math.nan, n_dofs=0,
                   wall_time=time.perf_counter() - t0, message=tb[:500])
        return row, {}


def _worker(args: tuple[Job, dict | None]) -> tuple[dict, dict]:
    return solve_and_observe(*args)


class _Progress:
    """One line per finished job on stderr, with elapsed time; silent when ``quiet``."""

    def __init__(self, total: int, quiet: bool = False) -> None:
        self.total, self.done, self.t0, self.quiet = total, 0, time.perf_counter(), quiet

    def __call__(self, job: Job, row: dict, cached: bool = False) -> None:
        self.done += 1
        if self.quiet:
            return
        what = "cached" if cached else f"{row.get('wall_time', 0):6.2f} s {row.get('status')}"
        if row.get("status") == "ok" and not row.get("converged"):
            what += " NOT CONVERGED"
        print(f"[{self.done:3d}/{self.total}] {time.perf_counter() - self.t0:7.1f} s  {job.label()}  {what}",
              file=sys.stderr, flush=True)


def run_jobs(store: Store, jobs: list[Job], n_workers: int = 1, quiet: bool = False,
             version: dict[str, str] | None = None) -> None:
    """Solve every job not already in ``store``; store each as soon as it finishes."""
    version = version or versions({j.solver for j in jobs})
    progress = _Progress(len(jobs), quiet)
    todo = []
    for job in jobs:
        row = store.get(job.key(version[job.solver]))
        if row is not None:
            progress(job, row, cached=True)
        else:
            todo.append(job)

    def planar_profile(job: Job) -> dict | None:
        if job.scene.state != "buckling":
            return None
        key = Job(job.solver, planar_twin(job.scene), job.resolution).key(version[job.solver])
        try:
            return store.profiles(key) or None
        except ResultsCorrupt:  # a damaged archive: forget the twin and solve it again
            store.discard(key)
            twin = Job(job.solver, planar_twin(job.scene), job.resolution)
            finish(twin, *solve_and_observe(twin))
            return store.profiles(key) or None

    def finish(job: Job, row: dict, prof: dict) -> None:
        row["key"], row["code_version"] = job.key(version[job.solver]), version[job.solver]
        store.put(row, prof)
        progress(job, row)

    # planar twins first so that buckling jobs find their profiles
    first = [j for j in todo if j.scene.state != "buckling"]
    second = [j for j in todo if j.scene.state == "buckling"]
    for batch in (first, second):
        if n_workers > 1 and len(batch) > 1:
            # spawn, not fork: a worker forked after a threaded solve in this process can deadlock
            # (GNU OpenMP is not fork-safe; see repro.extremes.run_extreme).  Workers ignore Ctrl-C (the
            # parent reports it) and exit when the parent dies; rows are stored as each job finishes.
            with ProcessPoolExecutor(max_workers=n_workers, mp_context=mp.get_context("spawn"),
                                     initializer=_worker_init, initargs=(os.getpid(),)) as pool:
                futures = {pool.submit(_worker, (j, planar_profile(j))): j for j in batch}
                for fut in as_completed(futures):
                    finish(futures[fut], *fut.result())
        else:
            for job in batch:
                row, prof = solve_and_observe(job, planar_profile(job))
                finish(job, row, prof)


def _worker_init(parent: int) -> None:
    from repro.extremes import exit_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    exit_with_parent(parent)
