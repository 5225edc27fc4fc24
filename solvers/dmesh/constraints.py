"""Clamp and mirror constraints of the dmesh sheet, and the prolongation u = u_bc + P q they define.

Paper, Part II, Sec. II (Eq. 1–2): the short edges x = ±L̃/2 are clamped — u_x = ±T̃L̃/2 (displacement
control) or u_x = ±a with one rigid-grip unknown a (load control), u_y = 0 (``clamp="clamped"``), ζ = 0
— and the long edges are free.  On the quarter [0, L̃/2] × [0, ½] the mirror lines add u_x = 0 on x = 0
and u_y = 0 on y = 0.  Dof k of vertex v is n_comp·v + k with components (u_x, u_y[, ζ]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from solvers.api import Scene

__all__ = ["ClampConstraints", "clamp_constraints", "prolongation"]

#: Coordinate tolerance (units of W) for vertices on a clamp or a mirror line.
TOL = 1e-9


@dataclass
class ClampConstraints:
    """``fixed``/``u_bc``: per dof (n_comp·n); ``grip_rows``/``grip_vals``: the u_x dofs of the clamps and
    their signs (+1 right, −1 left) in the grip column (load control; empty otherwise)."""

    fixed: np.ndarray
    u_bc: np.ndarray
    right: np.ndarray
    left: np.ndarray
    grip_rows: np.ndarray
    grip_vals: np.ndarray


def clamp_constraints(X: np.ndarray, scene: Scene, n_comp: int, quarter: bool) -> ClampConstraints:
    """The constraints of the module docstring on reference vertices ``X`` (n, 2).

    ``n_comp`` = 2 (planar: u_x, u_y) or 3 (with ζ, fixed on the clamps).  Full sheet with
    ``clamp="sliding"``: u_y is pinned at the clamp vertices on y = 0 (removes the rigid translation in y;
    u_y is odd in y by symmetry); on the quarter the mirror line y = 0 does that.
    """
    L, T = scene.L, scene.T
    n = X.shape[0]
    right = np.flatnonzero(np.abs(X[:, 0] - 0.5 * L) < TOL)
    left = np.zeros(0, np.int64) if quarter else np.flatnonzero(np.abs(X[:, 0] + 0.5 * L) < TOL)
    fixed = np.zeros(n_comp * n, dtype=bool)
    u_bc = np.zeros(n_comp * n)
    grip_rows: list[np.ndarray] = []
    grip_vals: list[np.ndarray] = []
    for verts, sign in ((right, 1.0), (left, -1.0)):
        if verts.size == 0:
            continue
        fixed[n_comp * verts] = True
        if n_comp == 3:
            fixed[n_comp * verts + 2] = True  # ζ = 0 at the clamps
        if scene.loading == "displacement":
            u_bc[n_comp * verts] = sign * 0.5 * T * L
        else:
            grip_rows.append(n_comp * verts)
            grip_vals.append(np.full(verts.size, sign))
        if scene.clamp == "clamped":
            fixed[n_comp * verts + 1] = True
        elif not quarter:
            fixed[n_comp * verts[np.abs(X[verts, 1]) < TOL] + 1] = True
    if quarter:
        fixed[n_comp * np.flatnonzero(np.abs(X[:, 0]) < TOL)] = True  # u_x odd in x
        fixed[n_comp * np.flatnonzero(np.abs(X[:, 1]) < TOL) + 1] = True  # u_y odd in y
    cat = lambda a: np.concatenate(a) if a else np.zeros(0)  # noqa: E731
    return ClampConstraints(fixed, u_bc, right, left, cat(grip_rows).astype(np.int64), cat(grip_vals))


def prolongation(c: ClampConstraints, load: bool, dof_vals: np.ndarray | None = None
                 ) -> tuple[sp.csr_matrix, np.ndarray]:
    """P (n_dofs, n_q) and the free dofs: one column per free dof (entry ``dof_vals`` of that dof, default
    1), and for load control a last column, the grip, with ``grip_vals`` on the clamps' u_x dofs."""
    free = np.flatnonzero(~c.fixed)
    rows = [free]
    cols = [np.arange(free.size)]
    vals = [np.ones(free.size) if dof_vals is None else dof_vals[free]]
    n_q = free.size
    if load:
        rows.append(c.grip_rows)
        cols.append(np.full(c.grip_rows.size, n_q))
        vals.append(c.grip_vals)
        n_q += 1
    P = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(c.fixed.size, n_q))
    return P, free
