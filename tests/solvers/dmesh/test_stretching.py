"""Discrete stretching energy (solvers.dmesh.stretching): derivatives, invariances, patch test, SE formula."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay
from scipy.spatial.transform import Rotation

from solvers.dmesh.mesh import rectangle_mesh, triangle_areas
from solvers.dmesh.stretching import (
    hessian_pattern,
    reference_triangles,
    second_piola_kirchhoff,
    stretching_energy,
    stretching_energy_density,
    stretching_gradient,
    stretching_hessian,
)

Y, NU = 1.0, 0.35


def irregular_mesh(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Delaunay mesh of the unit square: its corners, jittered boundary points and random interior points."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, 6)[1:-1] + rng.uniform(-0.05, 0.05, 4)
    boundary = np.concatenate(
        [[[0, 0], [1, 0], [1, 1], [0, 1]], np.c_[s, 0 * s], np.c_[s, 1 + 0 * s],
         np.c_[0 * s, s], np.c_[1 + 0 * s, s]]
    )
    pts = np.concatenate([boundary, rng.uniform(0.1, 0.9, (n, 2))])
    tri = Delaunay(pts).simplices
    flip = triangle_areas(pts, tri) < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    return pts, tri


def test_energy_matches_surface_evolver_linear_elastic_formula() -> None:
    """SE manual: density (1/8)·Y/(1+ν)·[tr(C−I)² + ν/(1−ν)(tr(C−I))²], C = FᵀF — evaluated independently."""
    pts, tri = irregular_mesh(6, 1)
    ref = reference_triangles(pts, tri)
    rng = np.random.default_rng(2)
    u = 0.2 * rng.standard_normal((pts.shape[0], 3))
    x = np.c_[pts, np.zeros(len(pts))] + u
    total = 0.0
    for t in tri:
        Dm = np.c_[pts[t[1]] - pts[t[0]], pts[t[2]] - pts[t[0]]]
        Ds = np.c_[x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]]
        F = Ds @ np.linalg.inv(Dm)
        Cm = F.T @ F - np.eye(2)
        dens = Y / (8 * (1 + NU)) * (np.trace(Cm @ Cm) + NU / (1 - NU) * np.trace(Cm) ** 2)
        total += 0.5 * abs(np.linalg.det(Dm)) * dens
    assert stretching_energy(ref, u, Y, NU) == pytest.approx(total, rel=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_gradient_matches_finite_differences(seed: int) -> None:
    pts, tri = irregular_mesh(8, seed)
    ref = reference_triangles(pts, tri)
    rng = np.random.default_rng(seed)
    u = 0.1 * rng.standard_normal((pts.shape[0], 3))
    g = stretching_gradient(ref, u, Y, NU).ravel()
    h = 1e-6
    gfd = np.empty_like(g)
    for i in range(g.size):
        e = np.zeros(g.size)
        e[i] = h
        ep = stretching_energy(ref, u.ravel() + e, Y, NU)
        em = stretching_energy(ref, u.ravel() - e, Y, NU)
        gfd[i] = (ep - em) / (2 * h)
    assert np.max(np.abs(g - gfd)) < 1e-7 * np.max(np.abs(g))


@pytest.mark.parametrize("components", [(0, 1, 2), (0, 1), (2,)])
def test_hessian_matches_finite_differences_of_gradient(components: tuple[int, ...]) -> None:
    pts, tri = irregular_mesh(8, 3)
    ref = reference_triangles(pts, tri)
    rng = np.random.default_rng(4)
    u = 0.1 * rng.standard_normal((pts.shape[0], 3))
    K = stretching_hessian(ref, u, Y, NU, components=components).toarray()
    assert np.max(np.abs(K - K.T)) < 1e-12 * np.max(np.abs(K))
    n, k = pts.shape[0], len(components)
    h = 1e-6
    Kfd = np.empty_like(K)
    for v in range(n):
        for s, c in enumerate(components):
            e = np.zeros((n, 3))
            e[v, c] = h
            dg = (stretching_gradient(ref, u + e, Y, NU) - stretching_gradient(ref, u - e, Y, NU)) / (2 * h)
            Kfd[:, k * v + s] = dg[:, list(components)].ravel()
    assert np.max(np.abs(K - Kfd)) < 1e-6 * np.max(np.abs(K))


def test_flat_out_of_plane_hessian_is_the_tension_operator() -> None:
    """At ζ = 0 the (z, z) block is Σ A₀ g_pᵀ S g_q only: it vanishes at zero stress and is ≥ 0 in tension."""
    pts, tri = rectangle_mesh(1.0, 1.0, 60)
    ref = reference_triangles(pts, tri)
    u = np.zeros((pts.shape[0], 3))
    Kzz0 = stretching_hessian(ref, u, Y, NU, components=(2,))
    assert abs(Kzz0).max() == 0.0
    u[:, 0] = 0.01 * pts[:, 0]  # uniaxial stretch: S_xx > 0, S_yy > 0 (ν-free grips): tension ⇒ PSD
    Kzz = stretching_hessian(ref, u, Y, NU, components=(2,)).toarray()
    S = second_piola_kirchhoff(ref, u, Y, NU)
    zeta = np.sin(3 * pts[:, 0])
    g = ref.grad_shape
    dz = np.einsum("mp,mpa->ma", zeta[tri], g)
    expected = np.sum(ref.area * np.einsum("ma,mab,mb->m", dz, S, dz))
    assert zeta @ Kzz @ zeta == pytest.approx(expected, rel=1e-12)
    assert np.linalg.eigvalsh(Kzz).min() > -1e-14


def test_hessian_pattern_reuse_gives_the_same_matrix() -> None:
    pts, tri = irregular_mesh(10, 5)
    ref = reference_triangles(pts, tri)
    u = 0.05 * np.random.default_rng(6).standard_normal((pts.shape[0], 3))
    pat = hessian_pattern(ref, (0, 1, 2))
    K_cached = stretching_hessian(ref, u, Y, NU, pattern=pat)
    assert abs(K_cached - stretching_hessian(ref, u, Y, NU)).max() == 0.0


@settings(max_examples=30, deadline=None)
@given(
    rot=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 1e-3),
    shift=st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3),
    seed=st.integers(0, 2**16),
)
def test_energy_is_invariant_under_rigid_motions(rot: list[float], shift: list[float], seed: int) -> None:
    """E_s(R x + c) = E_s(x) for any 3D rotation R and translation c; the gradient rotates with R."""
    pts, tri = irregular_mesh(6, seed % 7)
    ref = reference_triangles(pts, tri)
    rng = np.random.default_rng(seed)
    X = np.c_[pts, np.zeros(len(pts))]
    u = 0.1 * rng.standard_normal(X.shape)
    R = Rotation.from_quat(rot).as_matrix()
    u_moved = (X + u) @ R.T + np.asarray(shift) - X
    e0 = stretching_energy(ref, u, Y, NU)
    e1 = stretching_energy(ref, u_moved, Y, NU)
    assert e1 == pytest.approx(e0, rel=1e-9, abs=1e-12)
    g0 = stretching_gradient(ref, u, Y, NU)
    g1 = stretching_gradient(ref, u_moved, Y, NU)
    assert np.max(np.abs(g1 - g0 @ R.T)) <= 1e-8 * max(np.max(np.abs(g0)), 1e-12)


@settings(max_examples=30, deadline=None)
@given(
    grad_u=st.lists(st.floats(-0.3, 0.3), min_size=6, max_size=6),
    seed=st.integers(0, 2**16),
)
def test_patch_uniform_deformation_gives_uniform_stress_and_no_interior_force(
    grad_u: list[float], seed: int
) -> None:
    """Patch test: u = H X (any 3×2 H) on an irregular mesh ⇒ S uniform, = S(E(H)), and interior forces 0."""
    pts, tri = irregular_mesh(12, seed % 11)
    ref = reference_triangles(pts, tri)
    H = np.asarray(grad_u).reshape(3, 2)
    u = pts @ H.T
    S = second_piola_kirchhoff(ref, u, Y, NU)
    F = np.eye(3, 2) + H
    E = 0.5 * (F.T @ F - np.eye(2))
    S_exact = Y / (1 - NU**2) * ((1 - NU) * E + NU * np.trace(E) * np.eye(2))
    assert np.max(np.abs(S - S_exact)) <= 1e-12 * max(1.0, np.abs(S_exact).max())
    w = stretching_energy_density(ref, u, Y, NU)
    assert np.allclose(w / ref.area, w[0] / ref.area[0], rtol=1e-10, atol=1e-15)
    g = stretching_gradient(ref, u, Y, NU)
    interior = np.all((pts > 1e-9) & (pts < 1 - 1e-9), axis=1)
    assert interior.sum() >= 10
    assert np.max(np.abs(g[interior])) <= 1e-12 * max(np.abs(g).max(), 1e-12)
