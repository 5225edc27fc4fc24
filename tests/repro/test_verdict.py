"""The verdict rule: pass/fail/inconclusive boundaries, bounds, agreement."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from repro import verdict as V


@pytest.mark.parametrize("value,u,expected", [
    (1.0, 0.0, V.PASS), (1.09, 0.0, V.PASS), (1.09, 0.01, V.INCONCLUSIVE), (1.2, 0.01, V.FAIL),
    (1.0, 0.1, V.INCONCLUSIVE), (math.nan, 0.0, V.INCONCLUSIVE), (1.0, math.inf, V.INCONCLUSIVE),
])
def test_target(value, u, expected):
    assert V.decide("target", value, u, 1.0, 0.1).verdict == expected


@pytest.mark.parametrize("kind,value,u,expected", [
    ("greater", 1.1, 0.01, V.PASS), ("greater", 0.9, 0.01, V.FAIL), ("greater", 1.01, 0.01, V.INCONCLUSIVE),
    ("less", 0.9, 0.01, V.PASS), ("less", 1.1, 0.01, V.FAIL), ("less", 0.99, 0.01, V.INCONCLUSIVE),
])
def test_bounds(kind, value, u, expected):
    assert V.decide(kind, value, u, 1.0, 0.0).verdict == expected


@given(v=st.floats(-1e6, 1e6), u=st.floats(0, 1e3), tol=st.floats(0, 1e3))
def test_larger_uncertainty_never_turns_inconclusive_into_pass(v, u, tol):
    """Monotonicity: widening the error bar can only move a verdict towards inconclusive."""
    a = V.decide("target", v, u, 0.0, tol).verdict
    b = V.decide("target", v, 2 * u + 1e-9, 0.0, tol).verdict
    assert not (a == V.INCONCLUSIVE and b in (V.PASS, V.FAIL))
    assert not (a == V.PASS and b == V.FAIL) and not (a == V.FAIL and b == V.PASS)


def test_agree():
    assert V.agree(1.0, 0.1, 1.25, 0.1)
    assert not V.agree(1.0, 0.01, 1.3, 0.01)
    assert V.agree(1.0, 0.0, 1.0 + 1e-8, 0.0)
    assert not V.agree(1.0, 0.0, 1.0 + 1e-6, 0.0)
    assert not V.agree(1.0, math.nan, 1.0, 0.1)


def test_rules_text_is_the_docstring():
    assert "PASS if" in V.RULES and "SKIPPED" in V.RULES and "disagree" in V.RULES


# -- what a claim's test does with a result (repro.verdict.test_outcome) -----------------------------------
@pytest.mark.parametrize("refuted,verdict,own,kind", [
    (True, V.FAIL, V.FAIL, "xfail"),
    (True, V.INCONCLUSIVE, V.FAIL, "xfail"),        # the solvers disagree, but the refuting solver says FAIL
    (True, V.INCONCLUSIVE, V.INCONCLUSIVE, "fail"),  # refutation no longer demonstrated: red
    (True, V.PASS, V.PASS, "fail"),
    (False, V.PASS, V.PASS, "pass"),
    (False, V.INCONCLUSIVE, V.PASS, "xfail"),
    (False, V.FAIL, V.FAIL, "fail"),
    (False, V.SKIPPED, V.SKIPPED, "skip"),
    (True, V.SKIPPED, V.SKIPPED, "skip"),
])
def test_outcome_of_a_claim_test(refuted, verdict, own, kind):
    got, message = V.test_outcome(refuted, verdict, own, "why")
    assert got == kind, message
    if refuted and kind == "fail":
        assert "refutation no longer demonstrated" in message
