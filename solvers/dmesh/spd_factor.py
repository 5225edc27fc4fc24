"""Sparse Cholesky factor of a symmetric positive definite matrix, its symbolic analysis reused.

The factor of the negative-curvature Newton method (:mod:`solvers.dmesh.nc_newton`, Eq. M1) and of the
wrinkled state's inertia certificate (:mod:`solvers.dmesh.wrinkled.certificate`): success of the
factorization is the test of positive definiteness.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["SPDFactor"]


class SPDFactor:
    """Sparse Cholesky of a symmetric positive definite matrix with a fixed pattern.

    CHOLMOD (optional scikit-sparse) with its symbolic analysis reused; SuperLU (scipy) otherwise.
    ``factor`` raises ``np.linalg.LinAlgError`` if the matrix is found not positive definite.
    """

    def __init__(self, strict: bool = False) -> None:
        # NOTE: CHOLMOD's default ("auto") mode picks a simplicial LDLᵀ for sparse enough matrices, and an
        # LDLᵀ of an indefinite matrix succeeds silently (scikit-sparse 0.4.16): ``strict`` forces the
        # supernodal LLᵀ, which raises on a matrix that is not positive definite.  The default keeps the
        # behaviour the tension-field state was measured with.
        self.strict = strict
        try:
            from sksparse.cholmod import analyze  # optional dependency, imported where needed

            self._analyze = analyze
            self.name = "cholmod"
        except Exception:  # pragma: no cover - depends on the environment
            self._analyze = None
            self.name = "superlu"
        self._symbolic = None
        self._key: tuple[int, int] | None = None

    def factor(self, A: sp.spmatrix) -> Callable[[np.ndarray], np.ndarray]:
        if sp.isspmatrix_csr(A) and A.has_sorted_indices:
            A = A.T  # symmetric: the transpose of a sorted CSR is a sorted CSC of the same matrix, no copy
        else:
            A = sp.csc_matrix(A)
            A.sort_indices()
        if self._analyze is not None:
            from sksparse.cholmod import CholmodNotPositiveDefiniteError

            key = (A.shape[0], A.nnz)
            if self._symbolic is None or self._key != key:
                self._symbolic = self._analyze(A, mode="supernodal") if self.strict else self._analyze(A)
                self._key = key
            try:
                f = self._symbolic.cholesky(A)
            except CholmodNotPositiveDefiniteError as exc:
                raise np.linalg.LinAlgError(str(exc)) from None
            return f
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
        if np.any(lu.U.diagonal() <= 0.0):
            raise np.linalg.LinAlgError("matrix is not positive definite")
        return lu.solve
