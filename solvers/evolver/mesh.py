"""Reference meshes of the sheet for Surface Evolver, point location and vertex recovery.

The mesh is the near-equilateral "zipper" triangulation that dmesh uses (rows of vertices √3h/2 apart,
alternate rows offset by h/2, an extra vertex at both ends of the odd rows so that the short edges are
straight lines of vertices for the clamps), written again here because the solvers are independent; a
test checks that both generators give the same mesh, so that ``se`` and ``dmesh`` can be compared on one
discretization.  The quarter [0, L̃/2] × [0, ½] mesh mirrors into an exactly symmetric full mesh.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Locator",
    "full_mesh",
    "grid_counts",
    "mirror_quarter",
    "quarter_mesh",
    "signed_areas",
    "vertex_average",
]

#: Coordinate tolerance (units of W) for vertices on a clamp or a mirror line.
TOL = 1e-9


def signed_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Signed areas (> 0 counter-clockwise), shape (m,)."""
    P = points[triangles]
    d1, d2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    return 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])


def grid_counts(Lx: float, Ly: float, n_triangles: int) -> tuple[int, int]:
    """(nx, ny) for about ``n_triangles`` near-equilateral triangles of side h on Lx × Ly.

    Triangle area √3h²/4, rows √3h/2 apart, 2nx + 1 triangles per strip: ny (2nx + 1) ≈ n_triangles.
    """
    h = math.sqrt(4.0 * Lx * Ly / (math.sqrt(3.0) * max(int(n_triangles), 2)))
    ny = max(1, round(Ly / (0.5 * math.sqrt(3.0) * h)))
    nx = max(1, round((n_triangles / ny - 1.0) / 2.0))
    return nx, ny


def _rectangle(Lx: float, Ly: float, n_triangles: int) -> tuple[np.ndarray, np.ndarray]:
    """Zipper triangulation of [0, Lx] × [0, Ly]: points (n, 2), counter-clockwise triangles (m, 3)."""
    nx, ny = grid_counts(Lx, Ly, n_triangles)
    dx = Lx / nx
    rows = [np.linspace(0.0, Lx, nx + 1) if j % 2 == 0
            else np.concatenate([[0.0], (np.arange(nx) + 0.5) * dx, [Lx]]) for j in range(ny + 1)]
    start = np.cumsum([0] + [r.size for r in rows])
    yv = np.linspace(0.0, Ly, ny + 1)
    points = np.concatenate([np.column_stack([r, np.full(r.size, yv[j])]) for j, r in enumerate(rows)])
    tris = []
    for j in range(ny):
        a, b = rows[j], rows[j + 1]
        # walk both rows left to right, always advancing the row whose next vertex is nearer
        ex = np.concatenate([a[1:], b[1:]])
        is_a = np.concatenate([np.ones(a.size - 1, bool),
                               np.zeros(b.size - 1, bool)])[np.argsort(ex, kind="stable")]
        ia = np.concatenate([[0], np.cumsum(is_a)[:-1]])
        ib = np.concatenate([[0], np.cumsum(~is_a)[:-1]])
        t = np.empty((is_a.size, 3), np.int64)
        t[is_a] = np.column_stack([start[j] + ia[is_a], start[j] + ia[is_a] + 1, start[j + 1] + ib[is_a]])
        nb = ~is_a
        t[nb] = np.column_stack([start[j] + ia[nb], start[j + 1] + ib[nb] + 1, start[j + 1] + ib[nb]])
        tris.append(t)
    triangles = np.concatenate(tris)
    if np.any(signed_areas(points, triangles) <= 0):
        raise RuntimeError("mesh produced a non-positive triangle")
    return points, triangles


def _mirror(points: np.ndarray, triangles: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    on = np.abs(points[:, axis]) < TOL
    n = points.shape[0]
    imap = np.arange(n)
    imap[~on] = n + np.arange(int((~on).sum()))
    refl = points[~on].copy()
    refl[:, axis] *= -1.0
    return np.concatenate([points, refl]), np.concatenate([triangles, imap[triangles][:, [0, 2, 1]]])


def mirror_quarter(points: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mirror a mesh of [0, Lx] × [0, Ly] across x = 0, then y = 0 (mirror-line vertices shared)."""
    p, t = _mirror(np.asarray(points, float), np.asarray(triangles, np.int64), 0)
    return _mirror(p, t, 1)


def quarter_mesh(L: float, n_triangles_full: int) -> tuple[np.ndarray, np.ndarray]:
    """The quarter [0, L̃/2] × [0, ½] with a quarter of the full-sheet budget."""
    return _rectangle(0.5 * L, 0.5, max(2, round(n_triangles_full / 4)))


def full_mesh(L: float, n_triangles_full: int) -> tuple[np.ndarray, np.ndarray]:
    """The full sheet: the exact mirror image of :func:`quarter_mesh`."""
    return mirror_quarter(*quarter_mesh(L, n_triangles_full))


def vertex_average(n_vertices: int, triangles: np.ndarray, area: np.ndarray, values: np.ndarray
                   ) -> np.ndarray:
    """Area-weighted vertex average of per-triangle values, (m, k) → (n_vertices, k)."""
    vals = np.asarray(values, float).reshape(len(area), -1)
    idx = triangles.ravel()
    w = np.bincount(idx, weights=np.repeat(area, 3), minlength=n_vertices)
    return np.column_stack([np.bincount(idx, weights=np.repeat(area * vals[:, c], 3), minlength=n_vertices)
                            / w for c in range(vals.shape[1])])


@dataclass(frozen=True)
class Locator:
    """Point location by scipy's Delaunay-free route: a KD-tree of triangle centroids, then barycentric
    tests on the nearest candidates; piecewise-linear interpolation of vertex values (NaN outside)."""

    points: np.ndarray
    triangles: np.ndarray
    tree: object
    inv: np.ndarray  # (m, 2, 2) inverse of the edge matrix [X1−X0, X2−X0]

    @classmethod
    def build(cls, points: np.ndarray, triangles: np.ndarray) -> Locator:
        from scipy.spatial import cKDTree

        pts = np.asarray(points, float)[:, :2]
        tri = np.asarray(triangles, np.int64)
        P = pts[tri]
        D = np.stack([P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]], axis=-1)
        return cls(pts, tri, cKDTree(P.mean(axis=1)), np.linalg.inv(D))

    def interpolate(self, vertex_values: np.ndarray, x: np.ndarray, y: np.ndarray, k: int = 12) -> np.ndarray:
        """(n_vertices, c) vertex values at points (x, y) → (c, n)."""
        vals = np.asarray(vertex_values, float)
        vals = vals[:, None] if vals.ndim == 1 else vals
        q = np.column_stack([np.asarray(x, float).ravel(), np.asarray(y, float).ravel()])
        k = min(k, self.triangles.shape[0])
        _, cand = self.tree.query(q, k=k)
        cand = cand.reshape(q.shape[0], k)
        d = q[:, None, :] - self.points[self.triangles[cand, 0]]
        lam12 = np.einsum("nkij,nkj->nki", self.inv[cand], d)
        lam = np.concatenate([1.0 - lam12.sum(-1, keepdims=True), lam12], axis=-1)
        best = np.argmax(lam.min(-1), axis=1)
        rows = np.arange(q.shape[0])
        ok = lam[rows, best].min(-1) >= -1e-9
        out = np.full((vals.shape[1], q.shape[0]), np.nan)
        t, b = cand[rows, best][ok], lam[rows, best][ok]
        out[:, ok] = np.einsum("nv,nvc->cn", b, vals[self.triangles[t]])
        return out
