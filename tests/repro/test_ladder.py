"""The resolution ladder: a solver's LADDER_SHIFT moves every scene of a claim together."""

from __future__ import annotations

from repro import run as R
from repro.claims import CLAIMS, by_id
from solvers import get_solver


def test_mixed_state_claim_compares_states_on_one_mesh() -> None:
    """tft_taut_zone_shorter compares x*_TFT with x*_plane: for dmesh (tension field shifted up) the
    planar reference must be solved on the same shifted levels, not on the planar ladder."""
    c = by_id("tft_taut_zone_shorter")
    shift = get_solver("dmesh").ladder_shift["tension_field"]
    assert shift >= 1 and get_solver("dmesh").ladder_shift.get("planar", 0) == 0
    jobs = R.jobs_for([c], ["dmesh"], "ci")
    levels = {st: sorted({j.resolution.level for j in jobs if j.scene.state == st})
              for st in ("planar", "tension_field")}
    assert levels["planar"] == levels["tension_field"] == [lv + shift for lv in R.LADDER]
    for lv in R.LADDER:
        assert R.resolution_for("dmesh", c, "ci", lv).level == lv + shift
        assert R.resolution_for("fem", c, "ci", lv).level == lv


def test_planar_claims_are_not_shifted() -> None:
    c = next(c for c in CLAIMS if c.needs == ("planar",))
    assert [R.resolution_for("dmesh", c, "ci", lv).level for lv in R.LADDER] == list(R.LADDER)
