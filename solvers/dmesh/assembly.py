"""Scatter of element (patch) matrices straight into a reduced system Aᵀ K A.

``A`` maps reduced unknowns to full dofs (3·vertex + component) with at most one nonzero per full dof —
true of every map the dmesh states use: constraints with a rigid-grip column
(:func:`solvers.dmesh.constraints.prolongation`), the quarter-to-full mirror expansion
(:func:`solvers.dmesh.symmetry.expansion_matrix`) and the symmetry-sector bases
(:func:`solvers.dmesh.symmetry.sector_bases`) and their products.  Then the reduced matrix is one
``np.bincount`` of the element entries (weights A_ka A_lb) into a pattern built once, like
:class:`solvers.dmesh.stretching_hessian.ReducedAssembler` (three-vertex elements), here for patches of any
size (the bending stencil's 6- to ~30-vertex patches).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["PatchAssembler"]


class PatchAssembler:
    """Reduced-system assembler for groups of patches.

    Parameters
    ----------
    patch_vertices : list of ndarray of int, shape (F_g, K_g)
        Vertices of each patch of group g (full-mesh numbering); element matrices have local dof
        3·slot + component.
    A : sparse matrix, shape (3 n_vertices, n_q)
        Full dofs → unknowns, at most one nonzero per row.
    """

    def __init__(self, patch_vertices: list[np.ndarray], A: sp.spmatrix) -> None:
        Ac = sp.csr_matrix(A)
        Ac.sum_duplicates()
        n_full, n_q = Ac.shape
        counts = np.diff(Ac.indptr)
        if np.any(counts > 1):
            raise ValueError("each full dof may map to at most one unknown")
        red = np.full(n_full, -1, dtype=np.int64)
        val = np.zeros(n_full)
        has = counts == 1
        red[has] = Ac.indices[Ac.indptr[:-1][has]]
        val[has] = Ac.data[Ac.indptr[:-1][has]]
        keys, weights, valids = [], [], []
        for pv in patch_vertices:
            F, K = pv.shape
            dofs = (3 * pv[:, :, None] + np.arange(3)[None, None, :]).reshape(F, 3 * K)
            ra, rb = red[dofs][:, :, None], red[dofs][:, None, :]
            valid = ((ra >= 0) & (rb >= 0)).ravel()
            keys.append((np.broadcast_to(ra, (F, 3 * K, 3 * K)) * n_q + rb).ravel()[valid])
            weights.append((val[dofs][:, :, None] * val[dofs][:, None, :]).ravel()[valid])
            valids.append(valid)
        uniq, inv = np.unique(np.concatenate(keys), return_inverse=True)
        rows = uniq // n_q
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n_q))]).astype(np.int64)
        self.indices = (uniq % n_q).astype(np.int64)
        self.target = inv.astype(np.int64)
        self.weight = np.concatenate(weights)
        self.valid = valids
        self.shape = (n_q, n_q)

    def assemble(self, mats: list[np.ndarray]) -> sp.csr_matrix:
        """Aᵀ K A from the element matrices of each group, shapes (F_g, 3K_g, 3K_g), in constructor order."""
        w = np.concatenate([m.reshape(-1)[v] for m, v in zip(mats, self.valid)]) * self.weight
        data = np.bincount(self.target, weights=w, minlength=self.indices.size)
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape)
