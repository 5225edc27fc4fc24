"""Triangulated reference meshes of the rectangle, point location and vertex recovery.

The mesh is Surface Evolver style: rows of vertices a height ``dy ≈ h√3/2`` apart, alternate rows offset
by half a spacing, zipped into nearly equilateral triangles (the paper: "an equilateral-triangular mesh",
Xin & Davidovitch, Part II, Sec. V).  Each row carries an extra vertex at both ends so that the short
edges x = const are straight lines of vertices (as clamps need); the triangles touching them are
half-width.  The triangle count is set by a budget (``Resolution.n_triangles``); see
:func:`rectangle_mesh`.

A quarter mesh on [0, Lx] × [0, Ly] can be mirrored (:func:`mirror_quarter`) into an exactly symmetric
full mesh on [−Lx, Lx] × [−Ly, Ly] — used to verify that the symmetry-reduced solve reproduces the full
one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solvers.api import Resolution

__all__ = [
    "TriangleLocator",
    "coarser_level",
    "mirror_quarter",
    "mirror_quarter_sources",
    "rectangle_grid_counts",
    "rectangle_mesh",
    "triangle_areas",
    "vertex_average",
]


def triangle_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Signed areas (positive for counter-clockwise triangles), shape (m,)."""
    P = points[triangles]
    return 0.5 * (
        (P[:, 1, 0] - P[:, 0, 0]) * (P[:, 2, 1] - P[:, 0, 1])
        - (P[:, 1, 1] - P[:, 0, 1]) * (P[:, 2, 0] - P[:, 0, 0])
    )


def rectangle_grid_counts(Lx: float, Ly: float, n_triangles: int) -> tuple[int, int]:
    """(nx, ny): spacings along x and number of rows, for about ``n_triangles`` near-equilateral triangles.

    With side h the triangle area is √3 h²/4, rows are √3 h/2 apart and a strip holds 2 nx + 1 triangles.
    """
    h = math.sqrt(4.0 * Lx * Ly / (math.sqrt(3.0) * max(int(n_triangles), 2)))
    ny = max(1, int(round(Ly / (0.5 * math.sqrt(3.0) * h))))
    # solve ny (2 nx + 1) = n_triangles for nx
    nx = max(1, int(round((n_triangles / ny - 1.0) / 2.0)))
    return nx, ny


def _row_x(Lx: float, nx: int, odd: bool) -> np.ndarray:
    dx = Lx / nx
    if not odd:
        return np.linspace(0.0, Lx, nx + 1)
    return np.concatenate([[0.0], (np.arange(nx) + 0.5) * dx, [Lx]])


def rectangle_mesh(
    Lx: float, Ly: float, n_triangles: int, origin: tuple[float, float] = (0.0, 0.0),
    counts: tuple[int, int] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Near-equilateral triangulation of [x0, x0+Lx] × [y0, y0+Ly] with about ``n_triangles`` triangles.

    Parameters
    ----------
    Lx, Ly : float
        Side lengths (units of W).
    n_triangles : int
        Triangle budget; the realized count is ny (2 nx + 1), within a few per cent of it.
    origin : (float, float)
        Lower-left corner; row 0 (at y = y0) is an "even" row with vertices at x0 + i Lx/nx.
    counts : (nx, ny), optional
        Explicit spacings along x and rows (an anisotropic mesh; ``n_triangles`` is then ignored).

    Returns
    -------
    points : ndarray, shape (n, 2)
    triangles : ndarray of int, shape (m, 3), counter-clockwise
    """
    if counts is None:
        nx, ny = rectangle_grid_counts(Lx, Ly, n_triangles)
    else:
        nx, ny = int(counts[0]), int(counts[1])
    if nx < 1 or ny < 1:
        raise ValueError(f"counts must be (nx, ny) with nx, ny >= 1, got {counts!r}")
    rows_x = [_row_x(Lx, nx, odd=bool(j % 2)) for j in range(ny + 1)]
    starts = np.cumsum([0] + [r.size for r in rows_x])
    y = np.linspace(0.0, Ly, ny + 1)
    points = np.concatenate([np.column_stack([r, np.full(r.size, y[j])]) for j, r in enumerate(rows_x)])
    tris = []
    for j in range(ny):
        xa, xb = rows_x[j], rows_x[j + 1]
        a0, b0 = starts[j], starts[j + 1]
        # Zipper: walk both rows left to right, always advancing the row whose next vertex is nearer.
        ev_x = np.concatenate([xa[1:], xb[1:]])
        ev_is_a = np.concatenate([np.ones(xa.size - 1, bool), np.zeros(xb.size - 1, bool)])
        order = np.argsort(ev_x, kind="stable")
        is_a = ev_is_a[order]
        i = np.concatenate([[0], np.cumsum(is_a)[:-1]])  # a-pointer before each event
        k = np.concatenate([[0], np.cumsum(~is_a)[:-1]])  # b-pointer before each event
        t = np.empty((is_a.size, 3), dtype=np.int64)
        t[is_a] = np.column_stack([a0 + i[is_a], a0 + i[is_a] + 1, b0 + k[is_a]])
        nb = ~is_a
        t[nb] = np.column_stack([a0 + i[nb], b0 + k[nb] + 1, b0 + k[nb]])
        tris.append(t)
    triangles = np.concatenate(tris)
    points = points + np.asarray(origin, dtype=float)[None, :]
    if np.any(triangle_areas(points, triangles) <= 0):  # cannot happen for monotone rows; guard anyway
        raise RuntimeError("rectangle_mesh produced a non-positive triangle")
    return points, triangles


def _mirror(
    points: np.ndarray, triangles: np.ndarray, axis: int, tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """Append the reflection (coordinate ``axis`` → −coordinate) of a mesh lying on one side of 0."""
    on = np.abs(points[:, axis]) < tol
    n = points.shape[0]
    imap = np.arange(n)
    imap[~on] = n + np.arange(int((~on).sum()))
    refl = points[~on].copy()
    refl[:, axis] *= -1.0
    t = imap[triangles][:, [0, 2, 1]]  # a reflection reverses orientation
    return np.concatenate([points, refl]), np.concatenate([triangles, t])


def mirror_quarter(
    points: np.ndarray, triangles: np.ndarray, tol: float = 1e-12
) -> tuple[np.ndarray, np.ndarray]:
    """Mirror a mesh of [0, Lx] × [0, Ly] across x = 0 and then y = 0 into an exactly symmetric full mesh.

    Vertices on the mirror lines are shared (not duplicated); mirrored triangles are re-oriented to stay
    counter-clockwise.  The first ``len(points)`` vertices and triangles of the result are the originals.
    """
    pts, tri = _mirror(np.asarray(points, float), np.asarray(triangles, np.int64), 0, tol)
    pts, tri = _mirror(pts, tri, 1, tol)
    if np.any(triangle_areas(pts, tri) <= 0):
        raise RuntimeError("mirror_quarter produced a non-positive triangle")
    return pts, tri


def mirror_quarter_sources(points: np.ndarray, tol: float = 1e-12
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where each vertex of ``mirror_quarter(points, ...)`` comes from.

    Returns
    -------
    source : ndarray of int, shape (n_full,)
        Index of the quarter vertex that full vertex k is an image of.
    flip_x, flip_y : ndarray of bool, shape (n_full,)
        Whether vertex k is reflected across x = 0 (resp. y = 0) relative to its source.
    """
    pts = np.asarray(points, float)
    src = np.arange(pts.shape[0])
    fx = np.zeros(pts.shape[0], bool)
    fy = np.zeros(pts.shape[0], bool)
    for axis in (0, 1):  # same order and bookkeeping as mirror_quarter / _mirror
        off = np.flatnonzero(np.abs(pts[:, axis]) >= tol)
        refl = pts[off].copy()
        refl[:, axis] *= -1.0
        pts = np.concatenate([pts, refl])
        src = np.concatenate([src, src[off]])
        new_x = np.concatenate([fx, fx[off] | (axis == 0)])
        new_y = np.concatenate([fy, fy[off] | (axis == 1)])
        fx, fy = new_x, new_y
    return src, fx, fy


def vertex_average(
    n_vertices: int, triangles: np.ndarray, area: np.ndarray, values: np.ndarray
) -> np.ndarray:
    """Area-weighted average at vertices of per-triangle values: v_p = Σ_τ∋p A_τ f_τ / Σ_τ∋p A_τ.

    Parameters
    ----------
    values : ndarray, shape (m,) or (m, k)

    Returns
    -------
    ndarray, shape (n_vertices,) or (n_vertices, k)
    """
    vals = np.asarray(values, float)
    flat = vals.reshape(vals.shape[0], -1)
    idx = triangles.ravel()
    wsum = np.bincount(idx, weights=np.repeat(area, 3), minlength=n_vertices)
    out = np.empty((n_vertices, flat.shape[1]))
    for c in range(flat.shape[1]):
        out[:, c] = np.bincount(idx, weights=np.repeat(area * flat[:, c], 3), minlength=n_vertices) / wsum
    return out.reshape((n_vertices,) + vals.shape[1:])


@dataclass(frozen=True)
class TriangleLocator:
    """Vectorized point location in a triangle mesh via a uniform bucket grid.

    Each triangle is registered in every grid cell its bounding box touches; a query point tests the
    triangles of its cell (barycentric coordinates) and takes the one it is most inside.  Points outside
    the mesh (by more than ``tol`` in barycentric coordinates) get index −1.
    """

    points: np.ndarray
    triangles: np.ndarray
    origin: np.ndarray
    cell: float
    shape: tuple[int, int]
    bucket_ptr: np.ndarray
    bucket_tri: np.ndarray
    grad: np.ndarray  # (m, 2, 2): rows = gradients of barycentric coordinates λ1, λ2

    @classmethod
    def build(cls, points: np.ndarray, triangles: np.ndarray) -> TriangleLocator:
        pts = np.asarray(points, float)[:, :2]
        tri = np.asarray(triangles, np.int64)
        P = pts[tri]
        lo = P.min(axis=1)
        hi = P.max(axis=1)
        origin = pts.min(axis=0)
        extent = pts.max(axis=0) - origin
        cell = float(np.sqrt(np.mean(np.prod(hi - lo, axis=1))) * 1.5 + 1e-300)
        cell = max(cell, float(np.max(extent)) / 4096.0)
        shape = (int(extent[0] // cell) + 1, int(extent[1] // cell) + 1)
        i0 = np.floor((lo - origin) / cell).astype(np.int64)
        i1 = np.minimum(np.floor((hi - origin) / cell).astype(np.int64), np.array(shape) - 1)
        nc = (i1 - i0 + 1)
        counts = nc[:, 0] * nc[:, 1]
        t_idx = np.repeat(np.arange(tri.shape[0]), counts)
        local = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        ncx = np.repeat(nc[:, 0], counts)
        cx = np.repeat(i0[:, 0], counts) + local % ncx
        cy = np.repeat(i0[:, 1], counts) + local // ncx
        cid = cx * shape[1] + cy
        order = np.argsort(cid, kind="stable")
        bucket_tri = t_idx[order]
        bucket_ptr = np.zeros(shape[0] * shape[1] + 1, dtype=np.int64)
        np.add.at(bucket_ptr, cid + 1, 1)
        bucket_ptr = np.cumsum(bucket_ptr)
        D = np.stack([P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]], axis=-1)
        det = D[:, 0, 0] * D[:, 1, 1] - D[:, 0, 1] * D[:, 1, 0]
        grad = np.empty_like(D)
        grad[:, 0, 0] = D[:, 1, 1] / det
        grad[:, 1, 1] = D[:, 0, 0] / det
        grad[:, 0, 1] = -D[:, 0, 1] / det
        grad[:, 1, 0] = -D[:, 1, 0] / det
        return cls(pts, tri, origin, cell, shape, bucket_ptr, bucket_tri, grad)

    def locate(self, x: np.ndarray, y: np.ndarray, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
        """Containing triangle and barycentric coordinates of points (x, y).

        Returns
        -------
        tri : ndarray of int, shape (n,)
            Triangle index, −1 outside the mesh.
        bary : ndarray, shape (n, 3)
            Barycentric coordinates (λ0, λ1, λ2) in that triangle (NaN outside).
        """
        x = np.asarray(x, float).ravel()
        y = np.asarray(y, float).ravel()
        n = x.size
        out_t = np.full(n, -1, dtype=np.int64)
        out_b = np.full((n, 3), np.nan)
        chunk = 100_000
        for s in range(0, n, chunk):
            xs, ys = x[s : s + chunk], y[s : s + chunk]
            cx = np.clip(np.floor((xs - self.origin[0]) / self.cell).astype(np.int64), 0, self.shape[0] - 1)
            cy = np.clip(np.floor((ys - self.origin[1]) / self.cell).astype(np.int64), 0, self.shape[1] - 1)
            cid = cx * self.shape[1] + cy
            start = self.bucket_ptr[cid]
            cnt = self.bucket_ptr[cid + 1] - start
            K = int(cnt.max()) if cnt.size else 0
            if K == 0:
                continue
            slot = np.arange(K)[None, :]
            valid = slot < cnt[:, None]
            cand = self.bucket_tri[np.where(valid, start[:, None] + slot, 0)]
            X0 = self.points[self.triangles[cand, 0]]
            d = np.stack([xs[:, None] - X0[..., 0], ys[:, None] - X0[..., 1]], axis=-1)
            lam12 = np.matmul(self.grad[cand], d[..., None])[..., 0]
            lam = np.concatenate([1.0 - lam12.sum(-1, keepdims=True), lam12], axis=-1)
            score = np.where(valid, lam.min(-1), -np.inf)
            best = np.argmax(score, axis=1)
            rows = np.arange(xs.size)
            ok = score[rows, best] >= -tol
            out_t[s : s + chunk] = np.where(ok, cand[rows, best], -1)
            out_b[s : s + chunk] = np.where(ok[:, None], lam[rows, best], np.nan)
        return out_t, out_b

    def interpolate(self, vertex_values: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Piecewise-linear interpolation of vertex values, shape (n_vertices, k) → (k, n); NaN outside."""
        vals = np.asarray(vertex_values, float)
        if vals.ndim == 1:
            vals = vals[:, None]
        t, b = self.locate(x, y)
        ok = t >= 0
        out = np.full((vals.shape[1], t.size), np.nan)
        tv = self.triangles[t[ok]]
        out[:, ok] = np.einsum("nv,nvk->kn", b[ok], vals[tv])
        return out


def coarser_level(resolution: Resolution, L: float, h_max: float) -> Resolution | None:
    """The next coarser level of the same tier (a budget: ¼ of its triangles) if its nominal mesh size
    is ≤ ``h_max``, else None."""
    if resolution.triangles is not None:
        n = int(resolution.triangles) // 4
        c = Resolution.budget(n, resolution.tier) if n >= 8 else None
    else:
        c = Resolution(resolution.tier, resolution.level - 1) if resolution.level > -6 else None
    return c if c is not None and c.h(L) <= h_max else None
