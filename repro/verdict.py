"""The verdict rule, written once; the report prints ``RULES`` verbatim.

u = sqrt(u_fit² + u_disc²) is the combined standard uncertainty of our value (regression error of the
fit, and the discretization error from the resolution study).  A claim is compared with the paper as
follows, where ``tol`` is the claim's tolerance:

* target claims (a value, an exponent, a constant): PASS if |ours − paper| + 2u ≤ tol, FAIL if
  |ours − paper| − 2u > tol, otherwise INCONCLUSIVE (the uncertainty is too large to decide);
* bound claims (ours > bound, ours < bound): PASS if the whole interval ours ± 2u lies on the claimed
  side, FAIL if it lies wholly on the other side, otherwise INCONCLUSIVE;
* INCONCLUSIVE whatever the numbers if a solve did not converge, a solve failed, the fit was refused
  (fewer than 3 points, less than half a decade), the uncertainty is not finite, or — wrinkled state —
  the finest level does not resolve the wavelength (2λ/h below the rows the solver's own convergence
  test needs for 1 %: "under-resolved"); under-resolved coarser levels are outside the asymptotic range,
  so the discretization error is then safety·|f_finest − f_next| with no order measured; and when the
  tier's scenes lie outside the claim's domain (``SceneSet.outside_domain``: the ci tier's wrinkled
  sweeps sit near threshold, the laws are for ε ≪ ε_c), where a PASS or FAIL would only be indicative
  (the reason says which it would be);
* SKIPPED if the solver does not implement a state the claim needs ("not runnable yet: needs …") —
  "could not check" is never a pass;
* after both solvers ran: if their values differ by more than 2·sqrt(u₁² + u₂²) + 1e-7·max|value| (the
  last term: the convergence tolerance of the nonlinear solves), the solvers disagree and a PASS or FAIL
  of either becomes INCONCLUSIVE.  A geometrically nonlinear solver (dmesh, Green–Lagrange) enters this
  comparison through its small-strain limit — the claim re-run with every T̃ × 1e-4 and extrapolated
  linearly to T̃ → 0 — because the two models differ at O(T̃) by physics; its verdict stays at the
  claim's own T̃ and the departure is reported beside it.  Agreement cannot be checked (and no verdict
  is changed) where a solver's uncertainty is not finite, or for a mesh-variation claim, which is a
  property of each solver's own meshes.  Each solver's own verdict against the paper
  (``solver_verdict``) and the verdict after this check (``verdict``) are both stored;
* tests (``test_outcome``): a claim refuted by a solver is an expected failure only while that
  solver's *own* verdict is FAIL — if it becomes INCONCLUSIVE (or PASS) the test fails, "refutation no
  longer demonstrated"; any other claim passes only on a PASS ``verdict``, is an expected failure when
  INCONCLUSIVE, and skipped when SKIPPED.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PASS", "FAIL", "INCONCLUSIVE", "SKIPPED", "RULES", "Decision", "decide", "agree",
           "combine", "test_outcome"]

PASS, FAIL, INCONCLUSIVE, SKIPPED = "pass", "fail", "inconclusive", "skipped"
COVERAGE = 2.0  # half-width of the uncertainty interval, in standard uncertainties
AGREEMENT_FLOOR = 1e-7  # relative; the nonlinear solves converge to ‖∇U‖ ≤ 1e-10 of the load

RULES = __doc__.split("follows, where ``tol`` is the claim's tolerance:", 1)[1].strip()


@dataclass(frozen=True)
class Decision:
    verdict: str
    reason: str


def combine(*uncertainties: float) -> float:
    """Root-sum-square of independent standard uncertainties."""
    return math.sqrt(sum(float(u) ** 2 for u in uncertainties))


def decide(kind: str, value: float, uncertainty: float, paper_value: float, tolerance: float) -> Decision:
    """Apply the rule to one number.  ``kind`` is "target", "greater" or "less"."""
    if not (math.isfinite(value) and math.isfinite(uncertainty)):
        return Decision(INCONCLUSIVE, f"value or uncertainty not finite ({value}, {uncertainty})")
    half = COVERAGE * uncertainty
    if kind == "target":
        dev = abs(value - paper_value)
        if dev + half <= tolerance:
            return Decision(PASS, f"|ours − paper| + 2u = {dev + half:.3g} ≤ tol {tolerance:.3g}")
        if dev - half > tolerance:
            return Decision(FAIL, f"|ours − paper| − 2u = {dev - half:.3g} > tol {tolerance:.3g}")
        return Decision(INCONCLUSIVE,
                        f"|ours − paper| = {dev:.3g} within 2u = {half:.3g} of tol {tolerance:.3g}")
    if kind in ("greater", "less"):
        sign = 1.0 if kind == "greater" else -1.0
        margin = sign * (value - paper_value)
        word = ">" if kind == "greater" else "<"
        if margin - half > 0:
            return Decision(PASS, f"ours ± 2u lies wholly {word} {paper_value:.6g}")
        if margin + half < 0:
            return Decision(FAIL, f"ours ± 2u lies wholly on the wrong side of {paper_value:.6g}")
        return Decision(INCONCLUSIVE, f"ours ± 2u straddles the bound {paper_value:.6g}")
    raise ValueError(f"kind must be 'target', 'greater' or 'less', got {kind!r}")


def agree(v1: float, u1: float, v2: float, u2: float) -> bool:
    """Two solvers agree if |v₁ − v₂| ≤ 2·sqrt(u₁² + u₂²) + 1e-7·max(|v₁|, |v₂|)."""
    if not all(math.isfinite(v) for v in (v1, u1, v2, u2)):
        return False
    # NOTE: a floor at the nonlinear solves' convergence tolerance, so that two solvers with u ≈ 0 that
    # agree to 1e-9 are not "disagreeing".
    floor = AGREEMENT_FLOOR * max(abs(v1), abs(v2))
    return abs(v1 - v2) <= COVERAGE * combine(u1, u2) + floor


def test_outcome(refuted: bool, verdict: str, solver_verdict: str, reason: str) -> tuple[str, str]:
    """What a claim's test does with a result: ("pass" | "fail" | "xfail" | "skip", message)."""
    if verdict == SKIPPED:
        return "skip", reason
    if refuted:
        if solver_verdict == FAIL:
            return "xfail", "refuted (this solver's own verdict is FAIL)"
        return "fail", (f"refutation no longer demonstrated: "
                        f"this solver's own verdict is {solver_verdict} ({reason})")
    if verdict == PASS:
        return "pass", reason
    if verdict == INCONCLUSIVE:
        return "xfail", f"INCONCLUSIVE: {reason}"
    return "fail", f"{verdict}: {reason}"


test_outcome.__test__ = False  # not a pytest test
