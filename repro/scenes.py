"""Named scene sets: the physical configurations the claims need (data, not code).

Defaults (claims catalogue): L̃ = 8, ν = 0.4, T̃ = 0.01, clamped short edges, free long edges, load
control (rigid grips pulled by T per width, the paper's enthalpy Eq. 1–2).  A scene set is a base scene
and an optional sweep of one parameter; ``scenes()`` expands it.  Sets are validated on import.
"""

from __future__ import annotations

from dataclasses import dataclass

from solvers.api import Scene

__all__ = ["SceneSet", "SCENE_SETS", "EPS_C_PAPER"]

#: Part I's threshold, used only to place wrinkled scenes by ε/ε_c (Eq. 5).
EPS_C_PAPER = 1e-6


@dataclass(frozen=True)
class SceneSet:
    """A base scene and a sweep ``parameter`` over ``values`` (empty: the base scene alone).

    ``tier_bases`` / ``tier_values`` override the base scene / the sweep on named tiers, for the
    wrinkled state, whose wavelength (λ ∝ ε^(1/4)) the coarse ``ci`` meshes resolve only closer to
    threshold than the paper's ε range (the report prints what that costs in fidelity).
    """

    name: str
    base: Scene
    parameter: str = ""
    values: tuple[float, ...] = ()
    tier_values: tuple[tuple[str, tuple[float, ...]], ...] = ()
    tier_bases: tuple[tuple[str, Scene], ...] = ()
    #: (tier, why) where this set's scenes lie outside the domain of the laws measured on it (the
    #: wrinkled sweeps of ``ci``, near threshold, for laws of 0 < ε ≪ ε_c): a PASS or FAIL there is
    #: only indicative and the verdict is INCONCLUSIVE (``repro.evaluate``).
    outside_domain: tuple[tuple[str, str], ...] = ()

    def base_for(self, tier: str | None = None) -> Scene:
        return dict(self.tier_bases).get(tier, self.base)

    def values_for(self, tier: str | None = None) -> tuple[float, ...]:
        return dict(self.tier_values).get(tier, self.values)

    def scenes(self, tier: str | None = None) -> tuple[Scene, ...]:
        """The scenes of this set on ``tier`` (None: the paper's values)."""
        base = self.base_for(tier)
        if not self.parameter:
            return (base,)
        return tuple(base.replace(**{self.parameter: v}) for v in self.values_for(tier))

    @property
    def state(self) -> str:
        return self.base.state


def _sets(*sets: SceneSet) -> dict[str, SceneSet]:
    out: dict[str, SceneSet] = {}
    for s in sets:
        if s.name in out:
            raise ValueError(f"duplicate scene set {s.name!r}")
        if s.parameter and s.parameter not in Scene.__dataclass_fields__:
            raise ValueError(f"scene set {s.name!r}: unknown sweep parameter {s.parameter!r}")
        if bool(s.parameter) != bool(s.values):
            raise ValueError(f"scene set {s.name!r}: a sweep needs both a parameter and values")
        for tier in (None, *dict(s.tier_values), *dict(s.tier_bases)):
            s.scenes(tier)  # validates every scene of the sweep
        out[s.name] = s
    return out


PLANE = Scene(state="planar")
BUCKLING = Scene(state="buckling")
TFT = Scene(state="tension_field")
WRINKLED = Scene(state="wrinkled", eps=0.0037 * EPS_C_PAPER)

#: ε/ε_c of the wrinkled ε sweep: the paper's range on ``standard`` and ``paper``, ε/ε_c = 9.3e-4 … 0.015
#: at T̃ = 0.01 (Fig. 3A's three values 9.3e-4, 0.0037, 0.015 and two log-midway between them: five points
#: over 1.2 decades), i.e. t/W = 1e-5 … 4e-5 (ε = t²/(12(1−ν²) T̃ W²), ν = 0.4, ε_c = 1e-6: 9.7e-6 … 3.9e-5).
#: The paper's t/W = [5e-6, 4e-5] (§III) spans its other loads too: t/W = 5e-6 is ε/ε_c = 2.5e-4 at
#: T̃ = 0.01, below this sweep.  On ``ci``, three points over 0.6 decade closer to threshold:
#: there λ is long enough for fem's ci 0 mesh (2λ/h ≈ 14–20 rows against the 10.8 it needs; at the
#: paper's ε it has 5–10) and a fem solve takes about a minute (benchmarks/RESULTS_wrinkled_fem.md); the
#: far-from-threshold exponents are then tested where they need not hold yet (README, "Tiers").
WRINKLE_EPS_PAPER = (9.3e-4, 0.002, 0.0037, 0.0075, 0.015)
WRINKLE_EPS_CI = (0.1, 0.2, 0.4)
#: ε/ε_c of the wrinkled T̃ and L̃ sweeps on ``ci`` (the paper's 0.0037 elsewhere); on ``ci`` these
#: sweeps have three points each (a fem ci 0 solve costs 1–3 min: benchmarks/RESULTS_wrinkled_fem.md).
#: NOTE: the paper gives no T̃ values for Figs. 5D, 7D, 8B; at ε/ε_c = 0.0037 the standard T̃ sweep
#: 0.005 … 0.04 is t/W = 1.4e-5 … 3.9e-5, inside its t/W range.  The L̃ sweep goes beyond the paper
#: (one L̃ = 8 there): it is the harness's answer to the open question λ(L̃) (scenarios A and B, §V.C).
WRINKLE_EPS_CI_FIXED = 0.2
_NEAR_THRESHOLD = (("ci", "the ci tier's wrinkled scenes "
                         f"(ε/ε_c = {min(WRINKLE_EPS_CI):g}–{max(WRINKLE_EPS_CI):g}) "
                         "lie outside the far-from-threshold domain 0 < ε ≪ ε_c "
                         "of the wrinkled state's laws; "
                         "the paper's range runs on the standard and paper tiers"),)
_WRINKLED_CI = (("ci", WRINKLED.replace(eps=WRINKLE_EPS_CI_FIXED * EPS_C_PAPER)),)

SCENE_SETS: dict[str, SceneSet] = _sets(
    SceneSet("plane", PLANE),
    SceneSet("plane_T_sweep", PLANE, "T", (1e-4, 1e-3, 1e-2)),
    SceneSet("buckling", BUCKLING),
    SceneSet("buckling_L_sweep", BUCKLING, "L", (2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0)),
    SceneSet("buckling_nu_sweep", BUCKLING, "nu", (0.0, 0.2, 0.3, 0.4, 0.49)),
    SceneSet("buckling_T_sweep", BUCKLING, "T", (1e-4, 1e-3, 1e-2)),
    SceneSet("tft", TFT),
    # three loads over 1.2 decades: a TFT solve of the 3D mesh costs tens of seconds each (dmesh)
    SceneSet("tft_T_sweep", TFT, "T", (0.0025, 0.01, 0.04)),
    SceneSet("wrinkle_eps_sweep", WRINKLED, "eps", tuple(f * EPS_C_PAPER for f in WRINKLE_EPS_PAPER),
             tier_values=(("ci", tuple(f * EPS_C_PAPER for f in WRINKLE_EPS_CI)),),
             outside_domain=_NEAR_THRESHOLD),
    SceneSet("wrinkle_T_sweep", WRINKLED, "T", (0.005, 0.01, 0.02, 0.04), tier_bases=_WRINKLED_CI,
             tier_values=(("ci", (0.005, 0.01, 0.02)),), outside_domain=_NEAR_THRESHOLD),
    SceneSet("wrinkle_L_sweep", WRINKLED, "L", (4.0, 8.0, 16.0, 32.0), tier_bases=_WRINKLED_CI,
             tier_values=(("ci", (4.0, 8.0, 16.0)),), outside_domain=_NEAR_THRESHOLD),
)
