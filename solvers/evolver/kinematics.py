r"""Per-facet kinematics of the sheet Surface Evolver returns, evaluated in numpy.

Each flat facet of the reference mesh has the constant deformation gradient F = D_s D_m⁻¹ (3 × 2), with
D_m = [X₁−X₀, X₂−X₀] the reference and D_s = [x₁−x₀, x₂−x₀] the deformed edges.  With H = F − I₃ₓ₂
(formed from displacement differences, free of the cancellation of FᵀF − I at small strain):

    E = ½ (Fᵀ F − I) = ½ (H_∥ + H_∥ᵀ + Hᵀ H)                      (Green–Lagrange, 2 × 2)
    w = A₀ Y / (2(1 − ν²)) [ (1 − ν) tr E² + ν (tr E)² ]           (SE's linear_elastic, Eq. S1)
    S = Y / (1 − ν²) [ (1 − ν) E + ν tr(E) I ]                      (second Piola–Kirchhoff, Eq. S2)

SE's manual writes the same density as (1/(2(1+ν))) [tr C² + ν/(1−ν) (tr C)²] with C = (F Q − I)/2 (its
"Cauchy–Green strain", F there the Gram matrix of the strained facet, Q the inverse Gram matrix of the
form factors); tr C² and tr C are invariants of E, and 1/(2(1+ν)) · [tr E² + ν/(1−ν)(tr E)²] is
w/A₀ with Y = 1.  :func:`facet_energy` is used to check that the value SE prints is this sum (a test).
"""

from __future__ import annotations

import numpy as np

__all__ = ["confinement_density", "displacement_gradient", "facet_energy", "green_lagrange", "nodal_gradient",
           "pk2"]


def displacement_gradient(X: np.ndarray, triangles: np.ndarray, u: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray]:
    """H = ∂u/∂X per facet, shape (m, 3, 2), and the reference areas A₀, shape (m,).

    Parameters
    ----------
    X : (n, 2) reference positions; triangles : (m, 3) counter-clockwise; u : (n, 3) displacements.
    """
    P = X[triangles]
    Dm = np.stack([P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]], axis=-1)  # (m, 2, 2), columns = edges
    U = u[triangles]
    Du = np.stack([U[:, 1] - U[:, 0], U[:, 2] - U[:, 0]], axis=-1)  # (m, 3, 2)
    return Du @ np.linalg.inv(Dm), 0.5 * np.abs(np.linalg.det(Dm))


def green_lagrange(H: np.ndarray) -> np.ndarray:
    """E = ½(H_∥ + H_∥ᵀ + HᵀH), (m, 3, 2) → (m, 2, 2)."""
    Hp = H[:, :2, :]
    return 0.5 * (Hp + np.swapaxes(Hp, 1, 2) + np.swapaxes(H, 1, 2) @ H)


def pk2(E: np.ndarray, nu: float, Y: float = 1.0) -> np.ndarray:
    """S = Y/(1−ν²)[(1−ν)E + ν tr(E) I], (m, 2, 2)."""
    tr = E[:, 0, 0] + E[:, 1, 1]
    return Y / (1.0 - nu * nu) * ((1.0 - nu) * E + nu * tr[:, None, None] * np.eye(2))


def facet_energy(E: np.ndarray, area: np.ndarray, nu: float, Y: float = 1.0) -> np.ndarray:
    """w = A₀ Y/(2(1−ν²))[(1−ν) tr E² + ν (tr E)²] per facet, shape (m,)."""
    tr = E[:, 0, 0] + E[:, 1, 1]
    tr2 = np.einsum("mij,mji->m", E, E)
    return area * Y / (2.0 * (1.0 - nu * nu)) * ((1.0 - nu) * tr2 + nu * tr * tr)


def confinement_density(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Wasted transverse length per unit reference length of each facet (Eq. P1) and Eq. 9's ½(∂_yζ)².

    |∂_y x| − |∂_y x_∥| with ∂_y x = (∂_y u_x, 1 + ∂_y u_y, ∂_y ζ): the length of the image of a transverse
    material element minus the length of its planar projection.
    """
    a = H[:, :, 1].copy()
    a[:, 1] += 1.0
    par = np.hypot(a[:, 0], a[:, 1])
    return np.sqrt(par * par + a[:, 2] ** 2) - par, 0.5 * a[:, 2] ** 2


def nodal_gradient(X: np.ndarray, triangles: np.ndarray, u: np.ndarray, nu: float, Y: float = 1.0
                   ) -> np.ndarray:
    """∂E_s/∂x_p = Σ_τ∋p A₀ (F S) g_p (first Piola–Kirchhoff stress times the reference shape gradient),
    shape (n, 3): the energy gradient of Eq. S1, independent of SE's own force computation."""
    H, A = displacement_gradient(X, triangles, u)
    S = pk2(green_lagrange(H), nu, Y)
    F = H.copy()
    F[:, 0, 0] += 1.0
    F[:, 1, 1] += 1.0
    P = F @ S  # (m, 3, 2)
    Pm = X[triangles]
    Dinv = np.linalg.inv(np.stack([Pm[:, 1] - Pm[:, 0], Pm[:, 2] - Pm[:, 0]], axis=-1))  # rows: g_1, g_2
    g = np.concatenate([-Dinv.sum(axis=1, keepdims=True), Dinv], axis=1)  # (m, 3 vertices, 2)
    f = A[:, None, None] * np.einsum("mij,mpj->mpi", P, g)  # (m, 3 vertices, 3 components)
    out = np.zeros((X.shape[0], 3))
    for c in range(3):
        out[:, c] = np.bincount(triangles.ravel(), weights=f[:, :, c].ravel(), minlength=X.shape[0])
    return out
