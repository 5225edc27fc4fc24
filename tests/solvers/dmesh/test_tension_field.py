"""Tension-field (ε = 0) state of the dmesh solver (solvers.dmesh.tension_field) and its minimizer.

Known answers: a sheet without compression (ν = 0, or sliding grips) must stay exactly flat and equal to
the planar state; a sheet with transverse compression must not fall back to the flat saddle (energy below
U_plane by far more than round-off, folds grown far beyond the seeded perturbation); the minimizer must
find the minima of a double well from its saddle, where the gradient vanishes and only the
negative-curvature step can move.  The quarter-sheet (mirror-symmetric) problem must be the full problem
restricted to its subspace, its solve must equal the full-sheet solve, and the full-space check must catch
a symmetric saddle.
"""

from __future__ import annotations

import numpy as np
import pytest

from solvers.api import Resolution, Scene
from solvers.dmesh.mesh import mirror_quarter, mirror_quarter_sources
from solvers.dmesh.planar import planar_mesh, solve_planar
from solvers.dmesh.stretching import hessian_pattern, second_piola_kirchhoff
from solvers.dmesh.sheet_problem import build_quarter_problem, build_tension_field_problem, expand_quarter
from solvers.dmesh.tension_field import confinement_density, sector_bases, solve_tension_field
from solvers.dmesh.tension_field.driver import _above_minus_kappa
from solvers.dmesh.stretching_hessian import negative_stress_part, tension_field_hessian
from solvers.dmesh.nc_newton import nc_newton_minimize
from tests.solvers.double_well import double_well

NU = 0.4
FOLDING = Resolution("ci", -1)  # ≈ 2.7k triangles, h ≈ 0.08: fine enough for the planar saddle to be unstable
TFT_SCENE = Scene(state="tension_field", T=0.01, nu=NU, L=8.0)


@pytest.fixture(scope="module")
def folded():
    return solve_tension_field(TFT_SCENE, FOLDING)


def _stable_in_full_space(sol) -> bool:
    """λ_min ≥ −κ over all unknowns: the full-space check's inertia (quarter solves), else the value."""
    chk, extra = sol.meta.extra["full_space_check"], sol.meta.extra
    if chk is not None and not extra["full_continuation"]:
        return bool(chk["stable"])
    return bool(extra["lambda_min"] >= -extra["nc_tol"])


# ---------------------------------------------------------------- modified Hessian
def test_negative_stress_part_is_the_negative_spectral_part() -> None:
    rng = np.random.default_rng(3)
    A = rng.standard_normal((200, 2, 2))
    S = A + A.transpose(0, 2, 1)
    S[:5] = 0.0  # degenerate (zero / isotropic) tensors
    S[5:10] = -np.eye(2)
    Sm = negative_stress_part(S)
    for s, sm in zip(S, Sm):
        w, V = np.linalg.eigh(s)
        np.testing.assert_allclose(sm, (V * np.minimum(w, 0.0)) @ V.T, atol=1e-13)


def test_element_hessians_match_stretching_hessian_and_modification_is_psd() -> None:
    pts, tri = planar_mesh(8.0, 120, symmetric=False)
    problem = build_tension_field_problem(pts, tri, TFT_SCENE)
    rng = np.random.default_rng(0)
    q = 0.02 * rng.standard_normal(problem.n_unknowns)
    K, Kp = problem.hessians(q)
    K_ref, Kp_ref = tension_field_hessian(problem.ref, problem.displacement(q), 1.0, NU,
                                          hessian_pattern(problem.ref, (0, 1, 2)))
    K_ref = problem.PT @ K_ref @ problem.P
    Kp_ref = problem.PT @ Kp_ref @ problem.P
    assert abs(K - K_ref).max() <= 1e-13 * abs(K_ref).max()
    assert abs(Kp - Kp_ref).max() <= 1e-13 * abs(Kp_ref).max()
    wK = np.linalg.eigvalsh(K.toarray())
    wKp = np.linalg.eigvalsh(Kp.toarray())
    assert wK.min() < -1e-6 * wK.max()  # the random state is genuinely indefinite ...
    assert wKp.min() >= -1e-12 * wKp.max()  # ... and K⁺ is positive semidefinite


# ---------------------------------------------------------------- minimizer on a known answer
def test_minimizer_leaves_a_saddle_by_negative_curvature_on_a_double_well() -> None:
    """U = (x² − 1)² + y² from the saddle (0, 0): ∇U = 0 there, the minima are (±1, 0), U = 0."""
    U, g, H = double_well()
    res = nc_newton_minimize(U, g, H, np.zeros(2), np.ones(2), force_scale=1.0, nc_tol=1e-8,
                             nc_length=0.1, rtol=1e-10)
    assert res.converged, res.message
    assert res.n_nc_steps >= 1
    np.testing.assert_allclose(abs(res.q[0]), 1.0, atol=1e-9)
    assert abs(res.q[1]) < 1e-9
    E = np.array([1.0] + [h["energy"] for h in res.history])
    assert np.all(np.diff(E) < 0.0)


# ---------------------------------------------------------------- no compression: stays flat
@pytest.mark.parametrize(
    "scene",
    [TFT_SCENE.replace(nu=0.0), TFT_SCENE.replace(clamp="sliding"),
     TFT_SCENE.replace(loading="displacement", nu=0.0)],
    ids=["nu0", "sliding", "nu0-displacement"],
)
def test_sheet_without_compression_stays_flat_and_equals_planar(scene: Scene) -> None:
    sol = solve_tension_field(scene, FOLDING)
    pts, tri = sol.points, sol.triangles
    planar = solve_planar(scene.replace(state="planar"), FOLDING, symmetric=False, mesh=(pts, tri))
    assert sol.meta.converged, sol.meta.message
    assert _stable_in_full_space(sol)
    h = FOLDING.h(scene.L)
    # the seeded ζ₀ = 10⁻³ h ξ must have decayed, not grown
    assert sol.diagnostics["max_abs_zeta"] < 1e-3 * h
    assert abs(sol.energy - planar.energy) <= 1e-9 * abs(planar.energy)
    x = np.linspace(-3.9, 3.9, 31)
    y = np.linspace(-0.45, 0.45, 7)
    X, Yg = (a.ravel() for a in np.meshgrid(x, y))
    np.testing.assert_allclose(sol.sample_displacement(X, Yg)[:2], planar.sample_displacement(X, Yg)[:2],
                               atol=1e-6 * scene.T * scene.L)
    assert sol.diagnostics["phi2_direct_center"] < 1e-9


# ---------------------------------------------------------------- compression: folds
def test_compressed_sheet_does_not_fall_back_to_the_flat_saddle(folded) -> None:
    sol = folded
    h = FOLDING.h(TFT_SCENE.L)
    U_plane = sol.diagnostics["U_plane"]
    assert sol.meta.converged, sol.meta.message
    assert _stable_in_full_space(sol)
    # strictly below the planar saddle by far more than round-off (~1e-16 |U|)
    assert U_plane - sol.energy > 1e-8 * abs(U_plane)
    # folds grew far beyond the seeded ζ₀ = 10⁻³ h ξ (a fall-back would shrink them)
    assert sol.diagnostics["max_abs_zeta"] > 1e-1 * h * np.sqrt(TFT_SCENE.T)
    assert sol.diagnostics["phi2_direct_center"] > 0.0
    # load control: the clamp reaction equals the dead load at equilibrium
    assert abs(sol.realized_tension - TFT_SCENE.T) <= 1e-6 * TFT_SCENE.T


def test_folding_reduces_compression(folded) -> None:
    """Area-weighted compression ⟨max(−s_min, 0)⟩ is strictly reduced below the planar state's on the same
    mesh (a fall-back to the flat saddle would leave it equal).  NOTE: that it vanishes (compression-free
    TFT stress) is a limit under refinement — on this CI mesh folds cannot form within ~14 h of the clamps
    (they need k_y/k_x > (σ_xx/|σ_yy|)^½); the refinement is measured in
    benchmarks/RESULTS_tension_field_dmesh.md, not asserted here."""
    sol = folded
    planar = solve_planar(TFT_SCENE.replace(state="planar"), FOLDING, symmetric=False,
                          mesh=(sol.points, sol.triangles))
    problem = build_tension_field_problem(sol.points, sol.triangles, TFT_SCENE)
    X = sol.points
    u = planar.sample_displacement(X[:, 0], X[:, 1]).T
    S = second_piola_kirchhoff(problem.ref, u, 1.0, NU)
    mean = 0.5 * (S[:, 0, 0] + S[:, 1, 1])
    s_min = mean - np.sqrt((0.5 * (S[:, 0, 0] - S[:, 1, 1])) ** 2 + S[:, 0, 1] ** 2)
    w = problem.ref.area / problem.ref.area.sum()
    planar_compression = float(np.sum(w * np.maximum(-s_min, 0.0)) / TFT_SCENE.T)
    assert planar_compression - sol.diagnostics["mean_abs_compression_over_T"] > 1e-3 * planar_compression


def test_energy_decreases_monotonically(folded) -> None:
    E = np.array(folded.meta.extra["energy_history"])
    assert E.size >= 2
    assert np.all(np.diff(E) <= 0.0)


def test_exact_planar_start_needs_the_negative_curvature_step() -> None:
    """From ζ ≡ 0 the ζ-gradient vanishes identically: only the negative-curvature step can leave."""
    sol = solve_tension_field(TFT_SCENE, FOLDING, amplitude=0.0)
    assert sol.meta.extra["n_negative_curvature_steps"] >= 1
    assert sol.meta.extra["step_kinds"][0] == "negative_curvature"
    assert sol.diagnostics["U_plane"] - sol.energy > 1e-8 * abs(sol.diagnostics["U_plane"])


def test_confinement_density_of_a_uniform_fold() -> None:
    """ζ = s·y on a flat sheet with no in-plane strain: wasted length √(1+s²) − 1 per unit width."""
    pts, tri = planar_mesh(2.0, 200, symmetric=False)
    problem = build_tension_field_problem(pts, tri, TFT_SCENE.replace(L=2.0))
    u = np.zeros((pts.shape[0], 3))
    s = 0.07
    u[:, 2] = s * pts[:, 1]
    w_arc, w9 = confinement_density(problem.ref, u)
    np.testing.assert_allclose(w_arc, np.sqrt(1.0 + s * s) - 1.0, rtol=1e-12)
    np.testing.assert_allclose(w9, 0.5 * s * s, rtol=1e-12)


# ---------------------------------------------------------------- symmetry reduction
SCENES_BC = [TFT_SCENE, TFT_SCENE.replace(clamp="sliding"), TFT_SCENE.replace(loading="displacement")]
PARITIES = [(1, 1), (1, -1), (-1, 1), (-1, -1)]


def _quarter_and_full(scene: Scene, parity: tuple[int, int], n: int = 300):
    pq, tq = planar_mesh(scene.L, n, symmetric=True)
    pf, tf = mirror_quarter(pq, tq)
    src, fx, fy = mirror_quarter_sources(pq)
    Q = build_quarter_problem(pq, tq, scene, parity)
    F = build_tension_field_problem(pf, tf, scene)
    return Q, F, (src, fx, fy)


@pytest.mark.parametrize("parity", PARITIES, ids=lambda p: f"zeta{p[0]:+d}{p[1]:+d}")
@pytest.mark.parametrize("scene", SCENES_BC, ids=["clamped", "sliding", "displacement"])
def test_quarter_problem_is_the_full_problem_on_the_symmetric_subspace(scene: Scene, parity) -> None:
    """q_full = R q with R the "++" sector basis: U, ∇U, K, M of the quarter are those of the full sheet
    restricted to S1 (Rᵀ∇U, RᵀKR, RᵀMR), and ‖∇_q U‖ = ‖∇U_full‖ (the convergence norm is the full one)."""
    Q, F, (src, fx, fy) = _quarter_and_full(scene, parity)
    R = sector_bases(F, src, fx, fy, parity)["++"]
    assert R.shape == (F.n_unknowns, Q.n_unknowns)
    q = 0.03 * np.random.default_rng(1).standard_normal(Q.n_unknowns)
    qf = F.unknowns(expand_quarter(Q.displacement(q), src, fx, fy, parity))
    np.testing.assert_allclose(qf, R @ q, rtol=0, atol=1e-15)
    assert abs(Q.enthalpy(q) - F.enthalpy(qf)) <= 1e-14 * abs(F.enthalpy(qf))
    g, gf = Q.gradient(q), F.gradient(qf)
    np.testing.assert_allclose(g, R.T @ gf, rtol=0, atol=1e-14 * np.abs(gf).max())
    assert abs(np.linalg.norm(g) - np.linalg.norm(gf)) <= 1e-13 * np.linalg.norm(gf)
    (K, Kp), (Kf, Kpf) = Q.hessians(q), F.hessians(qf)
    assert abs(K - R.T @ Kf @ R).max() <= 1e-13 * abs(Kf).max()
    assert abs(Kp - R.T @ Kpf @ R).max() <= 1e-13 * abs(Kpf).max()
    np.testing.assert_allclose(Q.mass, R.multiply(R).T @ F.mass, rtol=1e-13)


def test_quarter_gradient_and_hessian_match_finite_differences() -> None:
    Q, _, _ = _quarter_and_full(TFT_SCENE, (1, 1), n=120)
    rng = np.random.default_rng(2)
    q = 0.03 * rng.standard_normal(Q.n_unknowns)
    d = rng.standard_normal(Q.n_unknowns)
    e = 1e-6
    fd_g = (Q.enthalpy(q + e * d) - Q.enthalpy(q - e * d)) / (2 * e)
    assert abs(fd_g - Q.gradient(q) @ d) <= 1e-7 * np.linalg.norm(Q.gradient(q)) * np.linalg.norm(d)
    fd_K = (Q.gradient(q + e * d) - Q.gradient(q - e * d)) / (2 * e)
    K, _ = Q.hessians(q)
    np.testing.assert_allclose(K @ d, fd_K, atol=1e-7 * np.abs(K @ d).max())


def test_sector_bases_block_diagonalize_the_full_hessian_at_a_symmetric_state() -> None:
    """Four orthonormal sectors span the full unknown space; K at a mirror-symmetric state has no coupling
    between them, so λ_min(K, M) = min over sectors (checked against a dense eigen-solve)."""
    Q, F, (src, fx, fy) = _quarter_and_full(TFT_SCENE, (1, 1), n=200)
    q = 0.03 * np.random.default_rng(4).standard_normal(Q.n_unknowns)
    qf = F.unknowns(expand_quarter(Q.displacement(q), src, fx, fy))
    B = [R.toarray() for R in sector_bases(F, src, fx, fy).values()]
    Rall = np.hstack(B)
    np.testing.assert_allclose(Rall.T @ Rall, np.eye(F.n_unknowns), atol=1e-14)
    K = F.hessians(qf)[0].toarray()
    for a in range(4):
        for b in range(a + 1, 4):
            assert np.abs(B[a].T @ K @ B[b]).max() <= 1e-13 * np.abs(K).max()
    s = 1.0 / np.sqrt(F.mass)
    lam_full = np.linalg.eigvalsh(s[:, None] * K * s[None, :]).min()
    lam_sec = []
    for R in B:
        ms = 1.0 / np.sqrt((R * R).T @ F.mass)
        lam_sec.append(np.linalg.eigvalsh(ms[:, None] * (R.T @ K @ R) * ms[None, :]).min())
    assert abs(min(lam_sec) - lam_full) <= 1e-10 * abs(lam_full)


def test_inertia_check_brackets_the_lowest_eigenvalue_of_the_pencil() -> None:
    """K + κM positive definite ⇔ λ_min(K, M) > −κ: at an indefinite state (random ζ) the check says yes
    for κ 1 % above −λ_min and no for κ 1 % below it (λ_min from a dense eigen-solve), in each sector."""
    Q, F, (src, fx, fy) = _quarter_and_full(TFT_SCENE, (1, 1), n=200)
    q = 0.03 * np.random.default_rng(4).standard_normal(Q.n_unknowns)
    qf = F.unknowns(expand_quarter(Q.displacement(q), src, fx, fy))
    K = F.hessians(qf)[0]
    for R in sector_bases(F, src, fx, fy).values():
        Ks = (R.T @ K @ R).tocsr()
        ms = np.asarray(R.multiply(R).T @ F.mass).ravel()
        w = 1.0 / np.sqrt(ms)
        lam = np.linalg.eigvalsh(w[:, None] * Ks.toarray() * w[None, :]).min()
        assert lam < 0.0  # the random state is indefinite in every sector: both sides are tested
        assert _above_minus_kappa(Ks, ms, 1.01 * -lam)
        assert not _above_minus_kappa(Ks, ms, 0.99 * -lam)


def test_quarter_solve_reproduces_the_full_sheet_solve() -> None:
    """Same mesh (the full mesh is the mirror image of the quarter), both converged with rtol = 1e-12:
    energy and macro observables agree to round-off / the convergence level; the quarter solve's
    full-space check finds no unstable non-symmetric mode.  NOTE: the observables are first order in the
    state's error, ≈ residual / λ_min ≈ 2e-7 relative at rtol = 1e-10 (the full solve stopped at 9.3e-11
    on one machine, its Φ² 8.5e-8 off), so the 1e-10 comparison needs the tighter rtol (both reach 1e-14)."""
    a = solve_tension_field(TFT_SCENE, FOLDING, rtol=1e-12)
    b = solve_tension_field(TFT_SCENE, FOLDING, rtol=1e-12, symmetry="none")
    assert a.meta.converged and b.meta.converged, (a.meta.message, b.meta.message)
    assert a.meta.extra["full_space_check"]["stable"]
    assert not a.meta.extra["full_continuation"]
    assert _stable_in_full_space(a)
    assert a.meta.residual <= 1e-12 and b.meta.residual <= 1e-12
    np.testing.assert_array_equal(np.sort(a.points, axis=0), np.sort(b.points, axis=0))
    assert abs(a.energy - b.energy) <= 1e-12 * abs(b.energy)
    for key in ("phi2_direct_center", "delta_center", "slaving_center", "min_principal_stress_over_T",
                "mean_abs_compression_over_T", "grip_displacement"):
        assert abs(a.diagnostics[key] - b.diagnostics[key]) <= 1e-10 * abs(b.diagnostics[key]), key
    ga, gb = a.diagnostics["U_plane"] - a.energy, b.diagnostics["U_plane"] - b.energy
    assert abs(ga - gb) <= 1e-6 * gb  # a difference of two nearly equal energies: 1e-16 |U| / gain


def test_full_space_check_catches_a_symmetric_saddle(folded) -> None:
    """With the wrong parity (ζ odd in x and y) the symmetric minimizer is a saddle of the full energy:
    the sector check must find λ_min < −κ and the full-sheet continuation must reach the (+, +) state."""
    sol = solve_tension_field(TFT_SCENE, FOLDING, zeta_parity=(-1, -1))
    chk = sol.meta.extra["full_space_check"]
    assert not chk["stable"] and chk["lambda_min"] < -sol.meta.extra["nc_tol"]
    assert chk["per_sector_certified"]["++"]  # stable within its own subspace (inertia)
    assert sol.meta.extra["full_continuation"]
    assert sol.meta.converged, sol.meta.message
    assert _stable_in_full_space(sol)
    assert abs(sol.energy - folded.energy) <= 1e-12 * abs(folded.energy)


def test_continuation_start_reaches_the_random_start_state() -> None:
    """ci 0 from the prolonged ci −1 state and from planar + random ζ₀: same converged state, fewer steps."""
    res = Resolution("ci", 0)
    a = solve_tension_field(TFT_SCENE, res)
    b = solve_tension_field(TFT_SCENE, res, start="random")
    assert a.meta.converged and b.meta.converged, (a.meta.message, b.meta.message)
    assert a.meta.extra["start"] == "continuation" and a.meta.extra["start_from"] == "ci-1"
    assert b.meta.extra["start"] == "random"
    assert abs(a.energy - b.energy) <= 1e-12 * abs(b.energy)
    pa, pb = a.diagnostics["phi2_direct_center"], b.diagnostics["phi2_direct_center"]
    assert abs(pa - pb) <= 1e-6 * pb
    assert a.meta.iterations < b.meta.iterations


@pytest.mark.slow
def test_macro_observables_are_seed_independent() -> None:
    """Two seeds at ci level 0: the energy gain U_plane − U and Φ²(0) agree to 10 %, a bound set below the
    mesh-to-mesh drift between levels −1 and 0 (×4 in Φ²(0), benchmarks/RESULTS_tension_field_dmesh.md) so
    that seed noise could not hide inside the discretization error.  (Measured: the seeds end in the same
    mesh-scale zigzag state up to ζ → −ζ, so the agreement is far better than the bound.)"""
    res = Resolution("ci", 0)
    a = solve_tension_field(TFT_SCENE, res)
    b = solve_tension_field(TFT_SCENE.replace(seed=1), res)
    gain_a = a.diagnostics["U_plane"] - a.energy
    gain_b = b.diagnostics["U_plane"] - b.energy
    assert abs(gain_a - gain_b) <= 0.1 * max(gain_a, gain_b)
    pa, pb = a.diagnostics["phi2_direct_center"], b.diagnostics["phi2_direct_center"]
    assert abs(pa - pb) <= 0.1 * max(pa, pb)
