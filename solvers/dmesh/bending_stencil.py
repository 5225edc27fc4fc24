r"""Reference-mesh data of the discrete bending energy (Eq. B2 of :mod:`solvers.dmesh.bending`): for each
triangle the patch of contributing vertices and the weights c^τ_{ij,k} of its quadratic fit.

Interior triangles: the 3 own vertices and the 3 opposite ones across the edges (exact interpolation);
clamped edges: a mirror ghost of the own opposite vertex (ζ even, in-plane displacement odd about the
clamp); free edges: a least-squares quadratic fit over the triangle's vertex 1-ring.  The weights depend
on the reference mesh only, so the stencil is built once per mesh (see :mod:`solvers.dmesh.bending` for
the model and the references).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.sparse as sp

__all__ = ["StencilGroup", "BendingStencil", "bending_stencil", "restrict_stencil"]

#: Components of the symmetric 2 × 2 tensors stored per triangle: (xx, xy, yy).
_VOIGT = ((0, 0), (0, 1), (1, 1))


@dataclass(frozen=True)
class StencilGroup:
    """Triangles whose patches have the same number K of contributing vertices.

    Attributes
    ----------
    faces : ndarray of int, shape (F,)
        Triangle indices.
    vertices : ndarray of int, shape (F, K)
        Contributing vertices; slots 0, 1, 2 are the triangle's own vertices (counter-clockwise).
    coef : ndarray, shape (F, 3, K, 3)
        c[f, ij, k, α]: weight of u_{vertices[f,k], α} in q_ij,α (ij ∈ xx, xy, yy).  Per component because
        a ghost point mirrors ζ evenly and the in-plane displacement oddly.
    """

    faces: np.ndarray
    vertices: np.ndarray
    coef: np.ndarray


@dataclass(frozen=True)
class BendingStencil:
    """Reference-mesh data of the bending energy (B2).

    Attributes
    ----------
    points : ndarray, shape (n, 2)
        Reference positions.
    triangles : ndarray of int, shape (m, 3)
        Counter-clockwise triangles.
    area : ndarray, shape (m,)
        Reference areas A₀.
    groups : tuple of StencilGroup
        Triangles grouped by patch size.
    kind : ndarray of int8, shape (m,)
        0 interior (6-point patch), 1 clamp ghost (6-point patch with mirror point), 2 free-edge
        least-squares fit.
    clamps : tuple of float
        x positions of the clamped edges.
    """

    points: np.ndarray
    triangles: np.ndarray
    area: np.ndarray
    groups: tuple[StencilGroup, ...]
    kind: np.ndarray
    clamps: tuple[float, ...]

    @property
    def n_vertices(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_triangles(self) -> int:
        return int(self.triangles.shape[0])


def _second_derivative_weights(P: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares quadratic-fit weights of (∂xx, ∂xy, ∂yy) at points P (N, 2) about centre c.

    Returns the weights (3, N) and the condition number of the scaled Vandermonde matrix.
    """
    d = P - c[None, :]
    s = float(np.sqrt(np.mean(np.sum(d * d, axis=1))))
    x, y = d[:, 0] / s, d[:, 1] / s
    V = np.column_stack([np.ones_like(x), x, y, x * x, x * y, y * y])
    sv = np.linalg.svd(V, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    Vp = np.linalg.pinv(V)  # (6, N)
    w = np.stack([2.0 * Vp[3], Vp[4], 2.0 * Vp[5]]) / (s * s)
    return w, cond


def bending_stencil(
    points: np.ndarray, triangles: np.ndarray, clamps: Sequence[float] = (), tol: float = 1e-9
) -> BendingStencil:
    """Build the patch-fit stencil (B2) of every triangle.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Reference vertex positions.
    triangles : array_like of int, shape (m, 3)
        Counter-clockwise triangles.
    clamps : sequence of float
        x positions of clamped boundary lines (the sheet's short edges x = ±L̃/2); their boundary edges get
        mirror ghosts, all other boundary edges are free.
    tol : float
        Distance below which a vertex counts as lying on a clamp line.

    Returns
    -------
    BendingStencil
    """
    pts = np.ascontiguousarray(points, dtype=float)[:, :2]
    tri = np.ascontiguousarray(triangles, dtype=np.int64)
    n, m = pts.shape[0], tri.shape[0]
    P = pts[tri]
    area = 0.5 * ((P[:, 1, 0] - P[:, 0, 0]) * (P[:, 2, 1] - P[:, 0, 1])
                  - (P[:, 1, 1] - P[:, 0, 1]) * (P[:, 2, 0] - P[:, 0, 0]))
    if np.any(area <= 0):
        raise ValueError("triangles must be counter-clockwise and non-degenerate")
    clamps = tuple(float(c) for c in clamps)
    on_clamp = np.full(n, -1, dtype=np.int64)
    for ci, xc in enumerate(clamps):
        on_clamp[np.abs(pts[:, 0] - xc) < tol] = ci

    # Edge → (triangle, local opposite vertex).  Edge opposite local vertex i is (v_{i+1}, v_{i+2}).
    e_a = tri[:, [1, 2, 0]].ravel()
    e_b = tri[:, [2, 0, 1]].ravel()
    key = np.minimum(e_a, e_b) * n + np.maximum(e_a, e_b)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    same = ks[1:] == ks[:-1]
    nbr = np.full(3 * m, -1, dtype=np.int64)  # flat (face, local) → neighbouring flat slot
    i0 = order[:-1][same]
    i1 = order[1:][same]
    nbr[i0] = i1
    nbr[i1] = i0
    opp_vertex = np.where(nbr >= 0, tri.ravel()[np.where(nbr >= 0, nbr, 0)], -1).reshape(m, 3)
    # the vertex of the neighbour opposite the shared edge: slot nbr → (face g, local j) → tri[g, j]

    # vertex 1-rings (vertices sharing a triangle), for the least-squares fits at free edges
    rows = np.repeat(tri, 3, axis=1).ravel()
    cols = np.tile(tri, (1, 3)).ravel()
    adj = sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n))
    adj.sum_duplicates()

    # clamp vertex nearest (in y) to a given point, for each clamp (for the odd in-plane mirror)
    clamp_vertices = [np.flatnonzero(on_clamp == ci) for ci in range(len(clamps))]

    def nearest_clamp_vertex(ci: int, y: float) -> int:
        cv = clamp_vertices[ci]
        return int(cv[np.argmin(np.abs(pts[cv, 1] - y))])

    kind = np.zeros(m, dtype=np.int8)
    per_face: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # (vertices (K,), coef (3, K, 3))
    even = np.array([-1.0, -1.0, 1.0])  # ghost: odd in-plane (u_g = 2u_c − u_m), even ζ (ζ_g = ζ_m)

    # Interior triangles (three neighbours, six distinct patch vertices): one batched 6-point fit.
    verts6 = np.concatenate([tri, opp_vertex], axis=1)
    srt = np.sort(verts6, axis=1)
    interior = np.all(opp_vertex >= 0, axis=1) & np.all(srt[:, 1:] != srt[:, :-1], axis=1)
    fi = np.flatnonzero(interior)
    groups = []
    if fi.size:
        Pp = pts[verts6[fi]]  # (F, 6, 2)
        c = P[fi].mean(axis=1)
        d = Pp - c[:, None, :]
        s = np.sqrt(np.mean(np.sum(d * d, axis=2), axis=1))
        x, y = d[..., 0] / s[:, None], d[..., 1] / s[:, None]
        V = np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=-1)  # (F, 6, 6)
        sv = np.linalg.svd(V, compute_uv=False)
        cond = sv[:, 0] / sv[:, -1]
        if not np.all(cond < 1e8):
            raise ValueError(f"singular 6-point patch fit (max cond {np.max(cond):.3g})")
        Vi = np.linalg.inv(V)
        w = np.stack([2.0 * Vi[:, 3], Vi[:, 4], 2.0 * Vi[:, 5]], axis=1) / (s * s)[:, None, None]
        groups.append(StencilGroup(faces=fi, vertices=verts6[fi],
                                   coef=np.repeat(w[..., None], 3, axis=3)))

    for f in np.flatnonzero(~interior):
        own = tri[f]
        # points of the fit: position, and {vertex: per-component factor (3,)}
        fit_pts: list[np.ndarray] = []
        fit_map: list[dict[int, np.ndarray]] = []

        def add_real(v: int) -> None:
            fit_pts.append(pts[v])
            fit_map.append({int(v): np.ones(3)})

        def add_ghost(v: int, ci: int) -> None:
            xc = clamps[ci]
            fit_pts.append(np.array([2.0 * xc - pts[v, 0], pts[v, 1]]))
            cv = nearest_clamp_vertex(ci, pts[v, 1])
            fit_map.append({int(v): even.copy(), cv: np.array([2.0, 2.0, 0.0])})

        for v in own:
            add_real(v)
        free_edge = False
        for i in range(3):
            if opp_vertex[f, i] >= 0:
                add_real(opp_vertex[f, i])
                continue
            a, b = own[(i + 1) % 3], own[(i + 2) % 3]
            if on_clamp[a] >= 0 and on_clamp[a] == on_clamp[b]:
                add_ghost(own[i], int(on_clamp[a]))
                kind[f] = max(kind[f], 1)
            else:
                free_edge = True
        if free_edge:
            kind[f] = 2
            ring = np.unique(adj[own].indices)
            have = set(int(v) for v in own) | set(int(v) for v in opp_vertex[f] if v >= 0)
            for v in ring:
                if int(v) not in have:
                    add_real(int(v))
            touched = sorted({int(on_clamp[v]) for v in own if on_clamp[v] >= 0})
            for ci in touched:  # corner triangles: also mirror the ring across the clamp
                for v in ring:
                    if on_clamp[v] < 0:
                        add_ghost(int(v), ci)
        wf, cond1 = _second_derivative_weights(np.array(fit_pts), P[f].mean(axis=0))
        if not cond1 < 1e8:
            raise ValueError(f"quadratic patch fit of triangle {f} is singular (cond {cond1:.3g})")
        acc: dict[int, np.ndarray] = {int(v): np.zeros((3, 3)) for v in own}
        for p, mp in enumerate(fit_map):
            for v, fac in mp.items():
                acc.setdefault(v, np.zeros((3, 3)))
                acc[v] += wf[:, p, None] * fac[None, :]
        verts = np.array(list(acc.keys()), dtype=np.int64)  # own vertices first (dict order)
        per_face[int(f)] = (verts, np.stack([acc[int(v)] for v in verts], axis=1))  # coef (3, K, 3)

    rest = np.array(sorted(per_face), dtype=np.int64)
    sizes = np.array([per_face[int(f)][0].size for f in rest], dtype=np.int64)
    for K in np.unique(sizes):
        fs = rest[sizes == K]
        groups.append(
            StencilGroup(
                faces=fs,
                vertices=np.stack([per_face[int(f)][0] for f in fs]),
                coef=np.stack([per_face[int(f)][1] for f in fs]),
            )
        )
    return BendingStencil(points=pts, triangles=tri, area=area, groups=tuple(groups), kind=kind,
                          clamps=clamps)


def restrict_stencil(st: BendingStencil, faces: np.ndarray) -> BendingStencil:
    """The stencil of a subset of triangles (their patches unchanged, vertices still those of ``st``).

    Used for the symmetry-reduced energy: on a mirror-symmetric mesh and state the energy of the quarter's
    triangles is exactly a quarter of the total.
    """
    faces = np.asarray(faces, np.int64)
    new_index = np.full(st.n_triangles, -1, dtype=np.int64)
    new_index[faces] = np.arange(faces.size)
    groups = []
    for g in st.groups:
        keep = new_index[g.faces] >= 0
        if np.any(keep):
            groups.append(StencilGroup(faces=new_index[g.faces[keep]], vertices=g.vertices[keep],
                                       coef=g.coef[keep]))
    return BendingStencil(points=st.points, triangles=st.triangles[faces], area=st.area[faces],
                          groups=tuple(groups), kind=st.kind[faces], clamps=st.clamps)
