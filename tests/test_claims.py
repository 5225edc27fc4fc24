"""One generic test per claim × solver: ``pytest -k <claim_id>`` runs that claim.

It calls the same function as ``python -m repro run`` (``repro.run.evaluate_claim``), on the ``ci``
tier, so the test and the report cannot disagree.  A claim our numerics refute is an xfail whose
reason is the finding (``Claim.refuted``) only while that solver's own verdict is FAIL
(``repro.verdict.test_outcome``: an INCONCLUSIVE refutation turns the test red); an
inconclusive verdict is an xfail with its cause (never a pass); a state a solver lacks is a skip.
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
            yield pytest.param(c, s, id=f"{s}-{c.id}")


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
