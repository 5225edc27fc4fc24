"""Planar state of the dmesh solver (solvers.dmesh.planar) and its Newton minimizer (solvers.dmesh.newton).

Known answers: the sliding-clamp sheet is in an exactly uniform uniaxial state (finite strain, so the
discrete solution must reproduce it to solver tolerance); the T̃ → 0 limit is compared with linear
elasticity, and the O(T̃) finite-strain departure at T̃ = 0.01 is measured and printed, not hidden.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

from solvers.api import Resolution, Scene
from solvers.dmesh.newton import newton_minimize
from solvers.dmesh.planar import solve, solve_planar

NU = 0.4
COARSE = Resolution("ci", -2)  # ≈ 680 triangles on L̃ = 8: fast, for exact-answer tests
CI = Resolution("ci", 0)


# ---------------------------------------------------------------- helpers: exact uniform uniaxial state
def uniaxial_stretch(T: float, loading: str) -> float:
    """λ_x of the uniform uniaxial state: λ_x = 1 + T̃ (displacement) or the root of λ(λ²−1)/2 = T̃ (load:
    nominal stress P_xx = λ_x S_xx, S_xx = Y E_xx, E_xx = (λ_x² − 1)/2)."""
    if loading == "displacement":
        return 1.0 + T
    lam = 1.0 + T
    for _ in range(60):
        lam -= (0.5 * lam * (lam * lam - 1.0) - T) / (1.5 * lam * lam - 0.5)
    return lam


def uniaxial_exact(T: float, loading: str, L: float, nu: float) -> dict[str, float]:
    lam = uniaxial_stretch(T, loading)
    Exx = 0.5 * (lam * lam - 1.0)
    Eyy = -nu * Exx  # S_yy = 0
    energy = 0.5 * Exx * Exx * L  # W = 1, Y = 1: (1/2) S_xx E_xx per area
    if loading == "load":
        energy -= 2.0 * T * 0.5 * L * (lam - 1.0)
    return {
        "Sxx": Exx,
        "P": lam * Exx,
        "delta": 1.0 - math.sqrt(1.0 + 2.0 * Eyy),
        "energy": energy,
        "grip": 0.5 * L * (lam - 1.0),
    }


# ---------------------------------------------------------------- minimizer
def test_newton_on_quadratic_converges_in_one_step_with_decreasing_energy() -> None:
    rng = np.random.default_rng(0)
    M = sp.random(40, 40, density=0.1, random_state=1)
    A = (M @ M.T + sp.eye(40)).tocsr()
    b = rng.standard_normal(40)
    res = newton_minimize(
        lambda q: 0.5 * q @ (A @ q) - b @ q, lambda q: A @ q - b, lambda q: A, np.zeros(40),
        force_scale=float(np.linalg.norm(b)), rtol=1e-12, linear_solver="superlu",
    )
    assert res.converged and res.iterations == 1
    assert res.history[0]["energy"] < 0.0  # U(0) = 0
    assert np.allclose(A @ res.q, b, rtol=0, atol=1e-10)


def test_newton_energy_decreases_every_step_on_nonconvex_rosenbrock() -> None:
    """Chained Rosenbrock (indefinite Hessian away from the minimum): every accepted step lowers U."""
    n = 20

    def U(q: np.ndarray) -> float:
        return float(np.sum(100.0 * (q[1:] - q[:-1] ** 2) ** 2 + (1.0 - q[:-1]) ** 2))

    def g(q: np.ndarray) -> np.ndarray:
        out = np.zeros_like(q)
        r = q[1:] - q[:-1] ** 2
        out[:-1] += -400.0 * q[:-1] * r - 2.0 * (1.0 - q[:-1])
        out[1:] += 200.0 * r
        return out

    def H(q: np.ndarray) -> sp.csr_matrix:
        d = np.zeros(n)
        d[:-1] += 1200.0 * q[:-1] ** 2 - 400.0 * q[1:] + 2.0
        d[1:] += 200.0
        off = -400.0 * q[:-1]
        return sp.diags([off, d, off], [-1, 0, 1]).tocsr()

    q0 = np.full(n, -1.2)
    res = newton_minimize(U, g, H, q0, force_scale=1.0, rtol=1e-10, max_iter=200, linear_solver="superlu")
    e = [U(q0)] + [h["energy"] for h in res.history]
    plain = [not h["roundoff_accept"] for h in res.history]
    assert all(e[k + 1] < e[k] for k in range(len(e) - 1) if plain[k])
    assert res.converged
    assert np.allclose(res.q, 1.0, atol=1e-8)


def test_newton_reports_non_convergence_honestly() -> None:
    A = sp.diags(np.linspace(1.0, 1e3, 30)).tocsr()
    b = np.ones(30)

    def U(q: np.ndarray) -> float:
        return float(0.25 * np.sum(q**4) + 0.5 * q @ (A @ q) - b @ q)

    res = newton_minimize(U, lambda q: q**3 + A @ q - b, lambda q: sp.diags(3 * q**2) + A, np.full(30, 50.0),
                          force_scale=1.0, rtol=1e-14, max_iter=2, linear_solver="superlu")
    assert not res.converged and res.iterations == 2 and res.residual > 1e-14


# ---------------------------------------------------------------- planar: exact uniform state (sliding)
@pytest.mark.parametrize("loading", ["load", "displacement"])
@pytest.mark.parametrize("T", [1e-6, 0.01, 0.1])
def test_sliding_clamps_give_the_exact_finite_strain_uniaxial_state(loading: str, T: float) -> None:
    scene = Scene(L=8.0, nu=NU, T=T, loading=loading, clamp="sliding")
    sol = solve(scene, COARSE)
    ex = uniaxial_exact(T, loading, scene.L, NU)
    assert sol.meta.converged, sol.meta.message
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-4, 4, 200), rng.uniform(-0.5, 0.5, 200)
    s = sol.sample_stress(x, y)
    assert np.max(np.abs(s[0] / ex["Sxx"] - 1.0)) < 1e-7
    assert np.max(np.abs(s[1:])) < 1e-7 * ex["Sxx"]
    assert sol.realized_tension == pytest.approx(ex["P"], rel=1e-7)
    assert sol.diagnostics["delta_mid"] == pytest.approx(ex["delta"], rel=1e-7)
    assert sol.energy == pytest.approx(ex["energy"], rel=1e-7)
    d = sol.sample_displacement(x, y)
    lam = uniaxial_stretch(T, loading)
    assert np.allclose(d[0], (lam - 1.0) * x, rtol=0, atol=1e-7 * T)


def test_sliding_linear_limit_and_measured_finite_strain_departure() -> None:
    """T̃ → 0: σ_xx/T̃ → 1, Δ̃/T̃ → ν (linear elasticity).  At T̃ = 0.01 the departure is O(T̃): printed."""
    out = {}
    for T in (1e-6, 0.01):
        sol = solve(Scene(L=8.0, nu=NU, T=T, loading="load", clamp="sliding"), COARSE)
        s = sol.sample_stress(np.array([1.0]), np.array([0.2]))
        out[T] = (s[0, 0] / T, sol.diagnostics["delta_mid"] / T)
    assert out[1e-6][0] == pytest.approx(1.0, abs=1e-5)
    assert out[1e-6][1] == pytest.approx(NU, abs=1e-5)
    dep_s = out[0.01][0] - 1.0
    dep_d = out[0.01][1] / NU - 1.0
    print(f"\nT=0.01 finite-strain departure: S_xx/T - 1 = {dep_s:+.3e}, (Delta/T)/nu - 1 = {dep_d:+.3e}")
    assert 0.1 * 0.01 < abs(dep_s) < 10 * 0.01
    assert 0.1 * 0.01 < abs(dep_d) < 10 * 0.01


# ---------------------------------------------------------------- planar: clamped sheet
@pytest.mark.parametrize("loading", ["load", "displacement"])
def test_quarter_domain_reproduces_the_mirrored_full_sheet(loading: str) -> None:
    scene = Scene(L=4.0, nu=NU, T=0.01, loading=loading)
    res = Resolution("ci", -1)
    q = solve_planar(scene, res, symmetric=True)
    f = solve_planar(scene, res, symmetric=False)
    assert q.meta.converged and f.meta.converged
    assert f.meta.extra["n_triangles_mesh"] == q.meta.extra["n_triangles_full_equivalent"]
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-2, 2, 300), rng.uniform(-0.5, 0.5, 300)
    sq, sf = q.sample_stress(x, y), f.sample_stress(x, y)
    assert np.max(np.abs(sq - sf)) < 1e-7 * scene.T
    dq, df = q.sample_displacement(x, y), f.sample_displacement(x, y)
    assert np.max(np.abs(dq - df)) < 1e-7 * scene.T
    assert q.energy == pytest.approx(f.energy, rel=1e-8)
    assert q.realized_tension == pytest.approx(f.realized_tension, rel=1e-8)


def test_load_control_reaction_equals_the_dead_load() -> None:
    sol = solve(Scene(L=8.0, nu=NU, T=0.01, loading="load"), CI)
    assert sol.meta.converged
    assert sol.realized_tension == pytest.approx(0.01, rel=1e-8)


def test_clamped_linear_limit_is_homogeneous_and_finite_strain_departure_is_order_T() -> None:
    x = np.linspace(-4.0, 4.0, 801)
    y = np.zeros_like(x)
    prof = {}
    for T in (1e-6, 2e-6, 0.01):
        sol = solve(Scene(L=8.0, nu=NU, T=T, loading="load"), CI)
        assert sol.meta.converged
        prof[T] = sol.sample_stress(x, y)[1] / T
    scale = np.max(np.abs(prof[1e-6]))
    assert np.max(np.abs(prof[2e-6] - prof[1e-6])) < 1e-4 * scale  # linear response: σ/T independent of T
    dep = np.max(np.abs(prof[0.01] - prof[1e-6])) / scale
    print(f"\nT=0.01 finite-strain departure of sigma_yy(x,0)/T: max|diff|/max|sigma_yy/T| = {dep:.3e}")
    assert 1e-4 < dep < 10 * 0.01


def test_midline_transverse_stress_changes_sign_near_the_clamp() -> None:
    """Part I: σ_yy(x, 0) tensile at the clamp, compressive further in (sign structure only; values in the
    benchmark)."""
    sol = solve(Scene(L=8.0, nu=NU, T=0.01, loading="load"), CI)
    d = np.linspace(0.0, 4.0, 2001)  # distance from the clamp
    syy = sol.sample_stress(4.0 - d, 0 * d)[1] / 0.01
    assert syy[1] > 0
    first_neg = d[np.argmax(syy < 0)]
    x_max = d[np.argmin(syy)]
    print(f"\nci tier: x* = {first_neg:.3f}, x_max = {x_max:.3f}, peak compression/T = {-syy.min():.4e}")
    assert 0.1 < first_neg < 2.0
    assert syy.min() < 0


def test_solution_is_complete_and_mirror_consistent() -> None:
    sol = solve(Scene(L=8.0, nu=NU, T=0.01, loading="displacement"), COARSE)
    for name in ("points", "triangles", "sample_stress", "sample_displacement", "energy", "realized_tension"):
        assert getattr(sol, name) is not None, name
    assert sol.meta.solver == "dmesh" and sol.meta.n_dofs > 0 and sol.meta.iterations >= 1
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, 4, 50), rng.uniform(0, 0.5, 50)
    s, sm = sol.sample_stress(x, y), sol.sample_stress(-x, y)
    assert s.shape == (3, 50)
    assert np.allclose(sm[:2], s[:2]) and np.allclose(sm[2], -s[2])
    u, um = sol.sample_displacement(x, y), sol.sample_displacement(x, -y)
    assert np.allclose(um[0], u[0]) and np.allclose(um[1], -u[1]) and np.all(u[2] == 0)
    assert np.all(np.isnan(sol.sample_stress(np.array([5.0]), np.array([0.0]))))
    # displacement control: the clamp displacement is the prescribed one
    assert np.allclose(sol.sample_displacement(np.array([4.0, -4.0]), np.array([0.3, 0.1]))[0], [0.04, -0.04])
