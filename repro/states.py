"""The physical states as declared units of the harness: one frozen ``StateSpec`` per state.

Everything the harness decides per state is a field here, so that ``observe``, the plan (the reference
state of a claim, the order of the solves), the small-strain twin policy, the stored fields, the
work–precision series, the report's resolution sections and the figures' default scenes loop over
``STATES`` instead of testing state names.  ``tests/repro/test_states.py`` checks each spec against the
observable registry (``repro.observables.registry.names_for``) and ``solvers.api.STATES``.

Adding a state's harness side: a spec here, its observables function (``repro/observables/``), its
registry entries (``repro/observables/registry.py``), its scene sets and claims (``repro/scenes.py``,
``repro/claims/``).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Callable, Literal, Mapping

import numpy as np

from repro.observables.buckling import buckling_observables
from repro.observables.inplane import TAUT_THRESHOLD, inplane_observables, zone_codes
from repro.observables.wrinkled import wrinkled_observables
from repro.scenes import SCENE_SETS
from solvers.api import Scene, Solution

if TYPE_CHECKING:
    from repro.claims import Claim

__all__ = ["StateSpec", "STATES", "PLANAR", "BUCKLING", "TENSION_FIELD", "WRINKLED", "Twin", "TWIN_POLICIES",
           "spec", "observe", "claim_state", "reference_scene", "solve_order"]

Observer = Callable[[Solution], "tuple[dict[str, float], dict[str, np.ndarray]]"]
#: (solution, σ_xx, σ_yy, σ_xy at its triangles' centroids) → extra per-triangle fields to store.
FieldMaker = Callable[[Solution, np.ndarray], "dict[str, np.ndarray]"]
#: The small-strain twin policy of a state's claims (``repro.run.needs_twin``/``late_twin``): "always"
#: (a Green–Lagrange solver is twinned in the first batch), "never", or "when_valued" (twinned in a
#: second batch, only where the claim has a value to compare).
Twin = Literal["always", "never", "when_valued"]
TWIN_POLICIES: tuple[str, ...] = ("always", "never", "when_valued")


def _default(state: str) -> Callable[[str | None], Scene]:
    """The catalogue's default scene (L̃ = 8, ν = 0.4, T̃ = 0.01, clamped, load control) in ``state``."""
    def scene(tier: str | None = None) -> Scene:
        return Scene(state=state)
    return scene


def _wrinkled_default(tier: str | None = None) -> Scene:
    """The base of the tier's wrinkled sweeps: its ε depends on the tier (``repro.scenes``)."""
    return SCENE_SETS["wrinkle_T_sweep"].base_for(tier)


def _zone_field(sol: Solution, sig: np.ndarray) -> dict[str, np.ndarray]:
    """The tension-field zones per triangle (0 slack, 1 wrinkled, 2 taut; ``zone_codes``)."""
    return {"zone": zone_codes(sig[0], sig[1], sig[2], TAUT_THRESHOLD * sol.scene.T)}


@dataclass(frozen=True)
class StateSpec:
    """What the harness knows about one physical state.

    ``observe`` maps a ``Solution`` of the state to (scalars, profiles).  ``as_reference``: the scene
    fields set when another claim uses this state as its ``reference`` (the same physics otherwise, the
    default start; ``repro.plan.reference_scenes``).  ``twin``/``twin_why``: the small-strain twin policy
    of the claims about this state, and the measurement behind it.  ``headline``/``bench_levels``: the
    work–precision series (``repro.workprecision``; tier levels, no ladder shift); ``derived`` names the
    headline columns computed from the observation table rather than by ``observe`` (U − U_TFT).
    ``study``/``title``: the report's resolution section.  ``fields``: extra per-triangle fields to store
    besides u, ζ and σ (``repro.execute.solution_fields``).  ``default_scene(tier)``: the state's default
    scene on a tier.  ``solve_order``: within a ladder level the lower rank is solved first.
    """

    name: str
    title: str
    observe: Observer
    default_scene: Callable[[str | None], Scene]
    as_reference: Mapping[str, object]
    twin: Twin
    twin_why: str
    headline: tuple[str, ...]
    bench_levels: tuple[int, ...]
    bench_why: str
    study: tuple[str, ...]
    derived: tuple[str, ...] = ()
    fields: FieldMaker | None = None
    solve_order: int = 1


PLANAR = StateSpec(
    name="planar", title="Planar state", observe=inplane_observables, default_scene=_default("planar"),
    as_reference=MappingProxyType({"eps": 0.0}),
    twin="always", twin_why="the Green–Lagrange departure of the planar state is O(T̃) (gl_departure)",
    headline=("x_star_mid", "x_max_mid", "peak_compression_mid", "U"), bench_levels=(-3, -2, -1, 0, 1),
    bench_why="a planar solve costs < 0.5 s on ci 0 (README, \"Tiers\")",
    study=("x_star_mid", "x_max_mid", "peak_compression_mid"), solve_order=0)

BUCKLING = StateSpec(
    name="buckling", title="Buckling threshold", observe=buckling_observables,
    default_scene=_default("buckling"), as_reference=MappingProxyType({}),
    twin="always", twin_why="as the planar state: the threshold is computed on its planar prestress",
    headline=("eps_c", "mode_wavelength"), bench_levels=(-2, -1, 0, 1),
    bench_why="≈ 4–8 s fem, 2–5 s dmesh per solve on ci 0",
    study=("eps_c", "mode_wavelength"))

TENSION_FIELD = StateSpec(
    name="tension_field", title="Tension field", observe=inplane_observables,
    default_scene=_default("tension_field"), as_reference=MappingProxyType({"eps": 0.0}),
    twin="never",
    twin_why=("a dmesh tension-field ladder costs as much at T̃·1e-4 as at T̃ (ci 0, +1, +2: ≈ 2, 15, 100 s), "
              "and the small-strain limit of the relaxed sheet is itself what tft_contraction_exponent "
              "asks about; there the solvers are compared at the claim's T̃ as they are, and the report "
              "says so"),
    headline=("x_star_mid", "U", "delta_center", "min_principal_over_T"), bench_levels=(-2, -1, 0, 1),
    bench_why=("ci+1 costs ≈ 70 s (fem) and ≈ 15 s (dmesh); dmesh cannot fold below ci −1, so its −2 "
               "point measures the unfolded state's error"),
    study=("x_star_mid", "U", "delta_center", "min_principal_over_T"), fields=_zone_field)

WRINKLED = StateSpec(
    name="wrinkled", title="Wrinkled state", observe=wrinkled_observables, default_scene=_wrinkled_default,
    as_reference=MappingProxyType({}),
    twin="when_valued",
    twin_why=("at T̃ = 0.01 the Green–Lagrange departure of the wrinkled state is not small: dmesh's "
              "small-strain twin agrees with fem where dmesh at T̃ does not "
              "(benchmarks/RESULTS_wrinkled_cross.md, \"Against dmesh's small-strain twin\"); it is solved "
              "only where the claim has a value, since the rows are often under-resolved (on ci every "
              "dmesh wrinkled claim is: their 30 twin solves cost 189 s and changed nothing)"),
    headline=("wrinkle_wavelength", "wrinkle_amplitude", "U_minus_tft"), bench_levels=(-2, -1, 0),
    bench_why=("the claims' own ladder of the default wrinkled scene (no wrinkled ladder shift in either "
               "solver), so the main job reuses its solves; U − U_TFT pairs each level with the "
               "tension-field row of that level, also a claim solve.  Coarse levels that do not resolve λ "
               "give no order (``repro.fit.ladder_error``), and a finest level that does not resolve it "
               "gives no error at all (dmesh on ci)"),
    study=("wrinkle_wavelength", "wrinkle_amplitude", "U", "peak_compression_mid", "rows_per_wavelength"),
    derived=("U_minus_tft",))

#: The four states, in the paper's order (as ``solvers.api.STATES``).
STATES: Mapping[str, StateSpec] = MappingProxyType(
    {s.name: s for s in (PLANAR, BUCKLING, TENSION_FIELD, WRINKLED)})


def spec(state: str) -> StateSpec:
    """The spec of ``state``; a clear error for a state the harness does not know."""
    try:
        return STATES[state]
    except KeyError:
        raise KeyError(f"state must be one of {tuple(STATES)}, got {state!r}") from None


def observe(sol: Solution) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """(scalars, profiles) of a solution, by its state's ``observe``."""
    return spec(sol.scene.state).observe(sol)


def claim_state(c: Claim) -> StateSpec:
    """The spec of the state a claim is about: that of its scene set (its reference state aside)."""
    return spec(SCENE_SETS[c.scenes].state)


def reference_scene(scene: Scene, state: str) -> Scene:
    """``scene`` in the reference ``state``: the same physics, the default start, and the state's
    ``as_reference`` fields (ε = 0 for the planar state and the tension field)."""
    return scene.replace(state=state, start="default", **spec(state).as_reference)


def solve_order(scene: Scene) -> int:
    """The rank of ``scene``'s state within a ladder level (the planar state first: cheapest, and the
    reference of other states)."""
    return spec(scene.state).solve_order
