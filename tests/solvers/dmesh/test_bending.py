"""Discrete bending energy (solvers.dmesh.bending): continuum limits with observed orders, FD checks.

Continuum reference (Eq. B1 of the module): E_b = (B/2)∫[ν (tr b)² + (1−ν) b:b] dA₀ with
b_ij = n·∂_i∂_j r.  For a cylinder (isometric) this is B κ²/2 per unit area, for any Poisson ratio; for a
Monge graph r = (X, Y, f), b_ij = f_ij/√(1 + |∇f|²), integrated here by Gauss–Legendre quadrature.
Orders: the 6-point patch fit is exact for quadratics, so b is first-order accurate pointwise with the
odd error terms cancelling between neighbouring triangles of a regular mesh, and the free-edge
least-squares strip has width O(h): second order is expected; we require an observed order ≥ 1.5.
"""

from __future__ import annotations

import numpy as np
import pytest

from solvers.dmesh.bending import (
    bending_energy,
    bending_energy_density,
    bending_gradient,
    bending_hessian,
    bending_stencil,
    curvature,
)
from solvers.dmesh.mesh import rectangle_mesh

LX, LY = 2.0, 1.0
ORIGIN = (-1.0, -0.5)
MESHES = (500, 2000, 8000)  # triangle budgets, refinement ratio 2 in h
MIN_ORDER = 1.5


def _mesh(n: int) -> tuple[np.ndarray, np.ndarray]:
    return rectangle_mesh(LX, LY, n, origin=ORIGIN)


def _h(points: np.ndarray, triangles: np.ndarray) -> float:
    e = points[triangles[:, 1]] - points[triangles[:, 0]]
    return float(np.mean(np.hypot(e[:, 0], e[:, 1])))


def cylinder_displacement(points: np.ndarray, kappa: float, phi: float) -> np.ndarray:
    """Isometric bending into a cylinder of curvature κ, bending direction at angle φ to x."""
    d = np.array([np.cos(phi), np.sin(phi)])
    t = np.array([-np.sin(phi), np.cos(phi)])
    s = points @ d
    w = points @ t
    r = np.zeros((points.shape[0], 3))
    r[:, :2] = (np.sin(kappa * s) / kappa)[:, None] * d + w[:, None] * t
    r[:, 2] = (1.0 - np.cos(kappa * s)) / kappa
    r[:, :2] -= points
    return r


def monge_energy(fxx, fxy, fyy, fx, fy, B: float, nu: float, clamps: tuple[float, float] = (-1.0, 1.0),
                 n_gauss: int = 60) -> float:
    """(B/2)∫[ν tr² b + (1−ν) b:b] over [clamps] × [−½, ½] for b = ∇∇f/√(1+|∇f|²) (tensor Gauss rule)."""
    g, w = np.polynomial.legendre.leggauss(n_gauss)
    x = 0.5 * (clamps[1] - clamps[0]) * g + 0.5 * (clamps[1] + clamps[0])
    y = 0.5 * g
    X, Y = np.meshgrid(x, y, indexing="ij")
    W = np.outer(w, w) * 0.25 * (clamps[1] - clamps[0])
    c = 1.0 / np.sqrt(1.0 + fx(X, Y) ** 2 + fy(X, Y) ** 2)
    bxx, bxy, byy = c * fxx(X, Y), c * fxy(X, Y), c * fyy(X, Y)
    dens = nu * (bxx + byy) ** 2 + (1.0 - nu) * (bxx**2 + 2 * bxy**2 + byy**2)
    return float(0.5 * B * np.sum(W * dens))


def observed_order(h: list[float], err: list[float]) -> float:
    return float(np.polyfit(np.log(h), np.log(np.abs(err)), 1)[0])


# Monge test shapes: name → (f, fx, fy, fxx, fxy, fyy); all have O(0.1) slopes.
R_SPHERE = 3.0
SHAPES = {
    "sphere_cap": (
        lambda X, Y: R_SPHERE - np.sqrt(R_SPHERE**2 - X**2 - Y**2),
        lambda X, Y: X / np.sqrt(R_SPHERE**2 - X**2 - Y**2),
        lambda X, Y: Y / np.sqrt(R_SPHERE**2 - X**2 - Y**2),
        lambda X, Y: (R_SPHERE**2 - Y**2) / (R_SPHERE**2 - X**2 - Y**2) ** 1.5,
        lambda X, Y: X * Y / (R_SPHERE**2 - X**2 - Y**2) ** 1.5,
        lambda X, Y: (R_SPHERE**2 - X**2) / (R_SPHERE**2 - X**2 - Y**2) ** 1.5,
    ),
    # harmonic saddle: tr b ≈ 0, the energy is carried by the Gaussian (Poisson) term
    "saddle": (
        lambda X, Y: 0.2 * np.sin(1.3 * X) * np.sinh(1.3 * Y),
        lambda X, Y: 0.26 * np.cos(1.3 * X) * np.sinh(1.3 * Y),
        lambda X, Y: 0.26 * np.sin(1.3 * X) * np.cosh(1.3 * Y),
        lambda X, Y: -0.338 * np.sin(1.3 * X) * np.sinh(1.3 * Y),
        lambda X, Y: 0.338 * np.cos(1.3 * X) * np.cosh(1.3 * Y),
        lambda X, Y: 0.338 * np.sin(1.3 * X) * np.sinh(1.3 * Y),
    ),
}

#: A field satisfying the clamp conditions ζ = ∂ₓζ = 0 at x = ±1 (for the mirror-ghost test).
CLAMPED = (
    lambda X, Y: 0.1 * (1 + np.cos(np.pi * X)) * (1 + 0.5 * Y + Y**2),
    lambda X, Y: -0.1 * np.pi * np.sin(np.pi * X) * (1 + 0.5 * Y + Y**2),
    lambda X, Y: 0.1 * (1 + np.cos(np.pi * X)) * (0.5 + 2 * Y),
    lambda X, Y: -0.1 * np.pi**2 * np.cos(np.pi * X) * (1 + 0.5 * Y + Y**2),
    lambda X, Y: -0.1 * np.pi * np.sin(np.pi * X) * (0.5 + 2 * Y),
    lambda X, Y: 0.1 * (1 + np.cos(np.pi * X)) * 2.0 + 0 * Y,
)


@pytest.mark.parametrize("phi_deg", [0.0, 15.0, 30.0, 45.0, 60.0, 90.0])
def test_cylinder_energy_converges_in_every_orientation(phi_deg: float) -> None:
    """A cylinder of curvature κ stores Bκ²/2 per unit area: any axis direction, observed order ≥ 1.5."""
    B, nu, kappa = 1.7, 0.4, 1.2
    exact = 0.5 * B * kappa**2 * LX * LY
    h, err = [], []
    for n in MESHES:
        P, T = _mesh(n)
        st = bending_stencil(P, T)
        E = bending_energy(st, cylinder_displacement(P, kappa, np.radians(phi_deg)), B, nu)
        h.append(_h(P, T))
        err.append(E / exact - 1.0)
    p = observed_order(h, err)
    assert p >= MIN_ORDER, f"observed cylinder order {p:.2f} (errors {err})"
    assert abs(err[-1]) < 1e-3, f"relative error {err[-1]:.2e} at the finest mesh"


def test_cylinder_curvature_is_pointwise_uniaxial() -> None:
    """Interior triangles of a bent cylinder: b ≈ κ d⊗d (d the bending direction), to O(h)."""
    P, T = _mesh(8000)
    st = bending_stencil(P, T)
    phi, kappa = np.radians(30.0), 1.0
    b = curvature(st, cylinder_displacement(P, kappa, phi))
    d = np.array([np.cos(phi), np.sin(phi)])
    expect = kappa * np.array([d[0] * d[0], d[0] * d[1], d[1] * d[1]])
    inner = st.kind == 0
    assert np.max(np.abs(b[inner] - expect)) < 0.05 * kappa


@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("nu", [0.0, 0.4])
def test_monge_shapes_converge_to_continuum(shape: str, nu: float) -> None:
    """Sphere cap (K > 0) and harmonic saddle (K < 0, ν-sensitive) with free edges all round."""
    f, fx, fy, fxx, fxy, fyy = SHAPES[shape]
    B = 1.0
    exact = monge_energy(fxx, fxy, fyy, fx, fy, B, nu)
    h, err = [], []
    for n in MESHES:
        P, T = _mesh(n)
        st = bending_stencil(P, T)
        u = np.zeros((P.shape[0], 3))
        u[:, 2] = f(P[:, 0], P[:, 1])
        h.append(_h(P, T))
        err.append(bending_energy(st, u, B, nu) / exact - 1.0)
    p = observed_order(h, err)
    assert p >= MIN_ORDER, f"{shape}, ν={nu}: observed order {p:.2f} (errors {err})"
    assert abs(err[-1]) < 5e-3, f"{shape}, ν={nu}: relative error {err[-1]:.2e}"


def test_poisson_term_distinguishes_the_saddle() -> None:
    """The harmonic saddle's energy changes with ν as the continuum's −2(1−ν) det b term says."""
    f, fx, fy, fxx, fxy, fyy = SHAPES["saddle"]
    P, T = _mesh(8000)
    st = bending_stencil(P, T)
    u = np.zeros((P.shape[0], 3))
    u[:, 2] = f(P[:, 0], P[:, 1])
    d_disc = bending_energy(st, u, 1.0, 0.4) - bending_energy(st, u, 1.0, 0.0)
    d_cont = monge_energy(fxx, fxy, fyy, fx, fy, 1.0, 0.4) - monge_energy(fxx, fxy, fyy, fx, fy, 1.0, 0.0)
    assert abs(d_cont) > 0.05 * monge_energy(fxx, fxy, fyy, fx, fy, 1.0, 0.0)  # the term is not negligible
    assert abs(d_disc / d_cont - 1.0) < 1e-2


def test_clamped_edges_with_mirror_ghosts_converge() -> None:
    """ζ with ζ = ∂ₓζ = 0 at x = ±1: the mirror ghosts keep the order ≥ 1.5 with clamps on."""
    f, fx, fy, fxx, fxy, fyy = CLAMPED
    B, nu = 1.0, 0.4
    exact = monge_energy(fxx, fxy, fyy, fx, fy, B, nu)
    h, err = [], []
    for n in MESHES:
        P, T = _mesh(n)
        st = bending_stencil(P, T, clamps=(-1.0, 1.0))
        assert np.any(st.kind == 1)
        u = np.zeros((P.shape[0], 3))
        u[:, 2] = f(P[:, 0], P[:, 1])
        h.append(_h(P, T))
        err.append(bending_energy(st, u, B, nu) / exact - 1.0)
    p = observed_order(h, err)
    assert p >= MIN_ORDER, f"clamped: observed order {p:.2f} (errors {err})"


def test_clamp_penalizes_a_slope_at_the_clamp() -> None:
    """A field with ∂ₓζ ≠ 0 at the clamp (ζ = 1 − x² near x = ±1) costs O(1/h) more and more energy."""
    E = []
    for n in MESHES:
        P, T = _mesh(n)
        st = bending_stencil(P, T, clamps=(-1.0, 1.0))
        u = np.zeros((P.shape[0], 3))
        u[:, 2] = 0.05 * (1.0 - P[:, 0] ** 2)
        E.append(bending_energy(st, u, 1.0, 0.4))
    assert E[2] > 1.6 * E[1] > 2.5 * E[0]


def test_affine_and_rigid_motions_cost_nothing() -> None:
    """Any affine map of the flat sheet has b = 0 exactly (the fit reproduces linear fields); with clamps,
    in-plane affine maps and ζ = a + c·y (compatible with the even mirror) still cost nothing."""
    P, T = _mesh(500)
    rng = np.random.default_rng(3)
    M = rng.standard_normal((3, 2)) * 0.3
    u = P @ M.T + rng.standard_normal(3)
    assert bending_energy(bending_stencil(P, T), u, 1.0, 0.3) < 1e-20
    u[:, 2] = 0.2 + 0.3 * P[:, 1]
    assert bending_energy(bending_stencil(P, T, clamps=(-1.0, 1.0)), u, 1.0, 0.3) < 1e-20
    u[:, 2] = 0.3 * P[:, 0]  # a slope at the clamps is a kink of the mirrored sheet
    assert bending_energy(bending_stencil(P, T, clamps=(-1.0, 1.0)), u, 1.0, 0.3) > 1e-3


def test_energy_is_invariant_under_rotations_of_the_deformed_sheet() -> None:
    """E_b(Q r + c) = E_b(r) for a free sheet (no clamps)."""
    P, T = _mesh(500)
    st = bending_stencil(P, T)
    u = cylinder_displacement(P, 0.8, 0.3)
    u[:, 2] += 0.05 * np.sin(2 * P[:, 1])
    r = u.copy()
    r[:, :2] += P
    a, b = 0.7, -0.4
    Q = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]) @ np.array(
        [[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    r2 = r @ Q.T + np.array([0.3, -1.0, 2.0])
    u2 = r2.copy()
    u2[:, :2] -= P
    e1 = bending_energy_density(st, u, 1.0, 0.35)
    e2 = bending_energy_density(st, u2, 1.0, 0.35)
    np.testing.assert_allclose(e2, e1, rtol=1e-9, atol=1e-14)


@pytest.fixture(scope="module")
def small_clamped() -> tuple:
    P, T = rectangle_mesh(2.0, 1.0, 120, origin=(-1.0, -0.5))
    st = bending_stencil(P, T, clamps=(-1.0, 1.0))
    rng = np.random.default_rng(0)
    u = 0.05 * rng.standard_normal((P.shape[0], 3))
    return st, u


def test_gradient_matches_finite_differences(small_clamped: tuple) -> None:
    st, u = small_clamped
    B, nu, h = 1.3, 0.35, 1e-6
    g = bending_gradient(st, u, B, nu)
    gf = np.zeros_like(u)
    for i in range(u.shape[0]):
        for a in range(3):
            up, um = u.copy(), u.copy()
            up[i, a] += h
            um[i, a] -= h
            gf[i, a] = (bending_energy(st, up, B, nu) - bending_energy(st, um, B, nu)) / (2 * h)
    assert np.max(np.abs(g - gf)) < 1e-7 * np.max(np.abs(g))


def test_hessian_matches_finite_differences_of_gradient(small_clamped: tuple) -> None:
    st, u = small_clamped
    B, nu, h = 1.3, 0.35, 1e-6
    H = bending_hessian(st, u, B, nu).toarray()
    Hf = np.zeros_like(H)
    for i in range(u.shape[0]):
        for a in range(3):
            up, um = u.copy(), u.copy()
            up[i, a] += h
            um[i, a] -= h
            dg = bending_gradient(st, up, B, nu) - bending_gradient(st, um, B, nu)
            Hf[:, 3 * i + a] = (dg / (2 * h)).ravel()
    assert np.max(np.abs(H - Hf)) < 1e-6 * np.max(np.abs(H))
    Hz = bending_hessian(st, u, B, nu, components=(2,)).toarray()
    np.testing.assert_allclose(Hz, H[2::3, 2::3], atol=1e-10 * np.max(np.abs(H)))


def test_flat_hessian_is_positive_definite_once_clamped() -> None:
    """A₁ (ζζ block at the flat state) is SPD on the unclamped dofs: the clamps remove the rigid modes."""
    P, T = rectangle_mesh(2.0, 1.0, 400, origin=(-1.0, -0.5))
    st = bending_stencil(P, T, clamps=(-1.0, 1.0))
    A = bending_hessian(st, np.zeros((P.shape[0], 3)), 1.0, 0.4, components=(2,)).toarray()
    free = np.abs(np.abs(P[:, 0]) - 1.0) > 1e-9
    w = np.linalg.eigvalsh(A[np.ix_(free, free)])
    assert w[0] > 1e-8 * w[-1]
    st_free = bending_stencil(P, T)  # no clamps at all: ζ = a + b·x + c·y cost nothing
    w_all = np.linalg.eigvalsh(bending_hessian(st_free, np.zeros((P.shape[0], 3)), 1.0, 0.4, (2,)).toarray())
    assert np.sum(np.abs(w_all) < 1e-9 * w_all[-1]) == 3
