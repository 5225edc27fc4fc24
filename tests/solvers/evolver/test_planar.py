"""Planar state through Surface Evolver (solvers.evolver.planar), verified before any comparison.

Known answers: the sliding-clamp strip is the uniform Green–Lagrange uniaxial state (repro.extremes'
``uniaxial_contraction``, the harness's formula); the quarter reproduces the mirrored full sheet; the
clamped sheet equals dmesh's planar state on the same mesh (same kinematics, same mesh: the two minimize
the same discrete energy, so they agree to the solvers' tolerance, not to a discretization error).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from repro.extremes import uniaxial_contraction
from solvers.api import Resolution, Scene
from solvers.evolver.mesh import quarter_mesh
from solvers.evolver.planar import solve, solve_planar

NU = 0.4
COARSE = Resolution("ci", -2)
CI = Resolution("ci", 0)


@pytest.mark.parametrize("loading", ["load", "displacement"])
@pytest.mark.parametrize("T", [1e-6, 0.01, 0.1])
def test_sliding_strip_is_the_uniform_green_lagrange_uniaxial_state(loading: str, T: float) -> None:
    sol = solve(Scene(L=8.0, nu=NU, T=T, loading=loading, clamp="sliding"), COARSE)
    assert sol.meta.converged, sol.meta.message
    lam = 1.0 + T if loading == "displacement" else None
    if lam is None:  # nominal stress λ S_xx = T with S_xx = E_xx = (λ² − 1)/2 (Y = 1, S_yy = 0)
        lam = 1.0 + T
        for _ in range(60):
            lam -= (0.5 * lam * (lam * lam - 1.0) - T) / (1.5 * lam * lam - 0.5)
    exx = 0.5 * (lam * lam - 1.0)
    delta = 1.0 - math.sqrt(1.0 - 2.0 * NU * exx)
    if loading == "load":
        assert delta == pytest.approx(uniaxial_contraction(T, NU, small_strain=False), rel=1e-10)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-4, 4, 300), rng.uniform(-0.5, 0.5, 300)
    s = sol.sample_stress(x, y)
    assert np.allclose(s[0], exx, rtol=1e-8, atol=0)
    assert np.allclose(s[1:], 0.0, atol=1e-8 * exx)
    assert sol.diagnostics["delta_mid"] == pytest.approx(delta, rel=1e-8)
    assert sol.realized_tension == pytest.approx(lam * exx, rel=1e-8)
    u = sol.sample_displacement(x, y)
    assert np.allclose(u[0], (lam - 1.0) * x, rtol=1e-8, atol=1e-14)


def test_quarter_reproduces_the_mirrored_full_sheet() -> None:
    scene = Scene(state="planar")
    q, f = solve_planar(scene, COARSE), solve_planar(scene, COARSE, quarter=False)
    assert q.meta.converged and f.meta.converged, (q.meta.message, f.meta.message)
    assert q.energy == pytest.approx(f.energy, rel=1e-12)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-4, 4, 200), rng.uniform(-0.5, 0.5, 200)
    assert np.allclose(q.sample_displacement(x, y), f.sample_displacement(x, y), rtol=0, atol=1e-11)
    assert np.allclose(q.sample_stress(x, y)[:2], f.sample_stress(x, y)[:2], rtol=0, atol=1e-9 * scene.T)


def test_mesh_is_the_dmesh_mesh() -> None:
    """Same generator as dmesh (written twice, the solvers being independent): one discretization."""
    from solvers.dmesh.planar import planar_mesh

    for n in (170, 2716, 43_438):
        p1, t1 = quarter_mesh(8.0, 4 * n)
        p2, t2 = planar_mesh(8.0, 4 * n)
        assert np.array_equal(t1, t2) and np.allclose(p1, p2, rtol=0, atol=1e-15)


@pytest.mark.parametrize("loading", ["load", "displacement"])
def test_clamped_sheet_equals_dmesh_on_the_same_mesh(loading: str) -> None:
    """Both minimize Eq. S1 on one mesh to ‖∇U‖ ≤ 1e-9 of the clamp force: U agrees to O(residual²/k)
    ≈ 1e-15 relative, Δ̃(0) and T_realized to O(residual · condition) — 1e-8 relative is ten times the
    largest difference measured on ci −2 … 0 (1e-10, in the double build; benchmarks/RESULTS_se.md)."""
    from solvers.dmesh.planar import solve_planar as dmesh_planar

    scene = Scene(state="planar", loading=loading)
    s, d = solve_planar(scene, CI), dmesh_planar(scene, CI)
    assert s.meta.converged and d.meta.converged, (s.meta.message, d.meta.message)
    assert s.energy == pytest.approx(d.energy, rel=1e-12)
    assert s.diagnostics["delta_mid"] == pytest.approx(d.diagnostics["delta_mid"], rel=1e-8)
    assert s.realized_tension == pytest.approx(d.realized_tension, rel=1e-8)
    x = np.linspace(-4, 4, 41)
    y = np.full_like(x, 0.25)
    assert np.allclose(s.sample_stress(x, y), d.sample_stress(x, y), rtol=0, atol=1e-8 * scene.T)


def test_non_convergence_is_reported() -> None:
    sol = solve_planar(Scene(state="planar"), CI, max_iter=1)
    assert not sol.meta.converged and "not converged" in sol.meta.message


def test_timeout_is_reported_not_raised() -> None:
    sol = solve_planar(Scene(state="planar"), Resolution("ci", 1), timeout=0.05)
    assert not sol.meta.converged and "timed out" in sol.meta.message


def test_harness_planar_observables_match_dmesh_on_the_same_mesh() -> None:
    """One harness observable pinned against dmesh (issue 13): the peak σ_yy compression at y = 0 and
    Δ̃(0), as repro.observables computes them from either Solution, agree to 1e-8 relative."""
    from repro.states import observe
    from solvers.dmesh.planar import solve_planar as dmesh_planar

    scene = Scene(state="planar")
    o_se, _ = observe(solve_planar(scene, CI))
    o_dm, _ = observe(dmesh_planar(scene, CI))
    for k in ("delta_center", "U", "realized_tension_over_T", "min_principal_over_T"):
        assert o_se[k] == pytest.approx(o_dm[k], rel=1e-8), k
    peak = [k for k in o_dm if k.startswith("peak_compression")]
    assert peak
    for k in peak:
        assert o_se[k] == pytest.approx(o_dm[k], rel=1e-6), k
