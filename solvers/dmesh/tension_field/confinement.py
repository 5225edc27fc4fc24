r"""Φ²(x), the transverse arclength wasted by folds, measured directly from the deformed facets (Eq. 9).

    Φ²(x) = (1/W) ∫ [ |∂_y 𝐱| − |∂_y 𝐱_∥| ] dy,     𝐱 = 𝐗 + 𝐮,  𝐱_∥ = its planar projection,   (P1)

the length of a transverse material line minus the length of its planar projection, exact for the
piecewise-flat surface (see :mod:`solvers.dmesh.tension_field` for why (P1) and not Eq. 9's ½(∂_yζ)²,
which is reported too).  x-averages are over slabs |x − x₀| ≤ b/2 of width b = :data:`SLAB`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from solvers.dmesh.stretching import ReferenceTriangles, displacement_gradient

__all__ = ["SLAB", "SlabAverage", "confinement_density", "slab_profile", "center_average",
           "midline_measurements"]

#: Slab width (units of W) of the x-averages of Φ²(x) and Δ̃(x).
SLAB = 0.1


def confinement_density(ref: ReferenceTriangles, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-triangle wasted transverse length per unit reference length, Eq. (P1) and Eq. 9's integrand.

    Returns
    -------
    w_arc : ndarray, shape (m,)
        |∂_y 𝐱| − |∂_y 𝐱_∥| with ∂_y 𝐱 = (∂_y u_x, 1 + ∂_y u_y, ∂_y ζ) the deformed image of ŷ.
    w_eq9 : ndarray, shape (m,)
        ½ (∂_y ζ)².
    """
    H = displacement_gradient(ref, u)  # (m, 3, 2)
    a = H[:, :, 1].copy()
    a[:, 1] += 1.0
    par = np.hypot(a[:, 0], a[:, 1])
    return np.sqrt(par * par + a[:, 2] ** 2) - par, 0.5 * a[:, 2] ** 2


def slab_profile(ref: ReferenceTriangles, w: np.ndarray, L: float, slab: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(x_c, (1/W)∫ w dy) averaged over slabs of width ``slab`` (area-weighted triangle centroids)."""
    xc = ref.points[ref.triangles, 0].mean(axis=1)
    nb = max(1, int(round(L / slab)))
    edges = np.linspace(-0.5 * L, 0.5 * L, nb + 1)
    k = np.clip(np.searchsorted(edges, xc, side="right") - 1, 0, nb - 1)
    num = np.bincount(k, weights=ref.area * w, minlength=nb)
    return 0.5 * (edges[1:] + edges[:-1]), num / np.diff(edges)  # W = 1


def center_average(ref: ReferenceTriangles, w: np.ndarray, slab: float, x0: float = 0.0) -> float:
    """Area average of ``w`` over the triangles whose centroid lies within ``slab``/2 of x = x0."""
    return SlabAverage.of(ref, w, slab).at(x0)


def midline_measurements(ref: ReferenceTriangles, u: np.ndarray, L: float, nu: float, T: float
                         ) -> tuple[dict[str, float], tuple[np.ndarray, np.ndarray], "SlabAverage"]:
    """Φ² and Δ̃ of a state u (n, 3) on the full sheet.

    Returns
    -------
    diagnostics : dict
        ``phi2_direct_center`` (Eq. P1) and ``phi2_eq9_center`` (½(∂_yζ)²) slab-averaged at x = 0;
        ``delta_center`` Δ̃(0) = u_y(0, −½) − u_y(0, ½) averaged over the slab's free-edge vertices;
        ``slaving_center`` Δ̃(0) − νT̃ (Eq. 11: equals Φ²(0) for a slaved state).
    profile : (x, Φ²(x))
        Eq. (P1) in slabs of width :data:`SLAB`.
    confinement : SlabAverage
        Φ²(x) of Eq. (P1) at any x.
    """
    w_arc, w_eq9 = confinement_density(ref, u)
    X = ref.points
    top = np.flatnonzero(np.abs(X[:, 1] - 0.5) < 1e-9)
    bot = np.flatnonzero(np.abs(X[:, 1] + 0.5) < 1e-9)
    sel_t, sel_b = top[np.abs(X[top, 0]) <= 0.5 * SLAB], bot[np.abs(X[bot, 0]) <= 0.5 * SLAB]
    delta_center = float(u[sel_b, 1].mean() - u[sel_t, 1].mean())
    confinement = SlabAverage.of(ref, w_arc, SLAB)
    diagnostics = {
        "phi2_direct_center": confinement.at(0.0),
        "phi2_eq9_center": center_average(ref, w_eq9, SLAB),
        "delta_center": delta_center,
        "slaving_center": delta_center - nu * T,
    }
    return diagnostics, slab_profile(ref, w_arc, L, SLAB), confinement


@dataclass(frozen=True)
class SlabAverage:
    """Φ²(x) of Eq. (P1): :func:`center_average` around each x (the Solution's ``confinement``).

    Holds only what the average needs (triangle centroid x, reference area, per-triangle density w,
    each shape (m,)), not the mesh.
    """

    xc: np.ndarray
    area: np.ndarray
    w: np.ndarray
    slab: float = SLAB

    @classmethod
    def of(cls, ref: ReferenceTriangles, w: np.ndarray, slab: float = SLAB) -> "SlabAverage":
        return cls(ref.points[ref.triangles, 0].mean(axis=1), ref.area, np.asarray(w), slab)

    def at(self, x0: float) -> float:
        sel = np.abs(self.xc - x0) <= 0.5 * self.slab
        return float(np.sum(self.area[sel] * self.w[sel]) / (np.sum(self.area[sel])))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.array([self.at(float(x0)) for x0 in np.atleast_1d(x)])
