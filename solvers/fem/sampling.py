"""Point samplers of P2 vector fields on the tension-field mesh (``mesh.tension_field_mesh``).

A sample at scattered points (x, y) of the reference sheet is: the element containing each point
(``StructuredFinder``: two binary searches on the tensor grid, or skfem's generic finder), the inverse
of its affine map, and the element's shape functions (``PointEvaluator``: u and ∇u).  A solution on the
quadrant [0, L̃/2] × [0, ½] is extended to the full sheet by the mirror symmetries of the clamped, loaded
ribbon (``MirroredEvaluator``).

NOTE: the planar state samples through ``planar.PlanarField`` instead (values tabulated at the Lagrange
nodes of each triangle, located by ``mesh.GradedRectangle.locate``).  The two are not merged: they
order the arithmetic differently, and merging would change the last bits of every sampled number.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from skfem import MeshTri

__all__ = ["StructuredFinder", "PointEvaluator", "MirroredEvaluator"]


class StructuredFinder:
    """Element containing each point, for a mesh from ``tension_field_mesh`` (tensor grid, flipped diagonals).

    NOTE: replaces skfem's generic ``element_finder`` (a k-d tree plus trial inversions), which took
    8 s for the 2·10⁵ sampled points of the tension-field diagnostics on the ci−1 mesh; here: two
    ``searchsorted``.  Points outside the rectangle are assigned to the nearest boundary cell (as the
    clamping of i, j).
    """

    def __init__(self, mesh: MeshTri) -> None:
        self.xs = np.unique(mesh.p[0])
        self.ys = np.unique(mesh.p[1])
        self.nx, self.ny = self.xs.size - 1, self.ys.size - 1
        if 2 * self.nx * self.ny != mesh.t.shape[1]:
            raise ValueError("StructuredFinder needs a mesh from tension_field_mesh (a structured grid)")

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(self.xs, x, side="right") - 1, 0, self.nx - 1)
        j = np.clip(np.searchsorted(self.ys, y, side="right") - 1, 0, self.ny - 1)
        sx = (x - self.xs[i]) / (self.xs[i + 1] - self.xs[i])
        sy = (y - self.ys[j]) / (self.ys[j + 1] - self.ys[j])
        xc = 0.5 * (self.xs[i] + self.xs[i + 1])
        yc = 0.5 * (self.ys[j] + self.ys[j + 1])
        # as in tension_field_mesh: the lower triangle (a, b, c) below the diagonal a–c, else (a, b, d)
        same = xc * yc > 0.0
        first = np.where(same, sy <= sx, sx + sy <= 1.0)
        k = i * self.ny + j
        return np.where(first, k, k + self.nx * self.ny)


class PointEvaluator:
    """Values and gradients of a P2 vector field at arbitrary points of the (reference) mesh.

    ``finder`` maps points (x, y) to element indices; default: skfem's generic element finder.
    """

    def __init__(self, basis: Any, finder: Any = None) -> None:
        self.basis = basis
        self._finder = finder if finder is not None else basis.mesh.element_finder(mapping=basis.mapping)

    def __call__(self, u: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """u(x, y), shape (2, n), and ∇u, shape (2, 2, n) with [i, j] = ∂u_i/∂x_j."""
        x = np.atleast_1d(np.asarray(x, dtype=float)).ravel()
        y = np.atleast_1d(np.asarray(y, dtype=float)).ravel()
        cells = self._finder(x, y)
        X = np.vstack([x, y])
        pts = self.basis.mapping.invF(X[:, :, np.newaxis], tind=cells)
        val = np.zeros((2, x.size))
        grad = np.zeros((2, 2, x.size))
        for k in range(self.basis.Nbfun):
            phi = self.basis.elem.gbasis(self.basis.mapping, pts, k, tind=cells)[0]
            coef = u[self.basis.element_dofs[k, cells]]
            val += np.asarray(phi)[..., 0] * coef
            grad += phi.grad[..., 0] * coef
        return val, grad


class MirroredEvaluator:
    """A :class:`PointEvaluator` of a quarter-sheet solution, extended to the full sheet by symmetry.

    u_x is odd in x and even in y, u_y even in x and odd in y (the mirror symmetries of the clamped,
    loaded ribbon); hence ∂_j u_i(x, y) = s_i s_j ∂_j u_i(|x|, |y|) with s = (sign x, sign y).
    """

    def __init__(self, quarter: PointEvaluator) -> None:
        self.quarter = quarter

    def __call__(self, u: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.atleast_1d(np.asarray(x, dtype=float)).ravel()
        y = np.atleast_1d(np.asarray(y, dtype=float)).ravel()
        s = np.vstack([np.where(x < 0.0, -1.0, 1.0), np.where(y < 0.0, -1.0, 1.0)])
        val, grad = self.quarter(u, np.abs(x), np.abs(y))
        return val * s, grad * s[:, None, :] * s[None, :, :]
