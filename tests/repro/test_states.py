"""Each ``repro.states.StateSpec`` against the observable registry, ``solvers.api.STATES``, the claims and
the harness parts that loop over it (plan, twins, work–precision, stored fields)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from repro.claims import CLAIMS
from repro.observables.registry import names_for
from repro.plan import reference_scenes
from repro.run import late_twin, needs_twin
from repro.scenes import SCENE_SETS
from repro.states import STATES, TWIN_POLICIES, claim_state, observe, reference_scene, spec
from repro.workprecision import DERIVED, HEADLINE, LEVELS
from solvers import api
from solvers.api import Scene

SPECS = list(STATES.values())


def test_the_states_are_those_of_the_contract_in_its_order() -> None:
    assert tuple(STATES) == api.STATES
    assert all(name == s.name for name, s in STATES.items())


@pytest.mark.parametrize("st", SPECS, ids=lambda s: s.name)
def test_spec_is_frozen_and_consistent_with_the_registry(st) -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        st.name = "other"  # type: ignore[misc]
    computed = names_for(st.name)
    assert set(st.study) <= computed, f"{st.name}: report names not in the registry"
    assert set(st.headline) <= computed | set(st.derived), f"{st.name}: headline names not computed"
    assert set(st.derived) <= set(DERIVED) and not set(st.derived) & computed
    assert st.twin in TWIN_POLICIES and st.twin_why
    assert len(st.bench_levels) >= 3 and list(st.bench_levels) == sorted(set(st.bench_levels))
    assert HEADLINE[st.name] == st.headline and LEVELS[st.name] == st.bench_levels
    assert set(st.as_reference) <= set(Scene.__dataclass_fields__)


@pytest.mark.parametrize("tier", [None, *api.TIERS])
@pytest.mark.parametrize("st", SPECS, ids=lambda s: s.name)
def test_default_scene_is_in_its_state_and_a_valid_reference(st, tier) -> None:
    sc = st.default_scene(tier)
    assert sc.state == st.name
    # the wrinkled default scene (ε > 0) restated in this state is a valid scene of it: ``as_reference``
    # sets what the state requires (ε = 0 for the planar state and the tension field)
    ref = reference_scene(STATES["wrinkled"].default_scene(tier), st.name)
    assert ref.state == st.name and ref.start == "default"


def test_the_wrinkled_default_scene_depends_on_the_tier() -> None:
    w = STATES["wrinkled"]
    assert w.default_scene("ci").eps != w.default_scene("paper").eps
    assert w.default_scene("ci") in SCENE_SETS["wrinkle_T_sweep"].scenes("ci")


def test_unknown_state_is_a_clear_error() -> None:
    with pytest.raises(KeyError, match="state must be one of"):
        spec("sheared")


def test_a_claim_reference_is_restated_by_its_spec() -> None:
    """ε = 0 for a planar or tension-field reference, as the scenes of those states require."""
    refs = [c for c in CLAIMS if c.reference]
    assert refs
    for c in refs:
        for sc in reference_scenes(c, "ci"):
            assert sc.state == c.reference and sc.start == "default"
            for k, v in STATES[c.reference].as_reference.items():
                assert getattr(sc, k) == v


def test_twin_policy_per_claim() -> None:
    """The runner's twin rule is the state's policy (Green–Lagrange dmesh; fem is small-strain)."""
    for c in CLAIMS:
        pol = claim_state(c).twin
        assert needs_twin(c, "dmesh") == (pol != "never")
        assert late_twin(c, "dmesh") == (pol == "when_valued")
        assert not needs_twin(c, "fem")
    by_state = {claim_state(c).name for c in CLAIMS if late_twin(c, "dmesh")}
    assert by_state == {"wrinkled"}
    assert not any(needs_twin(c, "dmesh") for c in CLAIMS if claim_state(c).name == "tension_field")


def test_derived_column_is_computed_from_its_paired_state() -> None:
    """U − U_TFT of a wrinkled row is U minus the tension-field U of the same solver and level."""
    base = {"solver": "fem", "L": 8.0, "nu": 0.4, "T": 0.01, "loading": "load", "clamp": "clamped",
            "status": "ok"}
    rows = pd.DataFrame([{**base, "state": "wrinkled", "level": 0, "U": -1.0},
                         {**base, "state": "wrinkled", "level": 1, "U": -1.2},
                         {**base, "state": "tension_field", "level": 0, "U": -1.5}])
    for col, (paired, derive) in DERIVED.items():
        assert paired in STATES
        out = derive(rows)
        assert col in out
    out = DERIVED["U_minus_tft"][1](rows).sort_values("level")
    assert out.U_minus_tft.iloc[0] == pytest.approx(0.5) and np.isnan(out.U_minus_tft.iloc[1])


def test_observe_dispatches_on_the_state() -> None:
    """``observe`` calls the spec's function: a solution of an unknown state is refused by name."""
    class Fake:
        scene = type("S", (), {"state": "sheared"})()

    with pytest.raises(KeyError, match="sheared"):
        observe(Fake())  # type: ignore[arg-type]


def test_only_the_tension_field_stores_zones() -> None:
    assert [s.name for s in SPECS if s.fields is not None] == ["tension_field"]
    sol = type("Sol", (), {"scene": Scene(state="tension_field")})()
    sig = np.array([[1e-2, 1e-2, -1e-2], [1e-2, -1e-2, -1e-2], [0.0, 0.0, 0.0]])
    zone = STATES["tension_field"].fields(sol, sig)["zone"]
    assert zone.dtype == np.int8 and list(zone) == [2, 1, 0]


#: Harness modules that decide per state through ``repro.states`` only (a state name as a string literal
#: there would be a decision the specs do not declare).
_BY_SPEC = ("repro/plan.py", "repro/execute.py", "repro/workprecision.py", "repro/report.py",
            "repro/observables/__init__.py", "paper_figures/_common.py",
            "paper_figures/fig_work_precision.py")


@pytest.mark.parametrize("path", _BY_SPEC)
def test_no_state_name_literals_where_the_specs_decide(path) -> None:
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / path).read_text()
    names = "|".join(re.escape(s) for s in STATES)
    found = re.findall(rf"[\"']({names})[\"']", text)
    assert not found, f"{path} tests state names {found}: declare the decision in repro/states.py"
