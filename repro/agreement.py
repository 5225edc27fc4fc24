"""The cross-solver check, over every pair of solvers that produced a number (rule: ``repro.verdict``).

NOTE: the solvers integrate different kinematics (``fem`` small strain, ``dmesh`` Green–Lagrange), which
differ at O(T̃) by physics, not by error.  So the agreement of the *numerics* is checked where the models
coincide: a geometrically nonlinear solver is represented by its small-strain twin (the same claim with
every T̃ multiplied by ``SMALL_STRAIN_FACTOR``, extrapolated linearly to T̃ → 0: ``small_strain_limit``)
when one is given.  Each verdict itself stays at the claim's own T̃, and the departure is reported.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

from repro import verdict as V
from repro.evaluate import ClaimResult
from repro.plan import SMALL_STRAIN_FACTOR

__all__ = ["with_agreement", "small_strain_limit", "AGREE", "DISAGREE", "NOT_APPLICABLE", "NOT_CHECKABLE"]

AGREE, DISAGREE, NOT_APPLICABLE, NOT_CHECKABLE = "agree", "disagree", "n/a", "not checkable"


def small_strain_limit(at_T: ClaimResult, at_fT: ClaimResult, f: float = SMALL_STRAIN_FACTOR) -> ClaimResult:
    """Linear extrapolation to T̃ → 0 from the claim at T̃ and at f·T̃: v₀ = v(fT) − f (v(T) − v(fT))/(1 − f).

    It removes the O(T̃) term of the Green–Lagrange departure exactly (leaving O(f T̃²)).
    """
    if not (math.isfinite(at_T.value) and math.isfinite(at_fT.value)):
        return replace(at_fT)
    g = f / (1.0 - f)
    return replace(at_fT, value=at_fT.value - g * (at_T.value - at_fT.value),
                   uncertainty=V.combine(at_fT.uncertainty, g * at_T.uncertainty, g * at_fT.uncertainty))


def with_agreement(results: list[ClaimResult], twins: dict[str, ClaimResult] | None = None,
                   per_solver_fit: bool = False) -> list[ClaimResult]:
    """The results of one claim, in their order, with ``agreement``/``agreement_text`` set, and a
    PASS/FAIL turned INCONCLUSIVE where the solver disagrees with another (new records: ``ClaimResult``
    is frozen).  ``per_solver_fit``: the claim is a property of each solver's own meshes (mesh
    variation), so no comparison is made."""
    twins = twins or {}
    ran = [r for r in results if r.verdict in (V.PASS, V.FAIL, V.INCONCLUSIVE) and math.isfinite(r.value)]
    if len(ran) < 2 or per_solver_fit:
        why = ("n/a (mesh variation is per solver)" if per_solver_fit and len(ran) >= 2
               else "n/a (one solver)" if ran else "n/a")
        return [replace(r, agreement=NOT_APPLICABLE, agreement_text=why) for r in results]
    texts, status = _compare_pairs(ran, twins)
    out = []
    for r in results:
        if id(r) in status:
            out.append(_checked(r, status[id(r)], "; ".join(texts[id(r)]), twins.get(r.solver)))
        elif not r.agreement:
            out.append(replace(r, agreement=NOT_APPLICABLE, agreement_text="n/a"))
        else:
            out.append(r)
    return out


def _compare_pairs(ran: list[ClaimResult], twins: dict[str, ClaimResult]
                   ) -> tuple[dict[int, list[str]], dict[int, str]]:
    """Every pair of the results that have a number, compared (each through its twin where it has a
    finite one): per result (by ``id``), the comparisons' texts and its agreement status."""
    texts: dict[int, list[str]] = {id(r): [] for r in ran}
    status: dict[int, str] = {id(r): AGREE for r in ran}
    for a, b in itertools.combinations(ran, 2):
        ca, cb = twins.get(a.solver, a), twins.get(b.solver, b)
        if not (math.isfinite(ca.value) and math.isfinite(cb.value)):
            ca, cb = a, b
        if not (math.isfinite(ca.uncertainty) and math.isfinite(cb.uncertainty)):
            text = (f"not checkable: an uncertainty is not finite ({a.solver} {a.value:.4g} ± "
                    f"{a.uncertainty:.2g}, {b.solver} {b.value:.4g} ± {b.uncertainty:.2g})")
            for r in (a, b):
                texts[id(r)].append(text)
                if status[id(r)] == AGREE:
                    status[id(r)] = NOT_CHECKABLE
            continue
        ok = V.agree(ca.value, ca.uncertainty, cb.value, cb.uncertainty)
        text = (f"{'agree' if ok else 'DISAGREE'}: "
                f"|{_label(a, ca)} {ca.value:.4g} − {_label(b, cb)} {cb.value:.4g}| "
                f"{'≤' if ok else '>'} 2·√(u₁²+u₂²) = {2 * V.combine(ca.uncertainty, cb.uncertainty):.2g}")
        for r in (a, b):
            texts[id(r)].append(text)
            if not ok:
                status[id(r)] = DISAGREE
    return texts, status


def _label(r: ClaimResult, compared: ClaimResult) -> str:
    return f"{r.solver}{' (T̃ → 0 twin)' if compared is not r else ''}"


def _checked(r: ClaimResult, agreement: str, text: str, twin: ClaimResult | None) -> ClaimResult:
    """``r`` with its agreement, the geometric-nonlinearity departure from its twin in the evidence,
    and a PASS/FAIL turned INCONCLUSIVE if it disagrees."""
    evidence, verdict, reason = r.evidence, r.verdict, r.reason
    if twin is not None and math.isfinite(twin.value):
        evidence += (f"; geometric-nonlinearity departure at the claim's T̃: "
                     f"{r.value - twin.value:+.3g} "
                     f"(T̃ → 0 twin {twin.value:.6g} ± {twin.uncertainty:.2g})")
    if agreement == DISAGREE and verdict in (V.PASS, V.FAIL):
        verdict, reason = V.INCONCLUSIVE, f"solvers disagree (would be {r.verdict}: {r.reason})"
    return replace(r, agreement=agreement, agreement_text=text, evidence=evidence, verdict=verdict,
                   reason=reason)
