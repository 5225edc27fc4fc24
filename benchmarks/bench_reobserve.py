"""Cost of re-observing a stored tier after an edit of the observables (README, "What a change costs").

Copies a results folder, gives the observables a new code version (as an edit of repro/observables/
would), runs every job the claims need and counts the solves (expected: none).

    python benchmarks/bench_reobserve.py /tmp/ci_store      # a folder holding <folder>/ci
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from pathlib import Path

from repro import execute, observe_job, versions
from repro.claims import CLAIMS
from repro.results import Store
from repro.run import planned_jobs
from solvers import SOLVER_NAMES


def main(folder: str, tier: str = "ci") -> None:
    work = Path(tempfile.mkdtemp()) / tier
    shutil.copytree(Path(folder) / tier, work)
    store = Store(work)
    jobs = planned_jobs(CLAIMS, {c.id: list(SOLVER_NAMES) for c in CLAIMS}, tier)
    versions.observables_version = lambda: "edited"  # what an edit of repro/observables/ changes
    solves = {"n": 0}
    real = observe_job.get_solver

    def counting(name: str):  # type: ignore[no-untyped-def]
        solves["n"] += 1
        return real(name)

    observe_job.get_solver = counting
    t0 = time.perf_counter()
    execute.run_jobs(store, jobs, quiet=True)
    n_sol = len(list((work / "solutions").glob("*.sol")))
    print(f"{len(jobs)} jobs re-observed in {time.perf_counter() - t0:.1f} s; solver calls: {solves['n']}; "
          f"{n_sol} stored solutions")
    shutil.rmtree(work.parent)


if __name__ == "__main__":
    main(sys.argv[1], *(sys.argv[2:3]))
