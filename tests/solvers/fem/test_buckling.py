"""Tests of the fem ``buckling`` state: plate forms, element choice, eigen certificate, ribbon modes.

Known answers: the simply supported plate under uniaxial / biaxial compression (closed form, Timoshenko
& Gere, Theory of Elastic Stability, §9.2: N_cr = π² D (m/a + a/(m b))²/b² for uniaxial, and
N_cr = π² D (1/a² + 1/b²) for equal biaxial compression of a square-ish plate, m = n = 1), and a
tension-dominated plate (s_xx = 1, s_yy = −β, clamped at x = ±ℓ/2, free at y = ±½: the ribbon's
situation) whose reference comes from an independent conforming Legendre–Ritz discretization
(``ritz_threshold``).  Conforming discretizations bound the largest μ from below (it is the maximum of
a Rayleigh quotient over the discrete subspace), which the tests use.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from numpy.polynomial import Polynomial
from numpy.polynomial import legendre as leg

from solvers.api import Resolution, Scene
from solvers.fem import buckling as bk
from solvers.fem.eigen import certify, inertia, smallest_positive_reciprocal
from solvers.fem.plate import TensorPlate, bending_form, geometric_form, graded_nodes

NU = 0.4
#: Tension-dominated verification plate: aspect ℓ, transverse compression β (s_yy = −β, s_xx = 1).
ELL, BETA = 2.0, 0.05


# ------------------------------------------------------------------------------------------------
# helpers (physics in plain functions)
# ------------------------------------------------------------------------------------------------


def uniform_prestress(sxx: float, syy: float, sxy: float = 0.0):
    def s(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        one = np.ones_like(x)
        return np.array([sxx * one, syy * one, sxy * one])

    return s


def ritz_threshold(ell: float, nu: float, sxx: float, syy: float, n: int, form: str = "full") -> np.ndarray:
    """Largest μ of −G v = μ A v for uniform prestress on [−ℓ/2, ℓ/2] × [−½, ½] by a Legendre–Ritz method.

    Basis (1 − ξ²)² P_i(ξ) ⊗ P_j(η), i, j < n (clamped at ξ = ±1, free at η = ±1); x = ℓξ/2, y = η/2.
    The forms are tensor products of 1D Gauss-integrated matrices (exact for these polynomials).
    """
    nq = n + 12
    r, w = leg.leggauss(nq)

    def table(clamp: bool, scale: float) -> np.ndarray:
        out = np.zeros((3, n, nq))
        bubble = Polynomial([1.0, 0.0, -2.0, 0.0, 1.0])
        for i in range(n):
            c = np.zeros(i + 1)
            c[i] = 1.0
            p = leg.Legendre(c).convert(kind=Polynomial)
            p = p * bubble if clamp else p
            for d in range(3):
                out[d, i] = p.deriv(d)(r) * scale**d if d else p(r)
        return out

    X, Y = table(True, 2.0 / ell), table(False, 2.0)
    Mx = {(a, b): (X[a] * w) @ X[b].T for a in range(3) for b in range(3)}
    My = {(a, b): (Y[a] * w) @ Y[b].T for a in range(3) for b in range(3)}
    n_ = 1.0 if form == "laplacian" else nu
    A = (
        np.kron(Mx[2, 2], My[0, 0])
        + np.kron(Mx[0, 0], My[2, 2])
        + n_ * (np.kron(Mx[0, 2], My[2, 0]) + np.kron(Mx[2, 0], My[0, 2]))
        + 2 * (1 - n_) * np.kron(Mx[1, 1], My[1, 1])
    )
    G = sxx * np.kron(Mx[1, 1], My[0, 0]) + syy * np.kron(Mx[0, 0], My[1, 1])
    mu = la.eigh(-0.5 * (G + G.T), 0.5 * (A + A.T), eigvals_only=True)
    return mu[::-1]


def bfs_plate(
    ell: float, n: int, *, clamp: bool = True, grading: float = 1.0
) -> tuple[TensorPlate, sp.csr_matrix, sp.csr_matrix]:
    """BFS plate on [−ℓ/2, ℓ/2] × [−½, ½], 2n × n cells (ℓ = 2) with clamped (or pinned) x-ends."""
    nx = max(2, int(round(n * ell / 2)) * 2)
    p = TensorPlate(graded_nodes(-ell / 2, ell / 2, nx, grading=grading), np.linspace(-0.5, 0.5, n + 1))
    Qx = p.space_x.subspace(clamp_ends=clamp, pin_ends=not clamp)
    Qy = p.space_y.subspace()
    return p, Qx, Qy


def bfs_tension_mu(n: int, form: str = "full", k: int = 2) -> np.ndarray:
    p, Qx, Qy = bfs_plate(ELL, n)
    A = p.bending_matrix(NU, Qx, Qy, form)
    G = p.geometric_matrix(uniform_prestress(1.0, -BETA), Qx, Qy)
    return smallest_positive_reciprocal(A, G, k).mu


def skfem_tension_mu(element: str, n: int, k: int = 2) -> tuple[np.ndarray, int]:
    """Same tension-dominated plate with a scikit-fem triangle element (structured 2n × n mesh)."""
    from skfem import Basis, ElementTriArgyris, ElementTriMorley, MeshTri

    E, intorder = {"morley": (ElementTriMorley(), 2), "argyris": (ElementTriArgyris(), 8)}[element]
    m = MeshTri.init_tensor(np.linspace(-ELL / 2, ELL / 2, 2 * n + 1), np.linspace(-0.5, 0.5, n + 1))
    b = Basis(m, E, intorder=intorder)
    shape = b.global_coordinates().value[0].shape
    A = bending_form(NU).assemble(b)
    G = geometric_form().assemble(b, sxx=np.ones(shape), syy=-BETA * np.ones(shape), sxy=np.zeros(shape))
    facets = m.facets_satisfying(lambda x: np.abs(np.abs(x[0]) - ELL / 2) < 1e-12)
    # ζ = ∂ₓζ = 0 along x = const fixes every Argyris dof there except ∂ₓₓζ.
    D = b.get_dofs(facets, skip=["u_xx"]) if element == "argyris" else b.get_dofs(facets)
    Id = b.complement_dofs(D)
    return smallest_positive_reciprocal(A[Id][:, Id], G[Id][:, Id], k).mu, len(Id)


@pytest.fixture(scope="module")
def ritz_reference() -> float:
    """Best (largest: conforming lower bounds) Legendre–Ritz μ₁, and its change from n = 24 to 32."""
    mu24 = ritz_threshold(ELL, NU, 1.0, -BETA, 24)[0]
    mu32 = ritz_threshold(ELL, NU, 1.0, -BETA, 32)[0]
    assert mu32 >= mu24 * (1 - 1e-12), "Ritz spaces are nested: μ must not decrease"
    assert (mu32 - mu24) / mu32 < 1e-4, "Ritz reference not converged to 1e-4"
    return float(mu32)


# ------------------------------------------------------------------------------------------------
# plate forms
# ------------------------------------------------------------------------------------------------


def test_parity_subspaces_split_the_space() -> None:
    """The four mirror-parity classes of the clamped tensor space have dimensions adding up to the
    clamped space, and are A-orthogonal (the reflection commutes with A)."""
    p = TensorPlate(graded_nodes(-2, 2, 12, grading=1.5), graded_nodes(-0.5, 0.5, 6, grading=1.3))
    full = p.space_x.subspace(clamp_ends=True).shape[1] * p.space_y.subspace().shape[1]
    Q = {
        (px, py): sp.kron(p.space_x.subspace(clamp_ends=True, parity=px), p.space_y.subspace(parity=py))
        for px in (1, -1)
        for py in (1, -1)
    }
    assert sum(q.shape[1] for q in Q.values()) == full
    A = p.bending_matrix(NU, sp.identity(p.space_x.n_dofs), sp.identity(p.space_y.n_dofs))
    cross = (Q[1, 1].T @ A @ Q[-1, 1]).toarray()
    assert np.abs(cross).max() < 1e-10 * abs(A).max()


def test_bfs_matrices_equal_scikit_fem_bfs() -> None:
    """The Kronecker-product BFS assembly equals scikit-fem's ElementQuadBFS on a graded tensor mesh,
    for the bending form and for G with a polynomial (exactly integrated) prestress."""
    from skfem import Basis, ElementQuadBFS, MeshQuad

    xs, ys = graded_nodes(-1.0, 1.0, 6, grading=1.7), graded_nodes(-0.5, 0.5, 4, grading=1.4)
    plate = TensorPlate(xs, ys)
    Ix, Iy = sp.identity(plate.space_x.n_dofs), sp.identity(plate.space_y.n_dofs)

    def s(x, y):
        return np.array([1.0 + x * y**2, -0.3 + x**2, 0.2 * x * y])

    A = plate.bending_matrix(NU, Ix, Iy).toarray()
    G = plate.geometric_matrix(s, Ix, Iy).toarray()
    m = MeshQuad.init_tensor(xs, ys)
    b = Basis(m, ElementQuadBFS(), intorder=12)
    X = b.global_coordinates().value
    S = s(X[0], X[1])
    As = bending_form(NU).assemble(b).toarray()
    Gs = geometric_form().assemble(b, sxx=S[0], syy=S[1], sxy=S[2]).toarray()
    # map skfem nodal dofs (u, u_x, u_y, u_xy) to Kronecker dofs (value/slope in x) ⊗ (value/slope in y)
    ix = np.searchsorted(xs, m.p[0] - 1e-12)
    iy = np.searchsorted(ys, m.p[1] - 1e-12)
    ny = plate.space_y.n_dofs
    perm = np.empty(b.N, dtype=int)
    for name_idx, (a, c) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
        perm[(2 * ix + a) * ny + (2 * iy + c)] = b.nodal_dofs[name_idx]
    np.testing.assert_allclose(As[np.ix_(perm, perm)], A, atol=1e-9 * np.abs(A).max())
    np.testing.assert_allclose(Gs[np.ix_(perm, perm)], G, atol=1e-10 * np.abs(G).max())


SS_CASES = {
    # (a, b, s_xx, s_yy, closed-form μ₁ = D/N_cr with unit N): Timoshenko & Gere §9.2
    "uniaxial-square": (1.0, 1.0, -1.0, 0.0, 1.0 / (4.0 * math.pi**2)),
    "uniaxial-a/b=2": (2.0, 1.0, -1.0, 0.0, 1.0 / (4.0 * math.pi**2)),  # m = 2: k = 4 again
    "biaxial-square": (1.0, 1.0, -1.0, -1.0, 1.0 / (2.0 * math.pi**2)),
}


@pytest.mark.parametrize("case", list(SS_CASES), ids=list(SS_CASES))
def test_simply_supported_plate_buckling(case: str) -> None:
    """BFS reproduces the closed-form critical load of the simply supported plate, with the h⁴
    eigenvalue rate of a smooth mode for a conforming bicubic element (observed order ≥ 3.5)."""
    a, b_, sxx, syy, exact = SS_CASES[case]
    errs = []
    for n in (4, 8):
        p = TensorPlate(np.linspace(-a / 2, a / 2, int(n * a) + 1), np.linspace(-b_ / 2, b_ / 2, n + 1))
        Qx, Qy = p.space_x.subspace(pin_ends=True), p.space_y.subspace(pin_ends=True)
        res = smallest_positive_reciprocal(
            p.bending_matrix(NU, Qx, Qy), p.geometric_matrix(uniform_prestress(sxx, syy), Qx, Qy), 1
        )
        assert res.certificate["certified"], res.certificate["message"]
        assert res.mu[0] <= exact * (1 + 1e-12), "conforming μ must bound the exact one from below"
        errs.append(abs(res.mu[0] - exact) / exact)
    order = math.log2(errs[0] / errs[1])
    assert errs[1] < 1e-4, f"relative error {errs[1]:.2e} at h = 1/8"
    assert order > 3.5, f"observed eigenvalue rate {order:.2f} < 3.5"


def test_tension_dominated_bfs_converges_to_ritz(ritz_reference: float) -> None:
    """Strong tension s_xx = 1, weak compression s_yy = −0.05, clamped/free: BFS converges from below
    to the Legendre–Ritz reference; error < 0.2 % at 16 cells across, observed order ≥ 2."""
    mus = [bfs_tension_mu(n)[0] for n in (4, 8, 16)]
    errs = [(ritz_reference - m) / ritz_reference for m in mus]
    assert all(e > -1e-6 for e in errs), f"BFS above the Ritz lower bound: {errs}"
    assert errs[2] < 2e-3, f"BFS error {errs[2]:.2e} at n = 16"
    order = math.log2(errs[1] / errs[2])
    assert order > 2.0, f"observed order {order:.2f}"


def test_tension_dominated_argyris_agrees(ritz_reference: float) -> None:
    """scikit-fem's (conforming) Argyris element on triangles agrees with the reference to 0.1 %."""
    mu, _ = skfem_tension_mu("argyris", 8)
    assert abs(mu[0] - ritz_reference) / ritz_reference < 1e-3


def test_morley_mishandles_the_tension_term(ritz_reference: float) -> None:
    """Morley's nonconforming gradient under-counts the tension energy s_xx |∂ₓζ|²: it overestimates
    ε_c, and at equal dofs its error exceeds BFS's by more than 10× (why BFS was chosen)."""
    mu_m, n_m = skfem_tension_mu("morley", 16)
    mu_b = bfs_tension_mu(16)[0]
    err_m = (mu_m[0] - ritz_reference) / ritz_reference
    err_b = abs(mu_b - ritz_reference) / ritz_reference
    assert n_m <= 2200  # BFS at n = 16 has 2108 dofs: comparable
    assert err_m > 0.0, "Morley should overshoot ε_c here"
    assert err_m > 10 * err_b, f"Morley {err_m:.2e} vs BFS {err_b:.2e}"


def test_laplacian_form_is_not_coercive_with_free_edges() -> None:
    """∫(Δζ)² alone is not H²-coercive on the clamped/free plate: its smallest Rayleigh quotient against
    the Hessian energy ∫|∇∇ζ|² drops under refinement (edge-localized, nearly harmonic ζ), whereas
    the full form satisfies a ≥ (1 − ν) ∫|∇∇ζ|².  Hence the pure-Laplacian ε_c differs from the full one."""
    lows_lap, lows_full = [], []
    for n in (4, 8, 16):
        p, Qx, Qy = bfs_plate(ELL, n)
        H = p.bending_matrix(0.0, Qx, Qy)  # ν = 0: ∫ |∇∇ζ|², SPD on the clamped space
        for form, out in (("laplacian", lows_lap), ("full", lows_full)):
            A = p.bending_matrix(NU, Qx, Qy, form)
            out.append(float(sla.eigsh(A, k=1, M=H, sigma=0.0, which="LM", return_eigenvectors=False)[0]))
    assert min(lows_full) >= (1 - NU) * (1 - 1e-8)
    assert lows_lap[2] < 0.25 * lows_lap[0], f"Laplacian-form coercivity constants {lows_lap}"
    mu_full, mu_lap = bfs_tension_mu(16, "full")[0], bfs_tension_mu(16, "laplacian")[0]
    assert abs(mu_lap - mu_full) / mu_full > 0.05


# ------------------------------------------------------------------------------------------------
# eigen solve and certificate
# ------------------------------------------------------------------------------------------------


def _tension_pencil(n: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    p, Qx, Qy = bfs_plate(ELL, n)
    return p.bending_matrix(NU, Qx, Qy), p.geometric_matrix(uniform_prestress(1.0, -BETA), Qx, Qy)


def test_inertia_sparse_matches_dense() -> None:
    A, G = _tension_pencil(8)
    for sigma in (1e2, 1e3, 3e3):
        M = A + sigma * G
        assert inertia(M, dense=False) == inertia(M, dense=True)


def test_sparse_eigen_solve_matches_dense_and_is_certified() -> None:
    A, G = _tension_pencil(8)  # 540 dofs: compare the sparse path against dense LAPACK
    dense = la.eigh(-G.toarray(), A.toarray(), eigvals_only=True)[::-1][:4]
    import solvers.fem.eigen as eig

    old = eig.DENSE_LIMIT
    eig.DENSE_LIMIT = 10
    try:
        res = smallest_positive_reciprocal(A, G, 4)
    finally:
        eig.DENSE_LIMIT = old
    np.testing.assert_allclose(res.mu, dense, rtol=1e-9)
    c = res.certificate
    assert c["certified"] and c["inertia_below"] == 0 and c["inertia_above"] == c["expected_above"] == 4
    assert max(c["residuals"]) < 1e-8


def test_certificate_detects_a_missed_eigenvalue() -> None:
    A, G = _tension_pencil(8)
    mu, V = la.eigh(-G.toarray(), A.toarray())
    mu, V = mu[::-1], V[:, ::-1]
    good = certify(A, G, mu[:4], V[:, :4], 3)
    assert good["certified"]
    bad = certify(A, G, mu[1:5], V[:, 1:5], 3)  # the largest μ left out
    assert not bad["certified"] and bad["inertia_below"] == 1


def test_eigenvalue_scales_with_prestress_and_bending_modulus() -> None:
    """μ(c·s) = c·μ(s) (G linear in the prestress) and μ(b·A) = μ(A)/b: T̃_c = B/(ε_c W²) ∝ B."""
    A, G = _tension_pencil(6)
    mu = smallest_positive_reciprocal(A, G, 2).mu
    np.testing.assert_allclose(smallest_positive_reciprocal(A, 3.0 * G, 2).mu, 3.0 * mu, rtol=1e-10)
    np.testing.assert_allclose(smallest_positive_reciprocal(7.0 * A, G, 2).mu, mu / 7.0, rtol=1e-10)


# ------------------------------------------------------------------------------------------------
# ribbon threshold (analytic prestress with the ribbon's symmetries, and the full pipeline)
# ------------------------------------------------------------------------------------------------


def clamp_zone_prestress(L: float):
    """Analytic stand-in with the planar state's symmetries: s_xx ≈ 1, s_yy < 0 in bands near the
    clamps, s_xy odd in x and y."""

    def s(x, y):
        d = L / 2 - np.abs(x)
        syy = -0.05 * np.exp(-((d - 0.6) ** 2) / 0.1) + 0.02 * np.exp(-d / 0.1)
        return np.array([1.0 + 0.1 * np.exp(-d) * np.cos(np.pi * y), syy, 0.05 * np.sign(x) * y * np.exp(-d)])

    return s


def test_symmetry_classes_reproduce_full_domain() -> None:
    L = 3.0
    x, y = graded_nodes(-L / 2, L / 2, 24, grading=1.3), np.linspace(-0.5, 0.5, 11)
    sym = bk.threshold(L, NU, clamp_zone_prestress(L), x, y, n_modes=6, symmetry=True)
    full = bk.threshold(L, NU, clamp_zone_prestress(L), x, y, n_modes=6, symmetry=False)
    assert sym.certificate["certified"] and full.certificate["certified"]
    np.testing.assert_allclose(sym.mu, full.mu, rtol=1e-9)


def test_modes_have_their_class_parity_and_unit_max() -> None:
    L = 3.0
    x, y = graded_nodes(-L / 2, L / 2, 24, grading=1.3), np.linspace(-0.5, 0.5, 11)
    th = bk.threshold(L, NU, clamp_zone_prestress(L), x, y, n_modes=4)
    rng = np.random.default_rng(0)
    px_, py_ = rng.uniform(-L / 2, L / 2, 200), rng.uniform(-0.5, 0.5, 200)
    for k in range(4):
        sx, sy = th.classes[th.modes[k][0]]
        z = th.evaluate(k, px_, py_)
        np.testing.assert_allclose(th.evaluate(k, -px_, py_), sx * z, atol=1e-10)
        np.testing.assert_allclose(th.evaluate(k, px_, -py_), sy * z, atol=1e-10)
        grid = th.grid(k, np.linspace(-L / 2, L / 2, 301), np.linspace(-0.5, 0.5, 101))
        # max |ζ| = 1 is attained between grid points: the grid sees at most 1, and nearly 1
        assert np.abs(grid).max() <= 1.0 + 1e-9 and grid.max() > 0.98
        # clamped edges: ζ = ∂ₓζ = 0
        c, v = th.modes[k]
        Qx, Qy = th.bases[c]
        yy = np.linspace(-0.5, 0.5, 7)
        for dx in (0, 1):
            assert np.abs(th.plate.evaluate(v, Qx, Qy, np.full(7, L / 2), yy, dx=dx)).max() < 1e-12


@pytest.fixture(scope="module")
def ribbon_solution():
    scene = Scene(state="buckling", L=8.0, nu=0.4, T=0.01, n_modes=4)
    return bk.solve(scene, Resolution("ci", -2))


def test_solve_returns_certified_spectrum(ribbon_solution) -> None:
    sol = ribbon_solution
    sp_ = sol.spectrum
    assert sol.meta.converged, sol.meta.message
    assert sp_.certificate["certified"]
    assert len(sp_.values) == 4 and np.all(np.diff(sp_.values) <= 0) and sp_.values[0] > 0
    assert len(sp_.kinds) == 4 and set(sp_.kinds) <= {"bulk", "corner"}
    assert sol.diagnostics["eps_c"] == sp_.values[0]
    z = sp_.sample_mode(0, np.array([sol.diagnostics["x_peak"]]), np.array([sol.diagnostics["y_peak"]]))
    assert abs(abs(z[0]) - 1.0) < 0.05
    assert sp_.certificate["prestress_asymmetry"] < 1e-6  # the planar solver's state is mirror-symmetric


def test_threshold_independent_of_load() -> None:
    """ε_c is a property of the geometry: the planar state is linear in T, so s_ij = σ_ij/T and ε_c do
    not depend on T̃ (Part II, Eq. 4: the threshold is a vertical line in the (ε, T̃) plane)."""
    a = bk.solve(Scene(state="buckling", T=0.01, n_modes=1), Resolution("ci", -3))
    b = bk.solve(Scene(state="buckling", T=0.002, n_modes=1), Resolution("ci", -3))
    assert a.meta.converged and b.meta.converged
    np.testing.assert_allclose(b.spectrum.values, a.spectrum.values, rtol=1e-8)


def test_sliding_clamp_is_stable() -> None:
    """Without the clamps' lateral constraint the planar state is uniaxial (s_yy = 0): g ≥ 0, no
    positive μ — no buckling at any bendability (Part I: the transverse compression is the clamps')."""
    sol = bk.solve(Scene(state="buckling", clamp="sliding", n_modes=2), Resolution("ci", -3))
    assert sol.spectrum.values.size == 0
    assert sol.meta.converged and sol.spectrum.certificate["stable"]


def test_ribbon_mode_avoids_free_edges_so_forms_agree(ribbon_solution) -> None:
    """The ribbon's threshold mode lives in the mid-width compressed zone (σ_yy = 0 on the free edges):
    its amplitude on the free edges is small, so the Gaussian-curvature term — a boundary term on the
    free edges once ζ = ∂ₓζ = 0 on the clamps — barely contributes and ∫(Δζ)² gives the same ε_c."""
    sol = ribbon_solution
    assert sol.diagnostics["edge_amplitude"] < 1e-2
    assert sol.spectrum.kinds[0] == "bulk"
    scene = sol.scene
    pre, _ = bk.planar_prestress(scene, sol.resolution)
    x, y = bk.plate_nodes(scene.L, sol.resolution)
    full = bk.threshold(scene.L, scene.nu, pre, x, y, n_modes=1, form="full").mu[0]
    lap = bk.threshold(scene.L, scene.nu, pre, x, y, n_modes=1, form="laplacian").mu[0]
    assert abs(lap - full) / full < 1e-4


def test_wavelength_estimates_agree(ribbon_solution) -> None:
    """Zero-crossing and spectral wavelength estimates of ζ(x_peak, y) agree within 15 %."""
    s = ribbon_solution.diagnostics
    assert abs(s["wavelength_zero_crossings"] - s["wavelength_spectral"]) < 0.15 * s["wavelength_spectral"]


def test_ribbon_symmetry_reduction_reproduces_full_domain(ribbon_solution) -> None:
    """With the planar solver's prestress, the four parity classes give the full-domain spectrum."""
    sol = ribbon_solution
    scene = sol.scene
    pre, _ = bk.planar_prestress(scene, sol.resolution)
    x, y = bk.plate_nodes(scene.L, sol.resolution)
    full = bk.threshold(scene.L, scene.nu, pre, x, y, n_modes=4, symmetry=False, symmetrize_prestress=False)
    assert full.certificate["certified"], full.certificate["message"]
    np.testing.assert_allclose(full.mu, sol.spectrum.values, rtol=1e-8)


@pytest.mark.slow
def test_ribbon_plate_refinement_converges_from_below() -> None:
    """Graded plate refinement at fixed prestress: ε_c increases monotonically (conforming lower bounds)
    and, from level −1 on, with an observed order above 2 (bicubic BFS: 4 for a smooth mode)."""
    scene = Scene(state="buckling", n_modes=1)
    pre, _ = bk.planar_prestress(scene, Resolution("ci", 0))
    mus = []
    for lev in (-1, 0, 1):
        x, y = bk.plate_nodes(scene.L, Resolution("ci", lev))
        th = bk.threshold(scene.L, scene.nu, pre, x, y, n_modes=1)
        assert th.certificate["certified"]
        mus.append(th.mu[0])
    d1, d2 = mus[1] - mus[0], mus[2] - mus[1]
    assert d1 > 0 and d2 > 0, f"not monotone: {mus}"
    assert math.log2(d1 / d2) > 2.0, f"observed order {math.log2(d1 / d2):.2f}"
