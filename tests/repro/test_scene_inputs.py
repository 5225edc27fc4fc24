"""Scene and Resolution inputs: every input is either normalised to one key or refused with a SceneError
naming the parameter and its valid range (issue 22), and the keys of valid scenes are unchanged."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from solvers.api import Resolution, Scene, SceneError

SCENE_FIELDS = tuple(Scene.__dataclass_fields__)
RESOLUTION_FIELDS = tuple(Resolution.__dataclass_fields__)


# -- the cases of the issue -------------------------------------------------------------------------------

def test_tiny_tension_is_refused_with_its_range():
    """T̃ = 1e-200 was accepted and later divided by zero (U/T̃², T̃² underflows): refused up front."""
    with pytest.raises(SceneError, match=r"T \(tensile strain T̃\) must lie in \[1e-12, 0\.5\)"):
        Scene(T=1e-200)
    with pytest.raises(SceneError, match=r"T \(tensile strain"):
        Scene.from_thickness(1e-5, T=1e-200)
    assert Scene(T=1e-12).T == 1e-12 and Scene(T=1e-6).T == 1e-6


@pytest.mark.parametrize("kw,name", [
    (dict(L=True), "L"), (dict(L=np.bool_(True)), "L"), (dict(n_modes=True), "n_modes"),
    (dict(seed=True), "seed"), (dict(seed=False), "seed"), (dict(nu=False), "nu"), (dict(T="0.01"), "T"),
    (dict(seed=-1), "seed"), (dict(seed=2**40), "seed"), (dict(L=10**400), "L"),
    (dict(n_modes=6.0), "n_modes"),
    (dict(start="sine³"), "start"), (dict(start=7), "start"), (dict(state=["planar"]), "state"),
    (dict(state=np.array(["planar"])), "state"), (dict(loading=None), "loading"),
])
def test_scene_refuses(kw, name):
    with pytest.raises(SceneError, match=f"^{name} "):
        Scene(**kw)


@pytest.mark.parametrize("kw,name", [
    (dict(level=True), "level"), (dict(level=np.bool_(False)), "level"), (dict(tier=["ci"]), "tier"),
    (dict(tier={"ci": 1}), "tier"), (dict(tier=None), "tier"), (dict(triangles=True), "triangles"),
    (dict(level=0.0), "level"),
])
def test_resolution_refuses(kw, name):
    """``Resolution(tier=['ci'])`` raised TypeError (unhashable), a bool level was level 1."""
    with pytest.raises(SceneError, match=f"^{name} "):
        Resolution(**kw)


@pytest.mark.parametrize("a,b", [
    (dict(nu=-0.0), dict(nu=0)), (dict(nu=-0.0), dict(nu=0.0)), (dict(seed=np.int64(1)), dict(seed=1)),
    (dict(n_modes=np.int32(3)), dict(n_modes=3)), (dict(L=8), dict(L=np.float64(8.0))),
    (dict(T=Fraction(1, 100)), dict(T=0.01)), (dict(state=np.str_("buckling")), dict(state="buckling")),
    (dict(state="wrinkled", eps=2e-7, start="sine07"), dict(state="wrinkled", eps=2e-7, start="sine7")),
    (dict(eps=-0.0, state="tension_field"), dict(state="tension_field")),
])
def test_equal_scenes_have_one_key(a, b):
    """The same scene written two ways is one scene: one key, so it is solved once."""
    sa, sb = Scene(**a), Scene(**b)
    assert sa == sb and sa.key() == sb.key()


def test_equal_resolutions_have_one_key():
    assert Resolution(np.str_("ci"), np.int64(-1)).key() == Resolution("ci", -1).key() == "ci-1"
    assert Resolution("ci", 0, np.int64(5000)).key() == Resolution.budget(5000).key() == "n5000"
    assert type(Resolution("ci", np.int64(2)).level) is int


# -- the keys of valid scenes are unchanged (the results store is keyed by them) --------------------------

#: Computed on e90208e, before inputs were normalised: a store written then must still be read.
PINNED_SCENE_KEYS = [
    (Scene(), "0b99f82cc981"),
    (Scene(state="buckling", nu=0.0), "0efd27321070"),
    (Scene(state="wrinkled", eps=2e-7), "1ae1b115571d"),
    (Scene(state="wrinkled", eps=2e-7, start="sine7"), "c10b935bb84c"),
    (Scene(state="tension_field", T=0.04), "f616dd3efda6"),
    (Scene(state="planar", T=1e-6), "b364193f26ba"),
    (Scene(state="buckling", n_modes=3, seed=1, L=16.0), "fd3a24d5aaf2"),
    (Scene(state="wrinkled", eps=3.7e-9, T=1e-6, loading="displacement", clamp="sliding", start="random"),
     "8a963171b842"),
]


@pytest.mark.parametrize("scene,key", PINNED_SCENE_KEYS, ids=[k for _, k in PINNED_SCENE_KEYS])
def test_valid_scene_keys_unchanged(scene, key):
    assert scene.key() == key


def test_valid_resolution_keys_unchanged():
    assert [Resolution(t, lv).key() for t, lv in (("ci", 0), ("ci", -2), ("standard", 1), ("paper", -6))] == \
        ["ci+0", "ci-2", "standard+1", "paper-6"]
    assert Resolution.budget(12_345).key() == "n12345"


# -- property: normalised to one key, or refused naming the parameter --------------------------------------

_junk = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**70, 2**70), st.booleans(),
    st.text(max_size=6), st.none(), st.lists(st.integers(), max_size=2),
    st.floats(allow_nan=False, width=32).map(np.float32), st.floats().map(np.float64),
    st.integers(-2**63, 2**63 - 1).map(np.int64), st.booleans().map(np.bool_),
    st.fractions(max_denominator=1000), st.just(-0.0),
)
_plausible = {
    "state": st.sampled_from(["planar", "buckling", "tension_field", "wrinkled", "Planar", ""]),
    "L": st.one_of(st.floats(0.5, 1200), st.integers(0, 1200)),
    "nu": st.one_of(st.floats(-0.1, 0.6), st.just(-0.0), st.just(0)),
    "T": st.one_of(st.floats(0, 0.6), st.floats(1e-300, 1e-6), st.just(1e-200)),
    "eps": st.one_of(st.floats(-1e-6, 1e-3), st.just(-0.0), st.just(0)),
    "loading": st.sampled_from(["load", "displacement", "Load"]),
    "clamp": st.sampled_from(["clamped", "sliding", "free"]),
    "n_modes": st.one_of(st.integers(-2, 210), st.integers(1, 200).map(np.int64)),
    "seed": st.one_of(st.integers(-3, 2**33), st.integers(0, 9).map(np.int64)),
    "start": st.sampled_from(["default", "threshold", "random", "sine7", "sine07", "sine0", "sine201",
                              "sine³", "sine", "sine-1"]),
    "tier": st.sampled_from(["ci", "standard", "paper", "CI"]),
    "level": st.one_of(st.integers(-8, 6), st.integers(-6, 4).map(np.int64)),
    "triangles": st.one_of(st.none(), st.integers(0, 10**9), st.integers(8, 10**8).map(np.int64)),
}


def _inputs(fields):
    """Keyword arguments: each field absent, plausible (valid or just outside) or junk of any type."""
    return st.fixed_dictionaries({}, optional={f: st.one_of(_plausible[f], _junk) for f in fields})


def _check_plain(values: dict) -> None:
    """Every stored value is a plain Python str / float / int (or None), and no zero is -0.0."""
    for name, v in values.items():
        assert v is None or type(v) in (str, float, int), (name, type(v))
        if type(v) is float:
            assert math.isfinite(v) and (v != 0.0 or math.copysign(1.0, v) > 0), (name, v)


@settings(max_examples=400, deadline=None)
@given(kw=_inputs(SCENE_FIELDS))
def test_scene_inputs_normalised_or_refused(kw):
    try:
        s = Scene(**kw)
    except SceneError as exc:
        named = str(exc).split(" ", 1)[0]
        assert named in set(kw) | {"eps"}, (kw, str(exc))  # eps: a default ε = 0 refused for 'wrinkled'
        assert "must" in str(exc)
        return
    _check_plain(s.as_dict())
    again = Scene(**s.as_dict())
    assert again == s and again.key() == s.key()
    # the same values as plain Python numbers give the same key
    plain = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in kw.items()}
    assert Scene(**plain).key() == s.key()


@settings(max_examples=300, deadline=None)
@given(kw=_inputs(RESOLUTION_FIELDS))
def test_resolution_inputs_normalised_or_refused(kw):
    try:
        r = Resolution(**kw)
    except SceneError as exc:
        assert str(exc).split(" ", 1)[0] in set(kw), (kw, str(exc))
        return
    _check_plain(dataclass_values(r))
    assert Resolution(**dataclass_values(r)).key() == r.key()
    assert r.n_triangles(8.0) >= 8


def dataclass_values(obj) -> dict:
    return {f: getattr(obj, f) for f in type(obj).__dataclass_fields__}
