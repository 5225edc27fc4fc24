"""The runner: claims → the scenes they need (``plan``) → solves, cached on disk (``execute``) → claim
verdicts (``evaluate``) → the cross-solver check (``agreement``).

``evaluate_claim`` is the one function behind both ``python -m repro run`` and ``tests/test_claims.py``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterable

import pandas as pd

from repro.agreement import NOT_APPLICABLE, small_strain_limit, with_agreement
from repro.archive_audit import write_manifest
from repro.branches import default_jobs, start_jobs, uses_branch_study, wrinkled_solvers
from repro.claims import CLAIMS, Claim, select
from repro.evaluate import ClaimResult, evaluate
from repro.execute import results_dir, run_jobs, solve_and_observe
from repro.executors import Executor, LocalExecutor
from repro.job_process import ARCHIVED_TIERS
from repro.plan import LADDER, SMALL_STRAIN_FACTOR, Job, claim_scenes, jobs_for, resolution_for
from repro.results import ResultsError, Store
from repro.states import claim_state
from repro.kept_points import KEPT_DIR, pack, unpack
from repro.solver_keep import keep_folders
from repro.versions import code_versions
from solvers import SOLVER_NAMES, get_solver

__all__ = ["LADDER", "Job", "ClaimResult", "jobs_for", "solve_and_observe", "run_jobs", "evaluate",
           "with_agreement", "evaluate_claim", "run", "select", "results_dir", "claim_scenes",
           "resolution_for", "SMALL_STRAIN_FACTOR", "needs_twin", "late_twin", "twin_comparable",
           "planned_jobs", "ClaimReads", "solve_branch_study", "selection"]


def solve_branch_study(store: Store, tier: str = "ci", solvers: Iterable[str] = SOLVER_NAMES,
                       n_workers: int = 1, quiet: bool = False, executor: Executor | None = None) -> None:
    """Solve the branch study (``repro.branches``; what is stored is reused); ``executor`` as for
    ``execute.run_jobs``."""
    solvers = wrinkled_solvers(solvers)
    ver = code_versions(solvers)
    defaults = default_jobs(tier, solvers)
    run_jobs(store, defaults, n_workers, quiet, ver, executor)
    run_jobs(store, start_jobs(store, defaults, ver), n_workers, quiet, ver, executor)


def needs_twin(c: Claim, solver: str) -> bool:
    """Whether the cross-solver check needs this solver's small-strain twin of claim ``c``: a solver that
    is not small-strain, on a claim whose state's twin policy is not "never" (``repro.states``:
    ``StateSpec.twin`` and ``twin_why``, the measurement behind each policy)."""
    return not get_solver(solver).small_strain and claim_state(c).twin != "never"


def late_twin(c: Claim, solver: str) -> bool:
    """Whether the twin of (c, solver) is solved only once the claim's own value is known (the state's
    twin policy "when_valued": the wrinkled claims, whose rows are often under-resolved and then have no
    value to compare, ``twin_comparable``)."""
    return needs_twin(c, solver) and claim_state(c).twin == "when_valued"


def twin_comparable(c: Claim, r: ClaimResult) -> bool:
    """Whether a twin of claim c can serve the cross-solver check of the result r: the check compares
    finite values only (``agreement.with_agreement``), so a wrinkled claim without one needs no twin."""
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
    ver = version or code_versions()
    wanted = [s for s in SOLVER_NAMES if s in set(solvers)]
    results, twins, absent = [], {}, []
    for s in SOLVER_NAMES:
        capable = s in c.solvers and set(c.needs) <= set(get_solver(s).states)
        if capable and s in wanted and not solved:
            run_jobs(store, jobs_for([c], [s], tier), n_workers, quiet, ver, executor)
            if uses_branch_study(c, tier):
                solve_branch_study(store, tier, [s], n_workers, quiet, executor)
        r = evaluate(c, s, store, tier, ver[s])
        if s not in wanted and r.missing:
            absent.append(s)
            continue
        results.append(r)
        if capable and needs_twin(c, s) and twin_comparable(c, r):
            if s in wanted and not solved:
                run_jobs(store, jobs_for([c], [s], tier, SMALL_STRAIN_FACTOR), n_workers, quiet, ver,
                         executor)
            twin = evaluate(c, s, store, tier, ver[s], SMALL_STRAIN_FACTOR)
            if not twin.missing:
                twins[s] = small_strain_limit(r, twin)
    results = with_agreement(results, twins, per_solver_fit=c.fit == "mesh_variation")
    if absent:
        note = (f"agreement not checked: {', '.join(absent)} not selected and not stored "
                f"(run without --solver / a solver -k to check it)")
        results = [replace(r, agreement_text=note) if r.agreement == NOT_APPLICABLE else r for r in results]
    return [r for r in results if r.solver in set(wanted)]


def run(expr: str | None = None, tier: str = "ci", solvers: Iterable[str] = SOLVER_NAMES,
        base: Path | str = "results", n_workers: int = 1, quiet: bool = False,
        executor: Executor | None = None) -> pd.DataFrame:
    """Run the selected claims on ``tier``: solve what is missing, evaluate, store and return the table.

    Each claim is judged and stored in ``claims.csv`` as soon as everything its verdict reads is in
    (``ClaimReads``: its scenes and reference scenes on every capable solver's ladder, their small-strain
    twins, the branch study), while the other solves go on: an interrupted run keeps the verdict of every
    claim whose solves had finished.  The solves still go in three batches (every job of the selection;
    the branch study; the wrinkled claims' late twins), so that parallel workers or a cluster see all of
    each.  ``executor`` runs the solves (``repro.executors``: default local with ``n_workers`` processes;
    a ``DaskExecutor`` for a cluster); the caller closes it.  On the standard tier the store's manifest
    (``results/standard/ARCHIVE.json``, ``repro.archive_audit``) is rewritten at the end, interrupted or
    not, so that the store can be committed as it is.  On the archived tiers the solvers keep what a
    resumed run may reuse (the fem ε chain's minima) in ``<store>/keep/`` (``repro.solver_keep``); the
    run restores them from the committed packs ``<store>/kept/`` first and packs them there at its end,
    interrupted or not (``repro.kept_points``), so that another machine resumes from them too.
    """
    store = Store(results_dir(tier, base))
    solvers = tuple(solvers)
    try:
        with keep_folders(store.root, tier, solvers) as keep:  # the archived tiers' kept intermediates
            unpack(store.root, keep)  # what another machine kept (the committed packs)
            try:
                return _run(store, expr, tier, solvers, n_workers, quiet, executor)
            finally:
                pack(store.root, keep)  # committed and sealed with the tables
    finally:
        if tier == "standard":  # the committed store is sealed at the end of every sitting
            _seal(store)


def _seal(store: Store) -> None:
    """Rewrite the archive's manifest (``archive_audit.write_manifest``) if the folder holds tables or
    kept packs; a table that fails its checksum is left to the audit (the run's own error, if any, is the
    one raised)."""
    if any(store.root.glob("*.csv")) or any(store.root.glob(f"{KEPT_DIR}/*.tar.xz")):
        try:
            write_manifest(store.root)
        except ResultsError:
            pass


def selection(pairs: Iterable[tuple[Claim, str]], tier: str
              ) -> tuple[list[Claim], dict[str, list[str]], list[str]]:
    """The claims of (claim, solver) ``pairs`` in order, the solvers wanted per claim id, and the solvers
    whose branch study a wanted claim reads on ``tier`` (``uses_branch_study``)."""
    pairs = list(pairs)
    claims = list(dict.fromkeys(c for c, _ in pairs))
    wanted = {c.id: [s for c2, s in pairs if c2 is c] for c in claims}
    studied = [s for s in SOLVER_NAMES
               if any(uses_branch_study(c, tier) and s in wanted[c.id] for c in claims)]
    return claims, wanted, studied


def _run(store: Store, expr: str | None, tier: str, solvers: tuple[str, ...], n_workers: int, quiet: bool,
         executor: Executor | None) -> pd.DataFrame:
    ver = code_versions()
    claims, wanted, studied = selection(select(expr, CLAIMS, solvers), tier)
    jobs = planned_jobs(claims, wanted, tier)
    judge = _Judge(claims, wanted, store, tier, ver, studied,
                   lambda c: evaluate_claim(c, store, tier, wanted[c.id], n_workers, quiet, ver, executor,
                                            solved=True))
    notifying = _Notifying(executor if executor is not None else LocalExecutor(n_workers), judge)
    judge.expect(jobs)
    # every solve of the selection in one batch, so that parallel workers (or a cluster) see all of it
    run_jobs(store, jobs, n_workers, quiet, ver, notifying)
    if studied:  # before the verdicts, which read it (lowest-energy branch, branch spread)
        solve_branch_study(store, tier, studied, n_workers, quiet, notifying)
    judge.study_done()
    # the wrinkled claims' twins, where the claim has a value to compare (one more batch)
    late = [j for c in claims for s in wanted[c.id] if late_twin(c, s)
            and twin_comparable(c, evaluate(c, s, store, tier, ver[s]))
            for j in jobs_for([c], [s], tier, SMALL_STRAIN_FACTOR)]
    late = sorted(dict.fromkeys(late), key=lambda j: j.resolution.level)
    judge.expect(late, late_planned=True)
    run_jobs(store, late, n_workers, quiet, ver, notifying)
    judge.check(refresh=True, final=True)
    results = [r for c in claims for r in judge.results[c.id]]
    # once more as one merge in the claims' order: the table's row order does not depend on which
    # claim was ready first (the rows are those stored above)
    store.write_claims(pd.DataFrame([r.record() for r in results]))
    return pd.DataFrame([r.record() for r in results])


class ClaimReads:
    """What the verdict of one claim reads (``evaluate_claim``: every capable solver's rows, the asked
    ones for the verdict, the others for the cross-solver check): the observation keys of its scenes and
    reference scenes on each capable solver's ladder (``jobs``), of their small-strain twins (``twins``),
    and the solvers whose branch study it reads (``study``)."""

    def __init__(self, c: Claim, tier: str, version: dict[str, str]) -> None:
        capable = [s for s in SOLVER_NAMES if s in c.solvers and set(c.needs) <= set(get_solver(s).states)]
        self.jobs = {j.key(version[j.solver]) for j in jobs_for([c], capable, tier)}
        twinned = [s for s in capable if needs_twin(c, s)]
        self.twins = {j.key(version[j.solver]) for j in jobs_for([c], twinned, tier, SMALL_STRAIN_FACTOR)}
        self.study = set(capable) if uses_branch_study(c, tier) else set()


class _Judge:
    """Judges each claim of a run once nothing its verdict reads (``ClaimReads``) can still change:
    no job it reads is planned and not yet stored, the branch study of its solvers is done (where it
    reads one), and the late twins are planned (where it reads a twin that could be one)."""

    def __init__(self, claims: list[Claim], wanted: dict[str, list[str]], store: Store, tier: str,
                 version: dict[str, str], studied: list[str], judge: Callable[[Claim], list[ClaimResult]]
                 ) -> None:
        self.claims, self.store, self.version, self.judge = claims, store, version, judge
        self.reads = {c.id: ClaimReads(c, tier, version) for c in claims}
        self.pending_study = set(studied)
        # every twin that the late batch could solve (it solves those whose claim has a value)
        self.maybe_late = {j.key(version[j.solver]) for c in claims for s in wanted[c.id] if late_twin(c, s)
                           for j in jobs_for([c], [s], tier, SMALL_STRAIN_FACTOR)}
        self.outstanding: set[str] = set()
        self.results: dict[str, list[ClaimResult]] = {}
        self.failed: set[str] = set()

    def expect(self, jobs: Iterable[Job], late_planned: bool = False) -> None:
        """Jobs about to be run: each one a claim reads holds it back until it is stored."""
        self.outstanding |= {j.key(self.version[j.solver]) for j in jobs}
        if late_planned:
            self.maybe_late = set()
        self.check(refresh=True)

    def stored(self, job: Job) -> None:
        self.outstanding.discard(job.key(self.version[job.solver]))
        self.check()

    def study_done(self) -> None:
        self.pending_study = set()
        self.check(refresh=True)

    def ready(self, c: Claim) -> bool:
        r = self.reads[c.id]
        return not (r.jobs & self.outstanding or r.twins & self.outstanding or r.study & self.pending_study
                    or r.twins & self.maybe_late)

    def check(self, refresh: bool = False, final: bool = False) -> None:
        """Judge and store every claim that is ready and not judged yet (``refresh``: first drop from
        the outstanding jobs those the store holds, e.g. re-observed from a stored solution).

        NOTE: a claim whose judging raises while solves are running is left for the ``final`` check,
        after every batch, which judges every claim not judged yet and raises: an error of one claim's
        evaluation stops the run where it always did, not the other claims' solves half-way."""
        if refresh:
            self.outstanding = {k for k in self.outstanding if self.store.get(k) is None}
        for c in self.claims:
            if c.id in self.results or not (final or (self.ready(c) and c.id not in self.failed)):
                continue  # the final check judges every claim left (a job that stored no row: as before)
            try:
                rs = self.judge(c)
            except Exception:
                if final:
                    raise
                self.failed.add(c.id)
                continue
            self.store.write_claims(pd.DataFrame([r.record() for r in rs]))
            self.results[c.id] = rs


class _Notifying:
    """An executor that tells the ``_Judge`` of every stored job (and, before a batch, of the jobs
    ``run_jobs`` has just re-observed from stored solutions); everything else is the wrapped executor's."""

    def __init__(self, inner: Executor, judge: _Judge) -> None:
        self.inner, self.judge = inner, judge

    def run_batch(self, batch: list[Job], finish: Callable[..., None],
                  start: Callable[[Job], bool] | None = None) -> None:
        self.judge.check(refresh=True)

        def finished(job: Job, *rest: object) -> None:
            finish(job, *rest)
            self.judge.stored(job)

        self.inner.run_batch(batch, finished, start)

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name: str) -> object:
        return getattr(self.inner, name)


def planned_jobs(claims: Iterable[Claim], wanted: dict[str, list[str]], tier: str) -> list[Job]:
    """The jobs of every (claim, wanted solver) pair and of their small-strain twins, without repeats:
    every job of a state other than the wrinkled one first, then the wrinkled ones, each group cheap
    first (by level), one solver and state after another within a level.  So the claims of the planar,
    threshold and tension-field states, judged as soon as their solves are in (``run``), do not wait for
    the wrinkled solves' finest level."""
    jobs: dict[Job, None] = {}
    for c in claims:
        for s in wanted[c.id]:
            if s not in c.solvers or not set(c.needs) <= set(get_solver(s).states):
                continue
            jobs.update(dict.fromkeys(jobs_for([c], [s], tier)))
            if needs_twin(c, s) and not late_twin(c, s):
                jobs.update(dict.fromkeys(jobs_for([c], [s], tier, SMALL_STRAIN_FACTOR)))
    # NOTE: within a level, one solver's jobs of one state run together: a serial run drops a solver's
    # reuse caches after the last job of such a run (``executors.last_of_kind``; issue 22).  On the
    # archived tiers the largest ε first: a scene's ε chain (fem) is the start of every smaller ε's, so
    # rows land one by one instead of all at the end of the smallest ε's chain.
    archived = tier in ARCHIVED_TIERS
    return sorted(jobs, key=lambda j: (j.scene.state == "wrinkled", j.resolution.level,
                                       j.scene.state != "planar", j.solver, j.scene.state,
                                       -j.scene.eps if archived else 0.0))
