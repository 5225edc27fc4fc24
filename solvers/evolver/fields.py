r"""From the vertex positions SE returns to the harness's fields and to an independent equilibrium check.

* Stress: the second Piola–Kirchhoff stress S (Eq. S2 of :mod:`solvers.evolver.kinematics`) of each flat
  facet, area-averaged to the vertices and interpolated linearly (as dmesh reports it); on a quarter mesh
  the fields are mirrored: u_x odd in x, u_y odd in y, σ_xy odd in both, the rest even.
* Residual: the gradient of U over the unknowns that SE moved (free vertex components and the grip),
  computed here from Eq. S1 (:func:`solvers.evolver.kinematics.nodal_gradient`), not from SE's own forces:
      r = (∂E/∂u over free dofs,  Σ_clamps gsgn ∂E/∂x − T̃ · (clamp width) · n_clamps),              (R1)
  ‖r‖₂ relative to the total clamp force T̃ · width · n_clamps.  ``realized_tension`` is the clamp
  reaction per unit reference width (nominal stress), averaged over the clamps in the mesh.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from solvers.evolver.datafile import SheetModel
from solvers.evolver.kinematics import displacement_gradient, green_lagrange, nodal_gradient, pk2
from solvers.evolver.mesh import TOL, Locator, vertex_average

__all__ = ["Fields", "fields", "free_mask", "residual"]


def free_mask(m: SheetModel) -> np.ndarray:
    """(n, 3) bool: the vertex components SE moves freely (not fixed by a clamp, mirror or z = 0)."""
    X = m.X
    free = np.ones((X.shape[0], 3), bool)
    for verts in (m.right, m.left):
        free[verts, 0] = False  # tied to the grip
        free[verts, 2] = False
        if m.clamp == "clamped":
            free[verts, 1] = False
        elif not m.quarter:
            free[verts[np.abs(X[verts, 1]) < TOL], 1] = False
    if m.planar:
        free[:, 2] = False
    if m.quarter:
        free[np.abs(X[:, 0]) < TOL, 0] = False
        free[np.abs(X[:, 1]) < TOL, 1] = False
    return free


def residual(m: SheetModel, u: np.ndarray) -> tuple[float, float]:
    """(‖r‖₂ / force scale of Eq. R1, realized tension per unit width)."""
    g = nodal_gradient(m.X, m.triangles, u, m.nu)
    r = g[free_mask(m)]
    n_cl = 1 if m.quarter else 2
    force_scale = m.T * m.clamp_width * n_cl
    reaction = g[m.right, 0].sum() - (g[m.left, 0].sum() if m.left.size else 0.0)
    if m.loading == "load":
        r = np.append(r, reaction - force_scale)
    return float(np.linalg.norm(r) / force_scale), float(reaction / (m.clamp_width * n_cl))


@dataclass
class Fields:
    """Sampling functions on the reference sheet, per-facet stresses and the vertex displacement."""

    sample_stress: Callable[[np.ndarray, np.ndarray], np.ndarray]
    sample_displacement: Callable[[np.ndarray, np.ndarray], np.ndarray]
    S3: np.ndarray  # (m, 3) per-facet S_xx, S_yy, S_xy
    area: np.ndarray  # (m,)
    H: np.ndarray  # (m, 3, 2) displacement gradient


def fields(X: np.ndarray, triangles: np.ndarray, u: np.ndarray, nu: float, quarter: bool) -> Fields:
    """Stress and displacement sampling (see the module docstring); ``quarter``: mirror on sampling."""
    H, A = displacement_gradient(X, triangles, u)
    S = pk2(green_lagrange(H), nu)
    S3 = np.column_stack([S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]])
    Sv = vertex_average(X.shape[0], triangles, A, S3)
    if quarter:
        # on a mirror line the (odd) shear stress averages to zero over the mirrored neighbourhood
        Sv[(np.abs(X[:, 0]) < TOL) | (np.abs(X[:, 1]) < TOL), 2] = 0.0
    loc = Locator.build(X, triangles)
    U3 = np.asarray(u, float).copy()

    def sample_stress(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
        if not quarter:
            return loc.interpolate(Sv, x, y)
        out = loc.interpolate(Sv, np.abs(x), np.abs(y))
        out[2] *= np.sign(x) * np.sign(y)
        return out

    def sample_displacement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
        if not quarter:
            return loc.interpolate(U3, x, y)
        out = loc.interpolate(U3, np.abs(x), np.abs(y))
        out[0] *= np.sign(x)
        out[1] *= np.sign(y)
        return out

    return Fields(sample_stress, sample_displacement, S3, A, H)
