"""Point location with mirroring, and a point sampler of P_k vector fields, on ``mesh.ribbon_mesh`` grids.

A sample at scattered points (x, y) of the reference sheet is: the triangle containing each point
(``StructuredLocator``: two binary searches on the tensor grid of a ``GradedRectangle``), the inverse
of its affine map, and the element's shape functions (``PointEvaluator``: u and ∇u; the planar state
tabulates its own, ``planar.PlanarField``).  A solution on the quarter [0, L̃/2] × [0, ½] is extended
to the full sheet by the mirror symmetries of the clamped, loaded ribbon (``to_quadrant`` and
``mirror_back``, composed in ``MirroredEvaluator``): u_x is odd in x and even in y, u_y even in x and
odd in y, hence u_i(x, y) = s_i u_i(|x|, |y|) and ∂_j u_i(x, y) = s_i s_j ∂_j u_i(|x|, |y|), with
s = (sign x, sign y).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from solvers.fem.mesh import GradedRectangle

__all__ = ["StructuredLocator", "to_quadrant", "mirror_back", "PointEvaluator", "MirroredEvaluator"]

#: Points farther than this (units of W) outside the meshed rectangle are an error, not extrapolated.
OUTSIDE_TOL = 1e-9


class StructuredLocator:
    """Triangle containing each point (x, y) of a ``GradedRectangle`` (vectorized; two binary searches).

    NOTE: replaces skfem's generic ``element_finder`` (a k-d tree plus trial inversions), which took
    8 s for the 2·10⁵ sampled points of the tension-field diagnostics on the ci−1 mesh.

    Points on a shared edge get one of the adjacent triangles (the cell right of / above a mesh line, the
    triangle below a diagonal).  On a full sheet the mirror image (|x|, |y|) is located in the positive
    quadrant and the triangle mapped back, so that points on mesh lines (where the element-wise gradient
    is one-sided) get the mirror image of the triangle a quarter mesh gives them: samplers of a quarter
    and of a full solve then agree on mesh lines too.  Points outside the mesh by more than
    ``OUTSIDE_TOL`` raise ``ValueError``.
    """

    def __init__(self, grid: GradedRectangle) -> None:
        self.grid = grid

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Triangle indices, shape (n,), of the points ``x``, ``y`` (shape (n,), units of W)."""
        x = np.asarray(x, dtype=float).ravel()
        y = np.asarray(y, dtype=float).ravel()
        g, tol = self.grid, OUTSIDE_TOL
        xs, ys = g.xs, g.ys
        if x.size and (
            x.min() < xs[0] - tol or x.max() > xs[-1] + tol or y.min() < ys[0] - tol or y.max() > ys[-1] + tol
        ):
            raise ValueError(f"points outside the mesh [{xs[0]}, {xs[-1]}] × [{ys[0]}, {ys[-1]}]")
        if g.quarter:
            return g.triangle_index(*_cell_and_side(xs, ys, g.diag_up, x, y))
        nxq, nyq = (xs.size - 1) // 2, (ys.size - 1) // 2
        i_q, j_q, upper_q = _cell_and_side(xs[nxq:], ys[nyq:], g.diag_up[nxq:, nyq:], np.abs(x), np.abs(y))
        neg_x, neg_y = x < 0.0, y < 0.0
        i = np.where(neg_x, nxq - 1 - i_q, nxq + i_q)
        j = np.where(neg_y, nyq - 1 - j_q, nyq + j_q)
        # Mirroring in y swaps the triangles below/above the diagonal; mirroring in x does not.
        return g.triangle_index(i, j, np.where(neg_y, ~upper_q, upper_q))


def _cell_and_side(
    xs: np.ndarray, ys: np.ndarray, diag_up: np.ndarray, x: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell (i, j) of the grid (xs, ys) holding each point and whether it lies above the cell's diagonal."""
    nx, ny = xs.size - 1, ys.size - 1
    i = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, nx - 1)
    j = np.clip(np.searchsorted(ys, y, side="right") - 1, 0, ny - 1)
    xi = (x - xs[i]) / (xs[i + 1] - xs[i])
    eta = (y - ys[j]) / (ys[j + 1] - ys[j])
    return i, j, np.where(diag_up[i, j], eta > xi, xi + eta > 1.0)


def to_quadrant(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mirror images (|x|, |y|), shapes (n,), of points of the sheet, and their signs s, shape (2, n)."""
    x = np.atleast_1d(np.asarray(x, dtype=float)).ravel()
    y = np.atleast_1d(np.asarray(y, dtype=float)).ravel()
    s = np.vstack([np.where(x < 0.0, -1.0, 1.0), np.where(y < 0.0, -1.0, 1.0)])
    return np.abs(x), np.abs(y), s


def mirror_back(
    val: np.ndarray | None, grad: np.ndarray | None, s: np.ndarray
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """u (2, n) and ∇u (2, 2, n) at the mirror images → at the points of signs ``s`` (``to_quadrant``)."""
    return (None if val is None else val * s,
            None if grad is None else grad * s[:, None, :] * s[None, :, :])


class PointEvaluator:
    """Values and gradients of a P_k vector field at arbitrary points of the (reference) mesh.

    ``finder`` maps points (x, y) to element indices (a ``StructuredLocator`` on a ``GradedRectangle``);
    default: skfem's generic element finder.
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

    See the module docstring: ``to_quadrant``, the quarter evaluator, ``mirror_back``.
    """

    def __init__(self, quarter: PointEvaluator) -> None:
        self.quarter = quarter

    def __call__(self, u: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ax, ay, s = to_quadrant(x, y)
        val, grad = mirror_back(*self.quarter(u, ax, ay), s)
        return val, grad
