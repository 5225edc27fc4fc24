r"""Positive-semidefinite modification of the stretching Hessian for the zero-bending (TFT) minimization.

Model
-----
The element Hessian of the Green–Lagrange stretching energy (:mod:`solvers.dmesh.stretching`, Eq. S1) is
the sum of a material part and a geometric part (Bonet & Wood, *Nonlinear continuum mechanics*, §9.4):

    K_{pi,qj} = A₀ [ (B_{pi})ᵀ D B_{qj}  +  (g_pᵀ S g_q) δ_ij ].                                    (H1)

The material part is positive semidefinite; the geometric part is indefinite wherever the second
Piola–Kirchhoff stress S has a negative principal value — exactly where a sheet without bending rigidity
wants to fold.  Splitting S = S₊ + S₋ into its positive and negative spectral parts (S₋ = Σ_{s_k<0} s_k
n_k n_kᵀ per triangle), the *tension-field Hessian*

    K⁺ = K − Σ_τ A₀ (g_pᵀ S₋ g_q) δ_ij  =  Σ_τ A₀ [ Bᵀ D B + (g_pᵀ S₊ g_q) δ_ij ]                    (H2)

is positive semidefinite (a sum of PSD element matrices) and coincides with K where the stress is
compression-free.  It is the modified Hessian of the negative-curvature Newton method in
:mod:`solvers.dmesh.nc_newton` (a "stress-clamped" analogue of the per-element eigenvalue
projection of Teran, Sifakis, Irving & Fedkiw, SCA 2005, at the cost of one 2 × 2 eigen-decomposition per
triangle).

:func:`tension_field_hessian` builds (K, K⁺) from the stable API of :mod:`solvers.dmesh.stretching`
(the reference); :func:`element_hessians` + :class:`ReducedAssembler` compute the same element matrices
and scatter them straight into the reduced (constrained, rigid-grip) system — ≈ 4× faster at 32k
triangles than assembling the full matrices and forming Pᵀ K P; the tests check that both agree to
round-off.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from solvers.dmesh.stretching import (
    _stress_from_strain,
    HessianPattern,
    ReferenceTriangles,
    displacement_gradient,
    plane_stress_matrix,
    second_piola_kirchhoff,
    stretching_hessian,
)

__all__ = [
    "negative_stress_part",
    "compressive_geometric_hessian",
    "tension_field_hessian",
    "element_hessians",
    "ReducedAssembler",
]


def negative_stress_part(S: np.ndarray) -> np.ndarray:
    """S₋ = Σ_{s_k < 0} s_k n_k n_kᵀ for symmetric 2 × 2 tensors, shape (m, 2, 2) → (m, 2, 2).

    Closed-form eigen-decomposition: s_± = mean ± √(((S_xx − S_yy)/2)² + S_xy²).
    """
    a, b, c = S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]
    mean = 0.5 * (a + b)
    rad = np.sqrt((0.5 * (a - b)) ** 2 + c * c)
    s_lo, s_hi = mean - rad, mean + rad
    # Eigenvector of s_lo: (c, s_lo − a) or (s_lo − b, c), whichever is better conditioned.
    v1 = np.stack([c, s_lo - a], axis=-1)
    v2 = np.stack([s_lo - b, c], axis=-1)
    use2 = np.linalg.norm(v2, axis=-1) > np.linalg.norm(v1, axis=-1)
    v = np.where(use2[:, None], v2, v1)
    nv = np.linalg.norm(v, axis=-1)
    iso = nv < 1e-300  # isotropic (or zero) stress: any direction
    v = np.where(iso[:, None], np.array([1.0, 0.0]), v / np.where(iso, 1.0, nv)[:, None])
    w = v[:, [1, 0]] * np.array([-1.0, 1.0])  # orthogonal unit vector (eigenvector of s_hi)
    out = np.minimum(s_lo, 0.0)[:, None, None] * (v[:, :, None] * v[:, None, :])
    out += np.minimum(s_hi, 0.0)[:, None, None] * (w[:, :, None] * w[:, None, :])
    return out


def compressive_geometric_hessian(
    ref: ReferenceTriangles, u: np.ndarray, Y: float, nu: float, pattern: HessianPattern
) -> sp.csr_matrix:
    """Σ_τ A₀ (g_pᵀ S₋ g_q) δ_ij — the compressive (negative semidefinite) geometric part of (H1).

    ``pattern`` must be the 3-component pattern (components (0, 1, 2)) of :func:`hessian_pattern`.
    """
    if pattern.components != (0, 1, 2):
        raise ValueError("compressive_geometric_hessian needs the (0, 1, 2) pattern")
    S = second_piola_kirchhoff(ref, u, Y, nu)
    Sm = negative_stress_part(S)
    g = ref.grad_shape
    geo = np.matmul(np.matmul(g, Sm), g.transpose(0, 2, 1)) * ref.area[:, None, None]  # (m, 3, 3)
    m = ref.n_triangles
    Ke = np.zeros((m, 3, 3, 3, 3))
    for i in range(3):
        Ke[:, :, i, :, i] = geo
    nb = pattern.block_indices.size
    data = np.bincount(pattern.scatter, weights=Ke.ravel(), minlength=nb * 9).reshape(nb, 3, 3)
    return sp.bsr_matrix((data, pattern.block_indices, pattern.block_indptr), shape=pattern.shape).tocsr()


def tension_field_hessian(
    ref: ReferenceTriangles, u: np.ndarray, Y: float, nu: float, pattern: HessianPattern
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """(K, K⁺): the exact stretching Hessian (H1) and its PSD tension-field modification (H2).

    Both on the same sparsity pattern (3 components per vertex), so their difference and any positive
    combination keep one symbolic factorization.
    """
    K = stretching_hessian(ref, u, Y, nu, pattern=pattern)
    C = compressive_geometric_hessian(ref, u, Y, nu, pattern)
    return K, (K - C).tocsr()


def element_hessians(ref: ReferenceTriangles, u: np.ndarray, Y: float, nu: float, tension_field: bool = True
                     ) -> tuple[np.ndarray, np.ndarray | None]:
    """Element matrices of (H1) and (H2), shape (m, 9, 9) each, local dof = 3·(local vertex) + component.

    Same formula as :func:`solvers.dmesh.stretching.stretching_hessian` (checked against it in the tests),
    evaluated per element so that both matrices can be scattered straight into a reduced system.
    ``tension_field=False`` skips (H2) (returned as None).
    """
    H = displacement_gradient(ref, u)
    H2 = H[:, :2, :]
    E = 0.5 * (H2 + np.swapaxes(H2, 1, 2) + np.matmul(H.transpose(0, 2, 1), H))
    S = _stress_from_strain(E, Y, nu)  # S = Y/(1−ν²)[(1−ν)E + ν tr(E) I] (Eq. S2)
    F = H.copy()
    F[:, 0, 0] += 1.0
    F[:, 1, 1] += 1.0
    g = ref.grad_shape
    m = ref.n_triangles
    B = np.empty((m, 3, 3, 3))  # (m, voigt, vertex p, component i)
    B[:, 0] = g[:, :, 0, None] * F[:, None, :, 0]
    B[:, 1] = g[:, :, 1, None] * F[:, None, :, 1]
    B[:, 2] = g[:, :, 0, None] * F[:, None, :, 1] + g[:, :, 1, None] * F[:, None, :, 0]
    B = B.reshape(m, 3, 9)
    D = plane_stress_matrix(Y, nu)
    Kmat = np.matmul(B.transpose(0, 2, 1), np.matmul(D, B)).reshape(m, 3, 3, 3, 3)
    geo = np.matmul(np.matmul(g, S), g.transpose(0, 2, 1))
    a = ref.area[:, None, None]
    if not tension_field:
        for i in range(3):
            Kmat[:, :, i, :, i] += geo
        return Kmat.reshape(m, 9, 9) * a, None
    geo_m = np.matmul(np.matmul(g, negative_stress_part(S)), g.transpose(0, 2, 1))
    K = Kmat.copy()
    Kp = Kmat
    for i in range(3):
        K[:, :, i, :, i] += geo
        Kp[:, :, i, :, i] += geo - geo_m
    return K.reshape(m, 9, 9) * a, Kp.reshape(m, 9, 9) * a




class ReducedAssembler:
    """Scatter element matrices (m, 9, 9) straight into the reduced CSR matrix Pᵀ K P.

    ``P`` maps unknowns to full dofs (3·vertex + component) with entries ±1 and at most one nonzero per
    full dof (identity on free dofs, ±1 on the rigid-grip column); the reduced pattern is built once.
    """

    def __init__(self, triangles: np.ndarray, P: sp.csr_matrix) -> None:
        Pc = sp.csr_matrix(P)
        n_full, n_q = Pc.shape
        counts = np.diff(Pc.indptr)
        if np.any(counts > 1):
            raise ValueError("each full dof may map to at most one unknown")
        red = np.full(n_full, -1, dtype=np.int64)
        sign = np.zeros(n_full)
        has = counts == 1
        red[has] = Pc.indices[Pc.indptr[:-1][has]]
        sign[has] = Pc.data[Pc.indptr[:-1][has]]
        dofs = (3 * triangles[:, :, None] + np.arange(3)[None, None, :]).reshape(-1, 9)  # (m, 9)
        ra = red[dofs][:, :, None]
        rb = red[dofs][:, None, :]
        valid = ((ra >= 0) & (rb >= 0)).ravel()
        key = (np.broadcast_to(ra, (dofs.shape[0], 9, 9)) * n_q + rb).ravel()[valid]
        uniq, inv = np.unique(key, return_inverse=True)
        rows = uniq // n_q
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n_q))]).astype(np.int64)
        self.indices = (uniq % n_q).astype(np.int64)
        self.valid = valid
        self.target = inv.astype(np.int64)
        self.weight = (sign[dofs][:, :, None] * sign[dofs][:, None, :]).ravel()[valid]
        self.shape = (n_q, n_q)

    def assemble(self, Ke: np.ndarray) -> sp.csr_matrix:
        w = Ke.reshape(-1)[self.valid] * self.weight
        data = np.bincount(self.target, weights=w, minlength=self.indices.size)
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape)
