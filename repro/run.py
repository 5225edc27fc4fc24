"""The runner: claims → the scenes they need (``plan``) → solves, cached on disk (``execute``) → claim
verdicts (``evaluate``) → the cross-solver check (``agreement``).

``evaluate_claim`` is the one function behind both ``python -m repro run`` and ``tests/test_claims.py``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

import pandas as pd

from repro.agreement import apply_agreement, small_strain_limit
from repro.branches import solve_branch_study, uses_branch_study
from repro.claims import CLAIMS, Claim
from repro.evaluate import ClaimResult, evaluate
from repro.execute import results_dir, run_jobs, solve_and_observe, versions
from repro.plan import LADDER, SMALL_STRAIN_FACTOR, Job, claim_scenes, jobs_for, resolution_for
from repro.results import Store
from solvers import SOLVER_NAMES, get_solver

if TYPE_CHECKING:
    from repro.executors import Executor

__all__ = ["LADDER", "Job", "ClaimResult", "jobs_for", "solve_and_observe", "run_jobs", "evaluate",
           "apply_agreement", "evaluate_claim", "run", "select", "results_dir", "versions", "claim_scenes",
           "resolution_for", "SMALL_STRAIN_FACTOR", "needs_twin", "late_twin", "twin_comparable",
           "planned_jobs"]


def needs_twin(c: Claim, solver: str) -> bool:
    """Whether the cross-solver check needs this solver's small-strain twin of claim ``c``.

    NOTE: no twin for the tension-field claims: a dmesh tension-field ladder costs as much at T̃·1e-4 as
    at T̃ (ci 0, +1, +2: ≈ 2, 15, 100 s), and the small-strain limit of the relaxed sheet is itself what
    tft_contraction_exponent asks about; there the solvers are compared at the claim's T̃ as they are,
    and the report says so.  The wrinkled claims do get one (their tension-field rows too): at T̃ = 0.01
    the Green–Lagrange departure of the wrinkled state is not small — fem's energy gain, A and U − U_TFT
    are 28–34 %, 11–14 % and 33–37 % above dmesh's there, while dmesh's small-strain twin agrees with fem
    within 1–4 % on each (benchmarks/RESULTS_wrinkled_cross.md, "Against dmesh's small-strain twin").
    """
    return (not get_solver(solver).small_strain
            and ("tension_field" not in c.needs or "wrinkled" in c.needs))


def late_twin(c: Claim, solver: str) -> bool:
    """Whether the twin of (c, solver) is solved only once the claim's own value is known: the wrinkled
    claims, whose rows are often under-resolved and then have no value to compare (``twin_comparable``).
    NOTE: measured on ci, where every dmesh wrinkled claim is under-resolved: their 30 twin solves cost
    189 s and changed nothing in the claims table."""
    return needs_twin(c, solver) and "wrinkled" in c.needs


def twin_comparable(c: Claim, r: ClaimResult) -> bool:
    """Whether a twin of claim c can serve the cross-solver check of the result r: the check compares
    finite values only (``agreement.apply_agreement``), so a wrinkled claim without one needs no twin."""
    return not late_twin(c, r.solver) or math.isfinite(r.value)


def evaluate_claim(c: Claim, store: Store, tier: str, solvers: Iterable[str] = SOLVER_NAMES,
                   n_workers: int = 1, quiet: bool = False, version: dict[str, str] | None = None,
                   executor: Executor | None = None, solved: bool = False) -> list[ClaimResult]:
    """Solve what claim ``c`` needs for the ``solvers`` asked for (and their small-strain twins), then
    judge it, with the cross-solver check against every other solver whose rows are already stored.

    Only the solvers asked for are solved (none with ``solved``: the caller, ``run``, has run every
    job of the selection in one batch already).  Where a capable solver was not asked for and has no stored
    rows, the agreement is not checked, and the result says so.  ``executor`` runs the solves
    (``repro.executors``; default: local, ``n_workers`` processes).
    """
    ver = version or versions()
    wanted = [s for s in SOLVER_NAMES if s in set(solvers)]
    results, twins, absent = [], {}, []
    for s in SOLVER_NAMES:
        capable = s in c.solvers and set(c.needs) <= set(get_solver(s).states)
        if capable and s in wanted and not solved:
            run_jobs(store, jobs_for([c], [s], tier), n_workers, quiet, ver, executor)
            if uses_branch_study(c, tier):
                solve_branch_study(store, tier, [s], n_workers, quiet, executor)
        r = evaluate(c, s, store, tier, ver[s])
        if s not in wanted and isinstance(r.reason, str) and r.reason.startswith("no stored observation"):
            absent.append(s)
            continue
        results.append(r)
        if capable and needs_twin(c, s) and twin_comparable(c, r):
            if s in wanted and not solved:
                run_jobs(store, jobs_for([c], [s], tier, SMALL_STRAIN_FACTOR), n_workers, quiet, ver,
                         executor)
            twin = evaluate(c, s, store, tier, ver[s], SMALL_STRAIN_FACTOR)
            if not (isinstance(twin.reason, str) and twin.reason.startswith("no stored observation")):
                twins[s] = small_strain_limit(r, twin)
    apply_agreement(results, twins, per_solver_fit=c.fit == "mesh_variation")
    if absent:
        for r in results:
            if r.agreement == "n/a":
                r.agreement_text = (f"agreement not checked: {', '.join(absent)} not selected and not stored "
                                    f"(run without --solver / a solver -k to check it)")
    return [r for r in results if r.solver in set(wanted)]


def select(expr: str | None, claims: Iterable[Claim] = CLAIMS, solvers: Iterable[str] = SOLVER_NAMES
           ) -> list[tuple[Claim, str]]:
    """(claim, solver) pairs whose name ``<solver>-<claim id>`` matches a pytest-style -k expression."""
    from repro.kexpr import matches

    return [(c, s) for c in claims for s in solvers if not expr or matches(expr, f"{s}-{c.id}")]


def run(expr: str | None = None, tier: str = "ci", solvers: Iterable[str] = SOLVER_NAMES,
        base: Path | str = "results", n_workers: int = 1, quiet: bool = False,
        executor: Executor | None = None) -> pd.DataFrame:
    """Run the selected claims on ``tier``: solve what is missing, evaluate, store and return the table.

    ``executor`` runs the solves (``repro.executors``: default local with ``n_workers`` processes; a
    ``DaskExecutor`` for a cluster); the caller closes it.
    """
    pairs = select(expr, CLAIMS, tuple(solvers))
    store = Store(results_dir(tier, base))
    ver = versions()
    claims = list(dict.fromkeys(c for c, _ in pairs))
    wanted = {c.id: [s for c2, s in pairs if c2 is c] for c in claims}
    # every solve of the selection in one batch, so that parallel workers (or a cluster) see all of it
    run_jobs(store, planned_jobs(claims, wanted, tier), n_workers, quiet, ver, executor)
    studied = [s for s in SOLVER_NAMES
               if any(uses_branch_study(c, tier) and s in wanted[c.id] for c in claims)]
    if studied:  # before the verdicts, which read it (lowest-energy branch, branch spread)
        solve_branch_study(store, tier, studied, n_workers, quiet, executor)
    # the wrinkled claims' twins, where the claim has a value to compare (one more batch)
    late = [j for c in claims for s in wanted[c.id] if late_twin(c, s)
            and twin_comparable(c, evaluate(c, s, store, tier, ver[s]))
            for j in jobs_for([c], [s], tier, SMALL_STRAIN_FACTOR)]
    run_jobs(store, sorted(dict.fromkeys(late), key=lambda j: j.resolution.level), n_workers, quiet, ver,
             executor)
    results: list[ClaimResult] = []
    for c in claims:
        rs = evaluate_claim(c, store, tier, wanted[c.id], n_workers, quiet, ver, executor, solved=True)
        store.write_claims(pd.DataFrame([r.record() for r in rs]))  # each claim as soon as it is judged
        results += rs
    return pd.DataFrame([r.record() for r in results])


def planned_jobs(claims: Iterable[Claim], wanted: dict[str, list[str]], tier: str) -> list[Job]:
    """The jobs of every (claim, wanted solver) pair and of their small-strain twins, without repeats,
    cheap first (``plan.jobs_for``'s order)."""
    jobs: dict[Job, None] = {}
    for c in claims:
        for s in wanted[c.id]:
            if s not in c.solvers or not set(c.needs) <= set(get_solver(s).states):
                continue
            jobs.update(dict.fromkeys(jobs_for([c], [s], tier)))
            if needs_twin(c, s) and not late_twin(c, s):
                jobs.update(dict.fromkeys(jobs_for([c], [s], tier, SMALL_STRAIN_FACTOR)))
    return sorted(jobs, key=lambda j: (j.resolution.level, j.scene.state != "planar"))
