"""The fem wrinkled state: FvK energy and derivatives, a known post-buckling answer, scaling invariance,
the minimum certificate, determinism and the planar limit above threshold."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

from solvers.api import Resolution, Scene
from solvers.fem import wrinkled as wr
from solvers.fem.eigen import inertia
from solvers.fem.fvk import FvKProblem, state_parities
from solvers.fem.linalg import SPDSolver
from solvers.fem.newton import minimize
from solvers.fem.plate import graded_nodes
from solvers.fem.wrinkled.field import WrinkledField, wrinkle_count
from solvers.fem.wrinkled.starts import _bump_raw, _project_zeta, planar_state, relaxed_start

SPACES = {"full": None, "y-even": state_parities(1, 1), "y-odd": state_parities(1, -1),
          "half": state_parities(1, None)}


def small_problem(space: str, loading: str, B: float = 1e-5) -> FvKProblem:
    x = graded_nodes(-2.0, 2.0, 8, grading=1.3)
    y = graded_nodes(-0.5, 0.5, 6)
    return FvKProblem(x, y, nu=0.4, T=0.01, B=B, loading=loading, parities=SPACES[space])


@pytest.mark.parametrize("space", list(SPACES))
@pytest.mark.parametrize("loading", ["load", "displacement"])
def test_energy_gradient_hessian_against_finite_differences(space: str, loading: str) -> None:
    p = small_problem(space, loading)
    rng = np.random.default_rng(1)
    q = 1e-2 * rng.standard_normal(p.n)
    d = rng.standard_normal(p.n)
    h = 1e-6
    g, H = p.gradient(q), p.hessian(q)
    fd_g = (p.enthalpy(q + h * d) - p.enthalpy(q - h * d)) / (2 * h)
    fd_H = (p.gradient(q + h * d) - p.gradient(q - h * d)) / (2 * h)
    assert abs(fd_g - g @ d) <= 1e-6 * abs(g @ d)
    assert np.linalg.norm(fd_H - H @ d) <= 1e-7 * np.linalg.norm(H @ d)
    # the element-by-element assembly equals the global sparse products
    Href = p.hessian_reference(q)
    assert abs(H - Href).max() <= 1e-12 * abs(Href).max()


def test_quadrant_energy_equals_full_sheet_energy() -> None:
    """A state of the class, expanded to the full sheet, has the same enthalpy and a gradient that the
    class basis sees identically (the quadrant integral ×4 is exact for definite parities)."""
    quad, full = small_problem("y-odd", "load"), small_problem("full", "load")
    q = 1e-2 * np.random.default_rng(2).standard_normal(quad.n)
    qf = full.from_raw(quad.raw(q))
    assert np.allclose(quad.raw(q)["zeta"], full.raw(qf)["zeta"], atol=1e-15)
    assert full.enthalpy(qf) == pytest.approx(quad.enthalpy(q), rel=1e-12)


# ------------------------------------------------------------------------------ known post-buckling
def euler_strut(strain: float, *, L: float = 4.0, B: float = 1e-4, nx: int = 16) -> float:
    """Max deflection of the clamped–clamped FvK strip compressed by ``strain`` (ν = 0, y-independent)."""
    x = graded_nodes(-L / 2, L / 2, nx)
    y = graded_nodes(-0.5, 0.5, 2)
    p = FvKProblem(x, y, nu=0.0, T=-strain, B=B, loading="displacement", parities=state_parities(1, 1))
    solver = SPDSolver()
    q_plane = planar_state(p, solver)
    cz = _project_zeta(p, np.outer(_bump_raw(x, L), np.r_[1.0, 0.0, 1.0, 0.0, 1.0, 0.0]))
    q0 = relaxed_start(p, q_plane, 1e-3 * cz, solver)
    res = minimize(p, q0, 1.0 / np.sqrt(p.reference_diagonal()), energy_scale=strain**2 * L)
    assert res.converged, res.message
    field = WrinkledField(x, y, p.raw(res.q), 0.0)
    return float(np.abs(field.derivative("zeta", np.array([0.0]), np.array([0.2]))).max())


def test_euler_strut_amplitude_follows_the_exact_post_buckling_law() -> None:
    """ν = 0 strip, clamped ends pushed together by a strain Δ: FvK gives a uniform force N = −P_c with
    P_c = 4π²B/L² and ζ = (A/2)(1 + cos 2πx/L), so ½∫ζ′² = (Δ − P_c) L, i.e. A = (2L/π)√(Δ − P_c)."""
    L, B = 4.0, 1e-4
    Pc = 4 * math.pi**2 * B / L**2
    for ratio in (1.5, 2.0, 4.0):
        A = euler_strut(ratio * Pc, L=L, B=B)
        assert A == pytest.approx(2 * L / math.pi * math.sqrt((ratio - 1) * Pc), rel=2e-4)
    assert euler_strut(0.8 * Pc, L=L, B=B) < 1e-8  # below the Euler load the strut stays straight


def test_wrinkle_count_one_rule_for_both_parities() -> None:
    """λ = |y⁺ − y⁻| around the crest nearest the centre is the half period for cos and sin patterns."""
    for n in (4001, 4000):  # with and without a sample at y = 0
        y = np.linspace(-0.5, 0.5, n)
        env = np.exp(-((y / 0.2) ** 2))
        for pattern in (np.cos, np.sin):
            lam, half_waves = wrinkle_count(y, pattern(2 * np.pi * y / 0.1) * env)
            assert lam == pytest.approx(0.05, rel=1e-5) and half_waves >= 10


# ------------------------------------------------------------------------------------ the state
MESH = [(graded_nodes(-4.0, 4.0, 12, grading=1.5), graded_nodes(-0.5, 0.5, 24))]
SCENE = Scene(state="wrinkled", eps=6e-8, start="sine3")


def test_result_does_not_depend_on_the_unknowns_scaling() -> None:
    """From one start in the basin of a minimum (the minimum perturbed by 1e-6 relative), Newton with
    the Jacobi scaling, with no scaling and with the Jacobi scaling times random factors in [0.1, 10]
    reaches the same state.

    NOTE: the *path* of the shifted (non-convex) phase depends on the scaling, because the shift μ I is
    added in scaled unknowns; on this landscape of near-degenerate minima two full solves may then end in
    different minima (found: relative energy differences ~1e-10), and without scaling a 1e-4 perturbation
    already stalls the shifted phase (μ grows to 1e4: the unscaled diagonal spans 1e-8 … 2e2).  The
    minimum itself, and the Newton iteration near it, are scaling invariant, which this test checks.
    """
    a = wr.solve_class(SCENE, MESH, 1)
    assert a.result.converged
    p = a.problem
    rng = np.random.default_rng(5)
    q0 = a.result.q * (1.0 + 1e-6 * rng.standard_normal(p.n))
    base = 1.0 / np.sqrt(p.reference_diagonal())
    scales = [base, np.ones(p.n), base * 10.0 ** rng.uniform(-1, 1, p.n)]
    runs = [minimize(p, q0, s, energy_scale=wr.energy_scale(SCENE)) for s in scales]
    for r in runs:
        assert r.converged, r.message
        assert r.energy == pytest.approx(a.energy, rel=1e-13)
        dz = r.q[p.slices["zeta"]] - a.result.q[p.slices["zeta"]]
        assert np.abs(dz).max() <= 1e-6 * np.abs(a.result.q[p.slices["zeta"]]).max()
    assert np.isfinite(a.condition) and a.condition > 1.0


def test_certificate_rejects_a_saddle() -> None:
    """Below threshold the planar state is stationary but unstable: the certificate must say so."""
    x, y = MESH[0]
    p = FvKProblem(x, y, nu=0.4, T=0.01, B=SCENE.bending_modulus, parities=state_parities(1, 1))
    q = planar_state(p, SPDSolver())
    stationary = minimize(p, q, 1.0 / np.sqrt(p.reference_diagonal()), energy_scale=1e-3, max_iterations=0)
    cert, _ = wr.certify_full_space(SCENE, p, q, stationary, "test")
    assert cert.n_negative > 0 and not cert.certified
    assert cert.n_negative == direct_full_space_inertia(p, q)[0]
    good = wr.solve_class(SCENE, MESH, 1)
    cert, _ = wr.certify_full_space(SCENE, good.problem, good.result.q, good.result, "test")
    assert cert.certified and cert.n_negative == 0
    assert direct_full_space_inertia(good.problem, good.result.q)[0] == 0


def direct_full_space_inertia(cls: FvKProblem, q: np.ndarray) -> tuple[int, int, int]:
    """(negative, zero, positive) eigenvalue counts of the assembled full-space Hessian at the state q of
    the class ``cls`` (the reference the sector certificate replaces)."""
    full = FvKProblem(cls.x_nodes, cls.y_nodes, nu=cls.nu, T=cls.T, B=cls.B, loading=cls.loading)
    return inertia(full.hessian(full.from_raw(cls.raw(q))))


def sector_basis(full: FvKProblem, sector: FvKProblem) -> np.ndarray:
    """P (full.n, sector.n): the full-space unknowns of each sector unknown (a linear map)."""
    zero = full.from_raw(sector.raw(np.zeros(sector.n)))
    return np.column_stack([full.from_raw(sector.raw(e)) - zero for e in np.eye(sector.n)])


@pytest.mark.parametrize("space", ["y-even", "y-odd", "half"])
@pytest.mark.parametrize("loading", ["load", "displacement"])
def test_mirror_sectors_block_diagonalize_the_full_space_hessian(space: str, loading: str) -> None:
    """At a symmetric state each sector's Hessian (``hessian_at`` the class's quadrature state) is the
    full-space Hessian restricted to the sector (Pᵀ H P), the sector bases together span the full space
    and are H-orthogonal, so the sectors' inertias add up to the full space's (Sylvester).  The state (a large
    random ζ of the class, B small) has several negative eigenvalues, so the count is not trivially 0."""
    cls = small_problem(space, loading, B=1e-6)
    full = small_problem("full", loading, B=1e-6)
    q = 0.05 * np.random.default_rng(4).standard_normal(cls.n)
    state = cls.at_quadrature(q)
    H = full.hessian(full.from_raw(cls.raw(q))).toarray()
    sectors = wr.mirror_sectors(dict(cls.parities))
    assert sectors[0] == dict(cls.parities) and len(sectors) == (2 if space == "half" else 4)
    bases, counts = [], np.zeros(3, int)
    for parities in sectors:
        sec = FvKProblem(cls.x_nodes, cls.y_nodes, nu=cls.nu, T=cls.T, B=cls.B, loading=loading,
                         parities=parities)
        P = sector_basis(full, sec)
        Hs = sec.hessian_at(state).toarray()
        assert np.abs(Hs - P.T @ H @ P).max() <= 1e-11 * np.abs(H).max()
        bases.append(P)
        counts += inertia(sp.csr_matrix(Hs))
    Pall = np.hstack(bases)
    assert Pall.shape == (full.n, full.n) and np.linalg.matrix_rank(Pall) == full.n
    off = Pall.T @ H @ Pall
    for i, Pi in enumerate(bases):  # H-orthogonal: the off-diagonal blocks vanish
        for j, Pj in enumerate(bases):
            if i != j:
                assert np.abs(Pi.T @ H @ Pj).max() <= 1e-11 * np.abs(off).max()
    assert tuple(counts) == inertia(sp.csr_matrix(H))
    assert counts[0] > 0


def test_solution_contract_and_determinism() -> None:
    scene = Scene(state="wrinkled", eps=6e-8, start="random", seed=3)
    res = Resolution("ci", -3)
    a, b = wr.solve(scene, res), wr.solve(scene, res)
    assert a.energy == b.energy
    xs, ys = np.linspace(-3.9, 3.9, 7), np.linspace(-0.45, 0.45, 7)
    assert np.array_equal(a.sample_displacement(xs, ys), b.sample_displacement(xs, ys))
    assert a.sample_stress(xs, ys).shape == (3, 7)
    assert len(a.branches) == 2 and {br.label.split(", ")[-1] for br in a.branches} == {"ζ y-even", "ζ y-odd"}
    assert a.energy == min(br.energy for br in a.branches if br.certified) or not a.meta.converged
    assert a.certificate is not None and a.meta.converged == a.certificate.certified
    assert a.h_across and a.rows_needed and a.reference_planar_energy is not None
    assert a.points.shape[1] == 2 and a.triangles.shape[1] == 3


def test_far_above_threshold_returns_the_planar_state() -> None:
    scene = Scene(state="wrinkled", eps=1e-4, start="threshold")  # ε ≈ 100 ε_c
    sol = wr.solve(scene, Resolution("ci", -3))
    assert sol.meta.converged
    assert sol.energy == pytest.approx(sol.reference_planar_energy, rel=1e-12)
    y = np.linspace(-0.5, 0.5, 41)
    assert np.abs(sol.sample_displacement(np.zeros_like(y), y)[2]).max() < 1e-9
    assert sol.diagnostics["eps_c_mesh"] < scene.eps


def test_unstable_direction_descends_from_a_saddle_and_is_absent_at_a_minimum() -> None:
    """Below threshold the planar state is a saddle: its unstable direction v has vᵀHv < 0 and lowers U
    both ways (the gradient vanishes there); at a certified minimum none is found."""
    x, y = MESH[0]
    p = FvKProblem(x, y, nu=0.4, T=0.01, B=SCENE.bending_modulus, parities=state_parities(1, None))
    q = planar_state(p, SPDSolver())
    s = 1.0 / np.sqrt(p.reference_diagonal())
    found = wr.unstable_direction(p, q, s)
    assert found is not None
    v, theta = found
    assert theta < 0.0
    assert float(v @ (p.hessian(q) @ v)) == pytest.approx(theta * float((v / s) @ (v / s)), rel=1e-6)
    U0 = p.enthalpy(q)
    # the quadratic range is narrow (θ ≈ −1e-6, the quartic term takes over at t ≈ 3e-5 here); at
    # t = 2e-6 the drop ½|θ|t² ≈ 2e-18 is ≈ 50× the round-off of U and ≈ 100× the quartic term
    t = 2e-6
    drop = 0.5 * abs(theta) * t**2 * float((v / s) @ (v / s))
    for sign in (1.0, -1.0):
        assert U0 - p.enthalpy(q + sign * t * v) == pytest.approx(drop, rel=0.1)
    good = wr.solve_class(SCENE, MESH, 1)
    half = p.from_raw(good.raw)
    assert wr.unstable_direction(p, half, s) is None


def test_a_saddle_below_every_certified_minimum_is_escaped() -> None:
    from solvers.api import MinimumCertificate

    def cert(n_neg: int) -> MinimumCertificate:
        return MinimumCertificate(gradient_norm=0.0, n_negative=n_neg, symmetry="t", certified=n_neg == 0)

    U = [-1.0, -1.0 - 1e-8, -1.0 - 2e-8]
    assert wr.saddle_to_escape(U, [True] * 3, [cert(0), cert(1), cert(1)]) == 2  # the lowest saddle
    assert wr.saddle_to_escape(U, [True] * 3, [cert(1), cert(1), cert(0)]) is None  # the minimum is lowest
    assert wr.saddle_to_escape(U, [True, True, False], [cert(0), cert(1), cert(1)]) == 1  # unconverged: no
    assert wr.saddle_to_escape([-1.0, -1.0 - 1e-14], [True] * 2, [cert(0), cert(1)]) is None  # round-off
    assert wr.saddle_to_escape([-1.0, -0.5], [True] * 2, [cert(1), cert(1)]) == 0  # none certified


def test_a_class_solve_keeps_its_condition_number_not_its_factor() -> None:
    """issue 22: the result a ClassSolve keeps has no factor or matrix (the largest arrays of a solve),
    its condition estimate was taken before they were released, and the certificate still reuses the
    converged class sector (its decrement is the reduced one's) without factoring it again."""
    cs = wr.solve_class(SCENE, MESH, 1)
    assert cs.result.converged and cs.result.factor is None and cs.result.scaled_hessian is None
    assert math.isfinite(cs.condition) and cs.condition > 1.0
    calls = []
    real = SPDSolver.factor

    def counted(self, K):
        calls.append(K.shape[0])
        return real(self, K)

    SPDSolver.factor = counted
    try:
        cert, info = wr.certify_full_space(SCENE, cs.problem, cs.result.q, cs.result, "test")
    finally:
        SPDSolver.factor = real
    assert cert.certified and cert.gradient_norm == cs.result.decrement
    assert len(calls) == info["mirror_sectors"] - 1  # every sector but the class's own
