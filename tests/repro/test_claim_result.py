"""``ClaimResult`` is a frozen record: each step of the judging returns a new one (issue 21)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from repro import verdict as V
from repro.agreement import DISAGREE, NOT_APPLICABLE, with_agreement
from repro.claims import by_id
from repro.evaluate import ClaimResult, evaluate
from repro.results import Store


def test_a_claim_result_cannot_be_changed_in_place():
    r = ClaimResult("c", "fem", V.PASS, "ok")
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.verdict = V.FAIL  # type: ignore[misc]


def test_a_missing_row_is_flagged_not_written_as_a_column(tmp_path):
    """The runner tells "not solved yet" from a verdict by ``missing``, never by the reason's words;
    claims.csv keeps its columns."""
    r = evaluate(by_id("plane_linear_in_load"), "fem", Store(tmp_path / "ci"), "ci", version="v")
    assert r.missing and r.verdict == V.INCONCLUSIVE and r.solver_verdict == V.INCONCLUSIVE
    assert "missing" not in r.record()
    assert not ClaimResult("c", "fem", V.SKIPPED, "claim not defined for this solver").missing


def test_agreement_returns_new_records_and_leaves_its_inputs():
    a = ClaimResult("c", "fem", V.PASS, "fine", value=1.0, uncertainty=1e-3, evidence="e")
    b = ClaimResult("c", "dmesh", V.FAIL, "off", value=2.0, uncertainty=1e-3)
    skipped = ClaimResult("c", "evolver", V.SKIPPED, "not available")
    out = with_agreement([a, b, skipped])
    assert [r.solver for r in out] == ["fem", "dmesh", "evolver"]
    assert a.verdict == V.PASS and a.agreement == "" and a.reason == "fine"  # unchanged
    assert [r.agreement for r in out] == [DISAGREE, DISAGREE, NOT_APPLICABLE]
    assert out[0].verdict == V.INCONCLUSIVE and out[0].reason == "solvers disagree (would be pass: fine)"
    assert out[0].solver_verdict == a.solver_verdict and out[2].agreement_text == "n/a"
    assert math.isclose(out[1].value, 2.0)
