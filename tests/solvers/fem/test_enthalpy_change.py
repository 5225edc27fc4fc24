"""``FvKProblem.enthalpy_change`` (U(q + Δq) − U(q) without cancellation) and the line search's use of it in
the round-off regime (RESULTS_wrinkled_fem.md §14)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from solvers.fem.fvk import FvKProblem, state_parities
from solvers.fem.newton import line_search


def problem(loading: str, py: int | None) -> FvKProblem:
    x = np.linspace(-2.0, 2.0, 9)
    y = np.linspace(-0.5, 0.5, 7)
    return FvKProblem(x, y, nu=0.4, T=0.01, B=1e-9, loading=loading, parities=state_parities(1, py))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**16), loading=st.sampled_from(["load", "displacement"]),
       py=st.sampled_from([1, -1, None]), size=st.floats(1e-6, 1e-1))
def test_equals_the_difference_of_enthalpies(seed, loading, py, size):
    P = problem(loading, py)
    rng = np.random.default_rng(seed)
    q = 1e-2 * rng.standard_normal(P.n)
    dq = size * rng.standard_normal(P.n)
    naive = P.enthalpy(q + dq) - P.enthalpy(q)
    round_off = 1e-13 * (abs(P.enthalpy(q)) + abs(P.enthalpy(q + dq)))
    assert P.enthalpy_change(q, dq) == pytest.approx(naive, rel=1e-9, abs=round_off)


def test_resolves_a_change_far_below_the_round_off_of_U():
    """ΔU(tΔq)/t → ∇U·Δq: at t = 1e-13 to 1e-9 relative, where the difference of enthalpies is noise."""
    P = problem("load", 1)
    rng = np.random.default_rng(1)
    q, dq = 1e-2 * rng.standard_normal(P.n), rng.standard_normal(P.n)
    slope = float(P.gradient(q) @ dq)
    t = 1e-13
    assert P.enthalpy_change(q, t * dq) / t == pytest.approx(slope, rel=1e-9)
    naive = (P.enthalpy(q + t * dq) - P.enthalpy(q)) / t
    assert abs(naive - slope) > 1e-6 * abs(slope)  # what the change replaces really is noise here


class Offset:
    """U = U₀ + ½|q|²: a descent of 1e-24 on a U of 1e4, below its round-off (≈ 2e-12)."""

    def __init__(self, exact: bool) -> None:
        if exact:
            self.enthalpy_change = lambda q, dq: float(q @ dq + 0.5 * dq @ dq)

    def enthalpy(self, q: np.ndarray) -> float:
        return 1e4 + 0.5 * float(q @ q)


@pytest.mark.parametrize("exact, accepted", [(False, False), (True, True)])
def test_line_search_sees_a_descent_below_the_round_off_only_with_the_exact_change(exact, accepted):
    q = np.full(4, 1e-12)
    dq = -q  # the Newton step to the minimum: decrease ½|q|² = 2e-24
    P = Offset(exact)
    _, _, alpha = line_search(P, lambda v: v, q, P.enthalpy(q), dq, float(q @ q), False)
    assert (alpha >= 1.0) is accepted


def test_the_escape_gets_its_own_iteration_cap(monkeypatch):
    """``escape_class`` allows ``ESCAPE_MAX_ITERATIONS`` Newton steps (299 were needed on standard −1)."""
    import types

    from solvers.api import Scene
    from solvers.fem.wrinkled import certificate

    class Stop(Exception):
        pass

    def capture(*args, **kwargs):
        raise Stop(kwargs.get("max_iterations"))

    monkeypatch.setattr(certificate, "minimize", capture)
    x, y = np.linspace(-2.0, 2.0, 9), np.linspace(-0.5, 0.5, 7)
    P = problem("load", 1)
    raw = P.raw(np.zeros(P.n))
    raw["zeta"] = raw["zeta"] + 1e-3
    saddle = types.SimpleNamespace(raw=raw, label="saddle", eps_c=float("nan"))
    with pytest.raises(Stop) as stop:
        certificate.escape_class(Scene(state="wrinkled", eps=1e-7, L=4.0), (x, y), saddle, None)
    assert stop.value.args[0] == certificate.ESCAPE_MAX_ITERATIONS > 200


def test_the_escape_eliminates_the_in_plane_field(monkeypatch):
    """``escape_class`` starts its Newton iteration below the saddle with the in-plane field at its exact
    minimizer for that ζ, and eliminates it in every trial (``relax``): the coupled iteration crawled along
    the pattern's phase valley, 263 steps against 36 (RESULTS_wrinkled_fem.md §17)."""
    import types

    from solvers.api import Scene
    from solvers.fem.wrinkled import certificate

    seen = {}

    class Stop(Exception):
        pass

    def capture(problem, q0, scale, **kwargs):  # type: ignore[no-untyped-def]
        seen.update(problem=problem, q0=q0, relax=kwargs.get("relax"))
        raise Stop

    monkeypatch.setattr(certificate, "minimize", capture)
    x, y = np.linspace(-2.0, 2.0, 9), np.linspace(-0.5, 0.5, 7)
    P = problem("load", 1)
    rng = np.random.default_rng(3)
    q = 1e-3 * rng.standard_normal(P.n)
    saddle = types.SimpleNamespace(raw=P.raw(q), label="saddle", eps_c=float("nan"))
    with pytest.raises(Stop):
        certificate.escape_class(Scene(state="wrinkled", eps=1e-7, L=4.0), (x, y), saddle, None)
    half, q0, relax = seen["problem"], seen["q0"], seen["relax"]
    assert relax is not None
    su = slice(0, half.slices["zeta"].start)
    g = half.gradient(q0)
    assert np.abs(g[su]).max() <= 1e-9 * np.abs(half.gradient(half.from_raw(saddle.raw))[su]).max()
    again = relax(q0)
    assert half.enthalpy_change(q0, again - q0) == pytest.approx(0.0, abs=1e-15 * abs(half.enthalpy(q0)))
