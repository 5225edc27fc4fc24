"""One generic test per claim × solver: ``pytest -k <claim_id>`` runs that claim.

It calls the same function as ``python -m repro run`` (``repro.run.evaluate_claim``), on the ``ci``
tier, so the test and the report cannot disagree.  A claim our numerics refute is an xfail whose
reason is the finding (``Claim.refuted``) only while that solver's own verdict is FAIL
(``repro.verdict.test_outcome``: an INCONCLUSIVE refutation turns the test red); an
inconclusive verdict is an xfail with its cause (never a pass); a state a solver lacks is a skip.

Before the first claim test, every solve of the selected tests runs in one batch on a pool of
``claim_workers()`` processes (``solved_store``: the batch ``repro run --jobs N`` runs, the claims'
scenes and the branch study), so that a whole-suite run uses every core; each test then judges from the
stored rows.  ``pytest -k <claim>`` solves only what that claim reads.
"""

from __future__ import annotations

import os

import pytest

from repro import run as R
from repro import verdict as V
from repro.claims import CLAIMS
from solvers import SOLVER_NAMES

TIER = "ci"


def _params():
    for c in CLAIMS:
        for s in SOLVER_NAMES:
            yield pytest.param(c, s, id=f"{s}-{c.id}")


_cache: dict[tuple[str, str], R.ClaimResult] = {}

#: Most pool workers by default: each may hold ≈ 2.5 GB (a pool worker keeps its caches; the whole
#: claims part on 2 workers peaked at 2.46 GB in one process, load 4–8, 2026-12-21).
MAX_TEST_WORKERS = 4


def claim_workers() -> int:
    """Worker processes for the claims' solves: ``RIBBON_REPRO_TEST_JOBS`` if set (≥ 1), else the CPUs
    this process may use, at most ``MAX_TEST_WORKERS``."""
    text = os.environ.get("RIBBON_REPRO_TEST_JOBS")
    if text is not None:
        n = int(text) if text.strip().isdigit() else 0
        if n < 1:
            raise ValueError(f"RIBBON_REPRO_TEST_JOBS must be an integer ≥ 1, got {text!r}")
        return n
    return max(1, min(len(os.sched_getaffinity(0)), MAX_TEST_WORKERS))


def selected_pairs(items) -> list[tuple]:
    """The (claim, solver) pairs of the collected ``test_claim`` items, in collection order."""
    pairs = [(it.callspec.params["claim"], it.callspec.params["solver"]) for it in items
             if getattr(it, "originalname", None) == "test_claim" and hasattr(it, "callspec")]
    return list(dict.fromkeys(pairs))


@pytest.fixture(scope="session")
def solved_store(claims_store, request):
    """``claims_store`` with every solve of the selected claim tests done in one batch (``repro.run``'s
    first two batches: the claims' jobs, then the branch study) on ``claim_workers()`` processes."""
    claims, wanted, studied = R.selection(selected_pairs(request.session.items), TIER)
    n = claim_workers()
    R.run_jobs(claims_store, R.planned_jobs(claims, wanted, TIER), n, quiet=True)
    if studied:
        R.solve_branch_study(claims_store, TIER, studied, n, quiet=True)
    return claims_store


def _outcome(claim, solver, store) -> R.ClaimResult:
    """Verdict of (claim, solver), with the cross-solver agreement applied (solving the twin too)."""
    if (claim.id, solver) not in _cache:
        for r in R.evaluate_claim(claim, store, TIER, quiet=True):
            _cache[(claim.id, r.solver)] = r
    return _cache[(claim.id, solver)]


@pytest.mark.parametrize("claim,solver", list(_params()))
def test_claim(claim, solver, solved_store):
    r = _outcome(claim, solver, solved_store)
    print(f"{claim.id} [{solver}]: {r.verdict} (own {r.solver_verdict}) — "
          f"value {r.value:.6g} ± {r.uncertainty:.2g} "
          f"(paper {claim.paper_value:g}, tol {claim.tolerance:g}); "
          f"{r.reason}; {r.evidence}; {r.agreement_text}")
    refuted = solver in claim.refuted_by
    kind, message = V.test_outcome(refuted, r.verdict, r.solver_verdict, r.reason)
    if kind == "skip":
        pytest.skip(message)
    if kind == "xfail":
        pytest.xfail(f"refuted: {claim.refuted}" if refuted else message)
    assert kind == "pass", f"{message} (value {r.value:.6g} ± {r.uncertainty:.2g})"


def test_claim_workers_reads_the_variable_and_refuses_a_bad_one(monkeypatch):
    monkeypatch.setenv("RIBBON_REPRO_TEST_JOBS", "3")
    assert claim_workers() == 3
    for bad in ("0", "two"):
        monkeypatch.setenv("RIBBON_REPRO_TEST_JOBS", bad)
        with pytest.raises(ValueError, match="RIBBON_REPRO_TEST_JOBS"):
            claim_workers()
    monkeypatch.delenv("RIBBON_REPRO_TEST_JOBS")
    assert 1 <= claim_workers() <= min(len(os.sched_getaffinity(0)), MAX_TEST_WORKERS)
