"""Buckling state of the dmesh solver (solvers.dmesh.buckling): closed-form plate buckling, the eigen
certificate, and the ribbon's threshold.

Closed forms (plate of length a along x, width b = 1, uniform compression s_xx = −1, so μ₁ = 1/N_cr with
N_cr in units of B):
* clamped short edges, free long edges, ν = 0 (wide Euler column): N_cr = 4π²/a² — with ν = 0 the
  cylindrical mode satisfies the free-edge condition M_yy = 0 exactly (Timoshenko & Gere, *Theory of
  elastic stability*, §2.1, clamped–clamped column);
* for ν > 0 the free edges relax anticlastically: 4π²(1−ν²)/a² ≤ N_cr ≤ 4π²/a² (the cylindrical mode
  is a trial field; ν(tr b)² + (1−ν) b:b ≥ (1−ν²) b_xx² bounds the energy below);
* simply supported on all four edges: N_cr = min_m (π²/b²)(m b/a + a/(m b))²  (Timoshenko & Gere §9.2).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import solvers.dmesh.buckling as bk
import solvers.dmesh.eigen as eigen
from solvers import get_solver
from solvers.api import Resolution, Scene
from solvers.dmesh.bending import bending_hessian, bending_stencil
from solvers.dmesh.mesh import rectangle_mesh
from solvers.dmesh.stretching import reference_triangles, stretching_hessian

A_LEN = 2.0
MESHES = (1000, 4000, 16000)


def _plate(n: int) -> tuple[np.ndarray, np.ndarray]:
    return rectangle_mesh(A_LEN, 1.0, n, origin=(-0.5 * A_LEN, -0.5))


def _h(P: np.ndarray, T: np.ndarray) -> float:
    e = P[T[:, 1]] - P[T[:, 0]]
    return float(np.mean(np.hypot(e[:, 0], e[:, 1])))


def _top(ops: bk.BucklingOperators, k: int = 2, guess: float | None = None) -> bk.EigenResult:
    r = bk.top_eigenpairs(ops.G, ops.A, k, shift_guess=guess)
    assert r.certified, r.message
    return r


def _order(h: list[float], err: list[float]) -> float:
    return float(np.polyfit(np.log(h), np.log(np.abs(err)), 1)[0])


def test_inertia_matches_dense_eigenvalues() -> None:
    rng = np.random.default_rng(1)
    M = sp.random(400, 400, density=0.02, random_state=2)
    M = (M + M.T + sp.diags(rng.standard_normal(400))).tocsc()
    npos, nneg, nzero, ok = bk.inertia(M)
    w = np.linalg.eigvalsh(M.toarray())
    assert ok
    assert (npos, nneg, nzero) == (int(np.sum(w > 0)), int(np.sum(w < 0)), 0)


def test_wide_clamped_column_matches_euler() -> None:
    """ν = 0, clamped short edges, free long edges: μ₁ → a²/(4π²).

    NOTE: the combination clamp + free edge converges at first order only (observed ≈ 1.1–1.3 on these
    meshes, also on exactly equilateral meshes and independently of the plate width), while clamps
    alone (with ζ = 0 on the long edges) and free edges alone (:func:`test_simply_supported_column_with_
    free_edges`) converge at second order; the energy of the interpolated exact mode converges at second
    order too, so the discrete minimizer finds an O(h)-softer direction.  Unresolved; we assert first
    order, which is what we can defend, and the 0.2 % accuracy reached at 16000 triangles.
    """
    exact = A_LEN**2 / (4.0 * np.pi**2)
    h, err, guess = [], [], None
    for n in MESHES:
        P, T = _plate(n)
        ops = bk.uniform_prestress_operators(P, T, (-1.0, 0.0, 0.0), 0.0, clamps=(-1.0, 1.0))
        r = _top(ops, guess=guess)
        guess = r.values[0]
        h.append(_h(P, T))
        err.append(r.values[0] / exact - 1.0)
    p = _order(h, err)
    assert p >= 0.9, f"observed order {p:.2f}, errors {err}"
    assert abs(err[-1]) < 2e-3, f"finest relative error {err[-1]:.2e}"


def test_simply_supported_column_with_free_edges() -> None:
    """ν = 0, ζ = 0 on the short edges (no slope condition), free long edges: μ₁ → a²/π², order ≥ 1.5."""
    exact = A_LEN**2 / np.pi**2
    h, err, guess = [], [], None
    for n in MESHES:
        P, T = _plate(n)
        ends = np.abs(np.abs(P[:, 0]) - 1.0) < 1e-9
        ops = bk.uniform_prestress_operators(P, T, (-1.0, 0.0, 0.0), 0.0, dirichlet=ends)
        r = _top(ops, guess=guess)
        guess = r.values[0]
        h.append(_h(P, T))
        err.append(r.values[0] / exact - 1.0)
    p = _order(h, err)
    assert p >= 1.5, f"observed order {p:.2f}, errors {err}"
    assert abs(err[-1]) < 1e-4


def test_free_edges_relax_the_column_with_poisson() -> None:
    """ν = 0.4: a²/(4π²) ≤ μ₁ ≤ a²/(4π²(1−ν²)), strictly inside (the free edges bend anticlastically)."""
    nu = 0.4
    P, T = _plate(4000)
    ops = bk.uniform_prestress_operators(P, T, (-1.0, 0.0, 0.0), nu, clamps=(-1.0, 1.0))
    ratio = _top(ops, guess=0.1).values[0] / (A_LEN**2 / (4.0 * np.pi**2))
    assert 1.02 < ratio < 1.0 / (1.0 - nu * nu) - 0.02, f"μ₁/(a²/4π²) = {ratio:.4f}"


def test_simply_supported_plate_matches_closed_form() -> None:
    """SS on all edges (ζ = 0, natural moment condition), ν = 0.3: observed order ≥ 1.5."""
    exact = 1.0 / min(np.pi**2 * (m / A_LEN + A_LEN / m) ** 2 for m in range(1, 8))
    h, err, guess = [], [], None
    for n in MESHES:
        P, T = _plate(n)
        edge = (np.abs(np.abs(P[:, 0]) - 1.0) < 1e-9) | (np.abs(np.abs(P[:, 1]) - 0.5) < 1e-9)
        ops = bk.uniform_prestress_operators(P, T, (-1.0, 0.0, 0.0), 0.3, dirichlet=edge)
        r = _top(ops, guess=guess)
        guess = r.values[0]
        h.append(_h(P, T))
        err.append(r.values[0] / exact - 1.0)
    p = _order(h, err)
    assert p >= 1.5, f"observed order {p:.2f}, errors {err}"
    assert abs(err[-1]) < 2e-3


def test_dense_and_shift_invert_paths_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    P, T = _plate(1000)
    ops = bk.uniform_prestress_operators(P, T, (-1.0, -0.3, 0.1), 0.4, clamps=(-1.0, 1.0))
    dense = _top(ops, k=4)
    monkeypatch.setattr(eigen, "DENSE_MAX", 10)
    for guess in (None, 0.7 * dense.values[0]):  # decade scan, and a guess that is too low
        sparse = _top(ops, k=4, guess=guess)
        assert sparse.certificate["method"].startswith("shift-invert")
        np.testing.assert_allclose(sparse.values, dense.values, rtol=1e-9)


def test_certificate_rejects_a_missed_eigenvalue() -> None:
    """Handing the certifier the spectrum without its top pair must fail the inertia check."""
    P, T = _plate(1000)
    ops = bk.uniform_prestress_operators(P, T, (-1.0, 0.0, 0.0), 0.4, clamps=(-1.0, 1.0))
    full = bk.top_eigenpairs(ops.G, ops.A, 5)
    ok, cert, msg = eigen.certify_top(ops.G, ops.A, full.values[1:], full.vectors[:, 1:], 3, None, None)
    assert not ok and "inertia" in msg


def test_geometric_stiffness_is_the_stretching_zz_block() -> None:
    """At a uniformly strained planar state, G₁ from the stretching Hessian equals A₀ s_ij ∂_iφ ∂_jφ."""
    P, T = _plate(1000)
    Ex = np.array([[0.01, 0.002], [0.002, -0.004]])
    u = np.zeros((P.shape[0], 3))
    u[:, :2] = P @ Ex.T
    nu, Tload = 0.35, 0.01
    ops = bk.buckling_operators(P, T, u, nu, Tload, clamps=(-1.0, 1.0))
    s = ops.stress.mean(axis=0)
    np.testing.assert_allclose(ops.stress, np.tile(s, (T.shape[0], 1)), rtol=1e-10, atol=1e-12)
    ref = bk.uniform_prestress_operators(P, T, tuple(s), nu, clamps=(-1.0, 1.0))
    np.testing.assert_allclose(ops.G.toarray(), ref.G.toarray(), rtol=1e-9, atol=1e-9 * abs(ref.G).max())


@pytest.fixture(scope="module")
def ribbon() -> tuple:
    scene = Scene(state="buckling", L=8.0, nu=0.4, T=0.01, n_modes=4)
    n = Resolution("ci", 0).n_triangles(scene.L)
    ops, eig, info = bk.buckling_spectrum(scene, n)
    return scene, n, ops, eig, info


def test_ribbon_threshold_is_certified_and_localized_at_the_clamps(ribbon: tuple) -> None:
    scene, _, ops, eig, info = ribbon
    assert info["planar_converged"] and eig.certified, eig.message
    assert eig.values[0] > 0
    z = np.zeros(ops.points.shape[0])
    z[ops.free] = eig.vectors[:, 0]
    x = ops.points[:, 0]
    zmax = np.max(np.abs(z))
    # the compressed zones of the planar state are near the clamps (Part I): the mode peaks within one
    # width of a clamp and is small in the middle of the sheet
    assert 0.5 * scene.L - np.max(np.abs(x[np.abs(z) == zmax])) < 1.5
    assert np.max(np.abs(z[np.abs(x) < 0.5])) < 0.2 * zmax
    tri_c = ops.points[ops.triangles].mean(axis=1)
    i = int(np.argmax(np.abs(z)))
    near = np.hypot(*(tri_c - ops.points[i]).T) < 0.1
    assert np.min(ops.stress[near, 1]) < 0, "the mode's peak is not in a transversely compressed zone"
    # a wave packet of many short wrinkles: its y-even and y-odd phases are nearly degenerate
    assert (eig.values[0] - eig.values[1]) / eig.values[0] < 1e-2


def test_threshold_is_where_the_total_hessian_loses_definiteness(ribbon: tuple) -> None:
    """Assemble ∂²U/∂ζ² = stretching ζζ block (load T) + bending Hessian with B = εT directly and count
    its negative eigenvalues: 0 just above ε_c, ≥ 1 just below (B enters linearly, B_c = ε_c T)."""
    scene, n, ops, eig, _ = ribbon
    pts, tri, u, _ = bk.planar_prestress_state(scene, n)
    ref = reference_triangles(pts, tri)
    st = bending_stencil(pts, tri, (-0.5 * scene.L, 0.5 * scene.L))
    Ks = stretching_hessian(ref, u, 1.0, scene.nu, components=(2,))
    Kb1 = bending_hessian(st, u, 1.0, scene.nu, components=(2,))
    f = ops.free
    for factor, expect_unstable in ((1.0 + 1e-4, False), (1.0 - 1e-4, True)):
        B = factor * eig.values[0] * scene.T
        K = (Ks + B * Kb1).tocsr()[f][:, f]
        npos, nneg, nzero, ok = bk.inertia(K)
        assert ok and nzero == 0
        assert (nneg > 0) == expect_unstable, f"ε = {factor}·ε_c: {nneg} negative directions"


def test_linear_limit_threshold_is_load_independent() -> None:
    """Prestress solved at T̃ = 1, 2, 4 × 10⁻⁶: s = S/T departs from its linear limit at O(T̃) (the
    Green–Lagrange energy), so ε_c(T̃) is linear in T̃ there and its limit is well defined: the critical
    tension T_c = B/(ε_c W²) is then ∝ B (∝ t² at fixed Y)."""
    scene = Scene(state="buckling", L=8.0, nu=0.4, T=0.01, n_modes=2)
    n = Resolution("ci", -1).n_triangles(scene.L)
    v = [bk.buckling_spectrum(scene, n, prestress_T=Tp)[1].values[0] for Tp in (1e-6, 2e-6, 4e-6)]
    assert v[0] > 0
    assert abs(v[1] / v[0] - 1.0) < 1e-4  # an O(T̃) coefficient below 100
    assert (v[2] - v[0]) / (v[1] - v[0]) == pytest.approx(3.0, rel=0.05)  # linear in T̃


def test_solver_interface_fills_the_spectrum() -> None:
    scene = Scene(state="buckling", L=8.0, nu=0.4, T=0.01, n_modes=3)
    sol = get_solver("dmesh").solve(scene, Resolution("ci", -1))
    assert sol.meta.converged, sol.meta.message
    sp_ = sol.spectrum
    assert sp_ is not None and sp_.values.shape == (3,)
    assert np.all(np.diff(sp_.values) <= 0)
    assert len(sp_.kinds) == 3 and set(sp_.kinds) <= {"bulk", "corner"}
    assert sp_.certificate["count_above_cut"] == sp_.certificate["expected_above_cut"]
    z = sp_.sample_mode(0, sol.points[:, 0], sol.points[:, 1])
    assert np.isclose(np.max(np.abs(z)), 1.0) and np.max(z) == pytest.approx(1.0)
    zc = sp_.sample_mode(0, np.array([-4.0, 4.0]), np.array([0.0, 0.0]))
    np.testing.assert_allclose(zc, 0.0, atol=1e-14)  # ζ = 0 on the clamps
    assert sol.diagnostics["eps_c"] == sp_.values[0]



@pytest.mark.parametrize("resolution", [Resolution("ci", -1), Resolution.budget(3000)], ids=lambda r: r.key())
def test_buckling_solution_carries_the_planar_prestress(resolution: Resolution) -> None:
    """The buckling Solution's planar fields are those of the planar solve at the same resolution (so the
    harness needs no separate planar solve): σ_yy(x, 0) on the midline, the displacement, U and the
    realized tension agree exactly (to 1e-12 relative)."""
    scene = Scene(state="buckling", L=8.0, nu=0.4, T=0.01, n_modes=2)
    sol = get_solver("dmesh").solve(scene, resolution)
    planar = get_solver("dmesh").solve(scene.replace(state="planar", eps=0.0), resolution)
    assert sol.sample_stress is not None and sol.sample_displacement is not None and planar.meta.converged
    x = np.linspace(-0.5 * scene.L, 0.5 * scene.L, 801)
    y = np.zeros_like(x)
    syy, syy_planar = sol.sample_stress(x, y)[1], planar.sample_stress(x, y)[1]
    assert np.max(np.abs(syy - syy_planar)) <= 1e-12 * np.max(np.abs(syy_planar))
    assert np.min(syy) < 0 < np.max(syy)  # the compressed zones near the clamps, tension in between
    xx, yy = np.meshgrid(np.linspace(-4.0, 4.0, 41), np.linspace(-0.5, 0.5, 11))
    np.testing.assert_allclose(sol.sample_displacement(xx.ravel(), yy.ravel()),
                               planar.sample_displacement(xx.ravel(), yy.ravel()), rtol=1e-12, atol=1e-15)
    assert sol.energy == pytest.approx(planar.energy, rel=1e-12)
    assert sol.realized_tension == pytest.approx(planar.realized_tension, rel=1e-12)


@pytest.mark.slow
def test_ribbon_threshold_converges_to_one_percent() -> None:
    """L̃ = 8, ν = 0.4: ε_c on ci levels 1 and 2 differ by < 1% (target discretization error); both
    certified; once resolved, the top pair is the y-even/y-odd phase pair of the wrinkle packet,
    degenerate to 1e-6."""
    scene = Scene(state="buckling", L=8.0, nu=0.4, T=0.01, n_modes=2)
    vals, guess = [], None
    for lev in (1, 2):
        n = Resolution("ci", lev).n_triangles(scene.L)
        ops, eig, _ = bk.buckling_spectrum(scene, n, shift_guess=guess)
        assert eig.certified, eig.message
        vals.append(eig.values[0])
        guess = eig.values[0]
        assert (eig.values[0] - eig.values[1]) / eig.values[0] < 1e-6
        par = []
        for k in range(2):
            z = np.zeros(ops.points.shape[0])
            z[ops.free] = eig.vectors[:, k]
            par.append(bk.mode_observables(ops.points, ops.triangles, z, scene.L)["parity_y"])
        assert sorted(np.round(par)) == [-1.0, 1.0]
    assert abs(vals[1] / vals[0] - 1.0) < 1e-2
