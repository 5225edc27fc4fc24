"""Bad input raises a SceneError naming the parameter and its range, before any work starts."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from solvers.api import Resolution, Scene, SceneError


@pytest.mark.parametrize("kw,name", [
    (dict(nu=0.5), "nu"), (dict(nu=-0.1), "nu"), (dict(T=0.0), "T"), (dict(T=0.5), "T"),
    (dict(eps=-1e-9), "eps"), (dict(L=0.5), "L"), (dict(L=math.nan), "L"), (dict(T=math.inf), "T"),
    (dict(state="crumpled"), "state"), (dict(loading="push"), "loading"), (dict(clamp="glued"), "clamp"),
    (dict(state="wrinkled", eps=0.0), "eps"), (dict(state="tension_field", eps=1e-8), "eps"),
    (dict(nu="abc"), "nu"), (dict(n_modes=0), "n_modes"),
])
def test_bad_scene(kw, name):
    with pytest.raises(SceneError, match=name):
        Scene(**kw)


@pytest.mark.parametrize("kw,name", [(dict(tier="huge"), "tier"), (dict(level=9), "level")])
def test_bad_resolution(kw, name):
    with pytest.raises(SceneError, match=name):
        Resolution(**kw)


def test_from_thickness_converts_with_B():
    s = Scene.from_thickness(4e-5, T=0.01, nu=0.4)
    assert s.eps == pytest.approx((4e-5) ** 2 / (12 * (1 - 0.16) * 0.01))
    with pytest.raises(SceneError, match="t_over_W"):
        Scene.from_thickness(0.0)


@given(L=st.floats(allow_nan=True, allow_infinity=True), nu=st.floats(allow_nan=True, allow_infinity=True),
       T=st.floats(allow_nan=True, allow_infinity=True), eps=st.floats(allow_nan=True, allow_infinity=True),
       state=st.sampled_from(["planar", "buckling", "tension_field", "wrinkled", "bogus"]))
def test_fuzz_scene(L, nu, T, eps, state):
    """Any parameters give either a valid scene or a SceneError that names a parameter."""
    try:
        s = Scene(state=state, L=L, nu=nu, T=T, eps=eps)
    except SceneError as exc:
        assert any(p in str(exc) for p in ("L", "nu", "T", "eps", "state"))
        return
    assert 1 <= s.L <= 1000 and 0 <= s.nu < 0.5 and 0 < s.T < 0.5 and s.eps >= 0
    assert math.isfinite(s.L + s.nu + s.T + s.eps)


def test_paper_tier_density():
    assert Resolution("paper").n_triangles(8.0) == 695_000
    assert Resolution("paper").n_triangles(16.0) == 1_390_000


@pytest.mark.parametrize("n", [0, 7, 2.5, 10**9])
def test_bad_triangle_budget(n):
    with pytest.raises(SceneError, match="triangles"):
        Resolution("ci", 0, n)


def test_triangle_budget_is_a_resolution():
    """A budget off the tier grid is a Resolution with its own key (not a look-alike object)."""
    r = Resolution.budget(12_345)
    assert r.n_triangles(4.0) == r.n_triangles(32.0) == 12_345
    assert r.key() == "n12345" and r.key() != Resolution("ci", 0).key()
