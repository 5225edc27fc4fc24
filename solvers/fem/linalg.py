"""Sparse symmetric linear algebra shared by the fem states: SPD solves, positive-definiteness tests,
inertia counts and a condition estimate.

* ``SPDSolver``: K d = g for symmetric positive definite K.  CHOLMOD (optional ``scikit-sparse``) when it
  is installed, reusing its symbolic analysis while the sparsity pattern is unchanged; otherwise SciPy's
  SuperLU (``splu``) with the symmetric ``MMD_AT_PLUS_A`` ordering that the README names (measured
  fastest of the SciPy options, benchmarks/RESULTS_planar_fem.md).
* ``SPDSolver.factor``: a reusable factor, or ``None`` when K is not positive definite (Cholesky exists
  iff K is SPD; the SuperLU path decides it from the signs of diag(U) of an LDLᵀ with diagonal pivoting,
  Sylvester's law of inertia, as ``solvers.fem.eigen.inertia``).
* ``condition_estimate``: κ₁(K) ≈ ‖K‖₁ · est ‖K⁻¹‖₁ (Hager–Higham ``onenormest`` with the factor).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from solvers.fem.eigen import inertia

__all__ = ["SPDSolver", "Factor", "condition_estimate", "inertia", "has_cholmod"]

#: A factor: a function b ↦ K⁻¹ b (b of shape (n,) or (n, k)).
Factor = Callable[[np.ndarray], np.ndarray]


def has_cholmod() -> bool:
    """Whether scikit-sparse's CHOLMOD can be imported (an optional dependency)."""
    try:
        import sksparse.cholmod  # noqa: F401
    except ImportError:  # pragma: no cover - depends on the environment
        return False
    return True


class SPDSolver:
    """Factor and solve sparse SPD systems; CHOLMOD when installed (``method="auto"``), else SuperLU.

    Parameters
    ----------
    method : {"auto", "cholmod", "splu"}
        ``"auto"``: CHOLMOD if scikit-sparse is importable, otherwise SuperLU/MMD_AT_PLUS_A.
    """

    def __init__(self, method: str = "auto") -> None:
        if method not in ("auto", "cholmod", "splu"):
            raise ValueError(f"method must be 'auto', 'cholmod' or 'splu', got {method!r}")
        self._analyze: Any = None
        if method in ("auto", "cholmod"):
            try:
                from sksparse.cholmod import analyze  # optional dependency, imported where needed

                self._analyze = analyze
            except ImportError:  # pragma: no cover - depends on the environment
                if method == "cholmod":
                    raise
        self.method = "cholmod" if self._analyze is not None else "splu"
        self._symbolic: Any = None
        self._key: tuple[int, int] | None = None
        #: Counters (load-independent cost): symbolic analyses, numeric factorizations tried, failed.
        self.analyses = 0
        self.factorizations = 0
        self.failed = 0

    def factor(self, K: sp.spmatrix) -> Factor | None:
        """A solve function for K, or ``None`` if K is not (numerically) positive definite."""
        K = sp.csc_matrix(K)
        K.sort_indices()
        if self._analyze is not None:
            from sksparse.cholmod import CholmodNotPositiveDefiniteError

            key = (K.shape[0], K.nnz)
            if self._symbolic is None or self._key != key:
                self._symbolic, self._key = self._analyze(K), key
                self.analyses += 1
            self.factorizations += 1
            try:
                return self._symbolic.cholesky(K)
            except CholmodNotPositiveDefiniteError:
                self.failed += 1
                return None
        self.factorizations += 1
        try:
            lu = spla.splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           options=dict(SymmetricMode=True))
        except RuntimeError:  # exactly singular pivot
            self.failed += 1
            return None
        d = lu.U.diagonal()
        if not np.array_equal(lu.perm_r, lu.perm_c) or np.any(d <= 0.0):
            self.failed += 1
            return None
        return lu.solve

    def solve(self, K: sp.spmatrix, g: np.ndarray) -> np.ndarray:
        """K⁻¹ g; raises ``RuntimeError`` when K is not positive definite."""
        f = self.factor(K)
        if f is None:
            raise RuntimeError("matrix not positive definite")
        return f(g)


def condition_estimate(K: sp.spmatrix, solve: Factor) -> float:
    """1-norm condition number estimate κ₁(K) = ‖K‖₁ ‖K⁻¹‖₁ (``scipy.sparse.linalg.onenormest``)."""
    n = K.shape[0]
    K = sp.csr_matrix(K)
    op = spla.LinearOperator((n, n), matvec=lambda b: solve(np.asarray(b, float).ravel()),
                             rmatvec=lambda b: solve(np.asarray(b, float).ravel()), dtype=float)
    norm_K = float(abs(K).sum(axis=0).max())
    return norm_K * float(spla.onenormest(op))
