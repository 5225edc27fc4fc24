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

import sys
import time
from pathlib import Path
from typing import Any

from repro.executors import Executor, LocalExecutor
from repro.job_claims import JobClaims
from repro.observables import ZONE_SLACK, ZONE_TAUT, ZONE_WRINKLED
from repro.observe_job import job_error_row, observe_solution, solution_fields, solve_and_observe
from repro.plan import Job
from repro.results import SCENE_COLUMNS, UNDER_RESOLVED, Store
from repro import versions

__all__ = ["SCENE_COLUMNS", "UNDER_RESOLVED", "ZONE_SLACK", "ZONE_WRINKLED", "ZONE_TAUT", "results_dir",
           "solve_and_observe", "observe_solution", "solution_fields", "job_error_row",
           "run_jobs"]


def results_dir(tier: str, base: Path | str = "results") -> Path:
    return Path(base) / tier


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
    process.  Each job is claimed right before its solve and the store read again
    (``repro.job_claims``), so that several runs on one folder share the work instead of repeating it.
    """
    # NOTE: through the module, so that a test pinning ``repro.versions`` pins what is read here
    version = version or versions.code_versions({j.solver for j in jobs})
    solved_by = {s: versions.solver_version(s) for s in {j.solver for j in jobs}}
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

    claims = JobClaims(store.root)
    held: list[Job] = []

    def start(job: Job) -> bool:
        """Claim ``job`` right before its solve and read the store again (``repro.job_claims``)."""
        key = job.key(version[job.solver])
        if not claims.claim(key):
            held.append(job)  # another run solves it: waited for after this batch
            return False
        if (row := store.reusable(key)) is not None:  # stored by another run since the plan
            claims.release(key)
            progress(job, row, cached=True)
            return False
        return True

    def finish_claimed(job: Job, *out: Any, **kw: Any) -> None:
        try:
            finish(job, *out, **kw)
        finally:
            claims.release(job.key(version[job.solver]))

    try:
        batch = reobserve(todo)
        while True:  # one batch, then one more for each round of jobs another run held
            executor.run_batch(batch, finish_claimed, start)
            if not held:
                break
            waited, held[:] = list(held), []
            batch = []
            for job in waited:  # solved by another run: wait for it, then use its row or solve it here
                key = job.key(version[job.solver])
                claims.wait(key)
                if (row := store.reusable(key)) is not None:
                    progress(job, row, cached=True)
                else:
                    batch.append(job)
            batch = reobserve(batch)
    finally:
        claims.release_all()
