"""Boundary conditions of the ribbon in reduced unknowns: clamps, mirror conditions, rigid grips.

Model (Xin & Davidovitch, Part II, Sec. II, Eqs. 1–2; ``solvers.api``).  The short edges x = ±L̃/2 are
clamped (u_y = 0) or, for verification, sliding (u_y free); they are pulled by a prescribed displacement
u_x(±L̃/2) = ±T̃L̃/2 ("displacement") or by rigid grips u_x(±L̃/2) = ±a, a one unknown loaded by a force T
per unit width ("load": Work = 2 T W a).  The long edges are free.  On the quadrant [0, L̃/2] × [0, ½]
the mirror conditions u_x = 0 on x = 0 and u_y = 0 on y = 0 hold (u_x odd in x, u_y odd in y), one clamp
remains and a quarter of the work.

All DOFs are u = P q + u0: the columns of P are the free DOFs plus, under load, one grip column equal to
±1 on every clamp u_x DOF (``grip_prolongation``, shared by the planar and tension-field states).
NOTE: the planar state selects its clamp and mirror DOFs through skfem's ``get_dofs`` (that order of the
clamp DOFs fixes the summation order of its reaction force), the tension-field state by coordinates
(``ribbon_constraints``); both give the same sets on the ribbon meshes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementTriP2, ElementVector, MeshTri

from solvers.api import Scene
from solvers.fem.relaxed_problem import RelaxedProblem

__all__ = ["grip_prolongation", "ribbon_constraints", "relaxed_ribbon_problem"]


def grip_prolongation(n_dofs: int, free: np.ndarray, grip_dofs: np.ndarray | None = None,
                      grip_signs: np.ndarray | None = None) -> sp.csr_matrix:
    """P, shape (n_dofs, free.size [+ 1]): unit columns for the free DOFs, then the rigid-grip column.

    Parameters
    ----------
    n_dofs : int
        Number of DOFs N.
    free : ndarray of int, shape (n_free,)
        Free DOFs, in the order of their reduced unknowns.
    grip_dofs, grip_signs : ndarray, shape (m,), optional
        Clamp u_x DOFs moved by the grip and their signs (+1 right clamp, −1 left); none: no grip column.
    """
    n_free = free.size
    rows, cols, vals = [free], [np.arange(n_free)], [np.ones(n_free)]
    n_cols = n_free
    if grip_dofs is not None:
        rows.append(grip_dofs)
        cols.append(np.full(grip_dofs.size, n_free))
        vals.append(np.asarray(grip_signs, dtype=float))
        n_cols += 1
    return sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_dofs, n_cols)
    ).tocsr()


def ribbon_constraints(
    scene: Scene, basis: Any, quarter: bool = False
) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray, dict[str, Any]]:
    """(P, u0, f, info) of the ribbon on a vector ``basis``: clamps at x = ±L̃/2, load or displacement.

    ``quarter``: the basis is on the quadrant [0, L̃/2] × [0, ½], with the mirror conditions, one clamp,
    and a quarter of the work (Work/4 = ½ T W a).  ``f`` is the reduced load (the work conjugate of q);
    ``info``: "right_x" (u_x DOFs of the right clamp), "clamp_dofs" (fixed clamp DOFs), "n_free",
    "comp" (component of each DOF: 0 u_x, 1 u_y), "quarter".
    """
    N = basis.N
    ix, iy = basis.split_indices()
    xd = basis.doflocs[0]
    half = scene.L / 2.0
    tol = 1e-9 * scene.L
    right = np.abs(xd - half) < tol
    left = np.abs(xd + half) < tol
    comp = np.zeros(N, dtype=int)
    comp[iy] = 1
    clamp = right | left
    fixed = np.zeros(N, dtype=bool)
    u0 = np.zeros(N)
    if quarter:
        fixed |= (np.abs(xd) < tol) & (comp == 0)
        fixed |= (np.abs(basis.doflocs[1]) < tol) & (comp == 1)
    if scene.clamp == "clamped":
        fixed |= clamp & (comp == 1)
    elif not quarter:
        # sliding grips: u_y free; pin u_y at the centre DOF to remove the rigid y-translation
        # (u_y(0, 0) = 0 by the y → −y symmetry of the problem).
        centre = np.flatnonzero(comp == 1)[np.argmin(np.hypot(*basis.doflocs[:, comp == 1]))]
        fixed[centre] = True
    xdofs = clamp & (comp == 0)
    fixed |= xdofs
    if scene.loading == "displacement":
        u0[right & (comp == 0)] = scene.T * half
        u0[left & (comp == 0)] = -scene.T * half
    free = np.flatnonzero(~fixed)
    n_free = free.size
    f = np.zeros(n_free + (1 if scene.loading == "load" else 0))
    grip_dofs = grip_signs = None
    if scene.loading == "load":
        rd = np.flatnonzero(right & (comp == 0))
        ld = np.flatnonzero(left & (comp == 0))
        grip_dofs = np.concatenate([rd, ld])
        grip_signs = np.concatenate([np.ones(rd.size), -np.ones(ld.size)])
        # Work = 2 T W a (Eq. 2 with the symmetric grip u_x(±L/2) = ±a; W = 1); the quarter holds ¼ of it
        f[n_free] = (0.5 if quarter else 2.0) * scene.T
    P = grip_prolongation(N, free, grip_dofs, grip_signs)
    info = {"right_x": np.flatnonzero(right & (comp == 0)), "clamp_dofs": np.flatnonzero(fixed & clamp),
            "n_free": n_free, "comp": comp, "quarter": quarter}
    return P, u0, f, info


def relaxed_ribbon_problem(scene: Scene, mesh: MeshTri,
                           quarter: bool = False) -> tuple[RelaxedProblem, dict[str, Any]]:
    """The relaxed problem of the ribbon on ``mesh`` (P2, quadrature order 4) and its ``info``."""
    basis = Basis(mesh, ElementVector(ElementTriP2()), intorder=4)
    P, u0, f, info = ribbon_constraints(scene, basis, quarter)
    return RelaxedProblem(basis=basis, nu=scene.nu, Y=1.0, P=P, u0=u0, f=f), info
