"""Which (claim, solver) pairs get a small-strain twin for the cross-solver check, and when it is solved."""

from __future__ import annotations

import math

from repro.claims import CLAIMS
from repro.evaluate import ClaimResult
from repro.plan import SMALL_STRAIN_FACTOR
from repro.run import late_twin, needs_twin, planned_jobs, twin_comparable

BY_ID = {c.id: c for c in CLAIMS}


def _twin_jobs(claim_id: str, solver: str) -> list:
    c = BY_ID[claim_id]
    base = {j.scene.T for j in planned_jobs([c], {c.id: [solver]}, "ci")}
    return [j for j in planned_jobs([c], {c.id: [solver]}, "ci")
            if any(math.isclose(j.scene.T, T * SMALL_STRAIN_FACTOR) for T in base)]


def test_the_green_lagrange_solver_is_twinned_except_on_tension_field_claims() -> None:
    wrinkled = [c for c in CLAIMS if "wrinkled" in c.needs]
    tft_only = [c for c in CLAIMS if "tension_field" in c.needs and "wrinkled" not in c.needs]
    planar = [c for c in CLAIMS if c.needs == ("planar",)]
    assert wrinkled and tft_only and planar
    assert all(needs_twin(c, "dmesh") for c in wrinkled + planar)
    assert not any(needs_twin(c, "dmesh") for c in tft_only)
    assert not any(needs_twin(c, "fem") for c in CLAIMS)  # small strain: no twin
    assert all(late_twin(c, "dmesh") for c in wrinkled) and not any(late_twin(c, "dmesh") for c in planar)


def test_a_wrinkled_twin_is_planned_only_once_the_claim_has_a_value() -> None:
    """The planar claims' twins are in the first batch; a wrinkled claim's are not (``run`` adds them
    after the first verdicts, where the claim's value is finite: ``twin_comparable``)."""
    planar = next(c for c in CLAIMS if c.needs == ("planar",) and "dmesh" in c.solvers)
    assert _twin_jobs(planar.id, "dmesh")
    assert not _twin_jobs("wrinkle_wavelength_eps", "dmesh")
    c = BY_ID["wrinkle_wavelength_eps"]
    nan = ClaimResult(claim=c.id, solver="dmesh", verdict="inconclusive", reason="under-resolved")
    val = ClaimResult(claim=c.id, solver="dmesh", verdict="pass", reason="", value=0.25)
    assert not twin_comparable(c, nan) and twin_comparable(c, val)
    assert twin_comparable(planar, ClaimResult(claim=planar.id, solver="dmesh", verdict="fail", reason=""))
