"""One generic test per claim × solver: ``pytest -k <claim_id>`` runs that claim.

It calls the same function as ``python -m repro run`` (``repro.run.evaluate_claim``), on the ``ci`` tier, so the test and the report cannot disagree.  A claim our
numerics refute is a strict xfail whose reason is the finding (``Claim.refuted``); an inconclusive
verdict is an xfail with its cause (never a pass); a state a solver lacks is a skip.
"""

from __future__ import annotations

import pytest

from repro import run as R
from repro import verdict as V
from repro.claims import CLAIMS
from solvers import SOLVER_NAMES

TIER = "ci"


def _params():
    for c in CLAIMS:
        for s in SOLVER_NAMES:
            refuted = s in c.refuted_by
            marks = [pytest.mark.xfail(strict=True, reason=f"refuted: {c.refuted}")] if refuted else []
            yield pytest.param(c, s, id=f"{s}-{c.id}", marks=marks)


_cache: dict[tuple[str, str], R.ClaimResult] = {}


def _outcome(claim, solver, store) -> R.ClaimResult:
    """Verdict of (claim, solver), with the cross-solver agreement applied (solving the twin too)."""
    if (claim.id, solver) not in _cache:
        for r in R.evaluate_claim(claim, store, TIER, quiet=True):
            _cache[(claim.id, r.solver)] = r
    return _cache[(claim.id, solver)]


@pytest.mark.parametrize("claim,solver", list(_params()))
def test_claim(claim, solver, claims_store):
    r = _outcome(claim, solver, claims_store)
    print(f"{claim.id} [{solver}]: {r.verdict} — value {r.value:.6g} ± {r.uncertainty:.2g} "
          f"(paper {claim.paper_value:g}, tol {claim.tolerance:g}); {r.reason}; {r.evidence}; {r.agreement}")
    if r.verdict == V.SKIPPED:
        pytest.skip(r.reason)
    if r.verdict == V.INCONCLUSIVE and solver not in claim.refuted_by:
        pytest.xfail(f"INCONCLUSIVE: {r.reason}")
    assert r.verdict == V.PASS, f"{r.verdict}: {r.reason} (value {r.value:.6g} ± {r.uncertainty:.2g})"
