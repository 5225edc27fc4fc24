"""On the archived tiers a level's wrinkled solves go from the largest ε down (each fem ε chain is the start
of every smaller ε's, so rows land one by one); the ci tier's order is the claims' own."""

from __future__ import annotations

from repro import run as R
from repro.claims import by_id


def _wrinkled(tier: str) -> list[tuple[int, float]]:
    c = by_id("wrinkle_wavelength_eps")
    return [(j.resolution.level, j.scene.eps) for j in R.planned_jobs([c], {c.id: ["fem"]}, tier)
            if j.scene.state == "wrinkled"]


def test_the_standard_tier_solves_each_level_from_the_largest_eps_down():
    jobs = _wrinkled("standard")
    levels = [lv for lv, _ in jobs]
    assert levels == sorted(levels) and len(set(levels)) >= 2
    for lv in set(levels):
        eps = [e for l2, e in jobs if l2 == lv]
        assert eps == sorted(eps, reverse=True) and len(eps) >= 3


def test_the_ci_tier_keeps_the_sweeps_order():
    c = by_id("wrinkle_wavelength_eps")
    from repro.plan import jobs_for

    expected = [(j.resolution.level, j.scene.eps) for j in sorted(
        (j for j in jobs_for([c], ["fem"], "ci") if j.scene.state == "wrinkled"),
        key=lambda j: j.resolution.level)]
    assert _wrinkled("ci") == expected
