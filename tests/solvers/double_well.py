"""U = (q0² − 1)² + q1²: a known answer for the minimizers (minima (±1, 0), U = 0; a saddle at 0)."""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sp


def double_well() -> tuple[Callable, Callable, Callable]:
    """(U, ∇U, H) with H(q) = (K, K⁺): the Hessian and its positive part, as ``nc_newton_minimize`` takes."""

    def U(q: np.ndarray) -> float:
        return float((q[0] ** 2 - 1.0) ** 2 + q[1] ** 2)

    def g(q: np.ndarray) -> np.ndarray:
        return np.array([4.0 * q[0] * (q[0] ** 2 - 1.0), 2.0 * q[1]])

    def H(q: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        K = sp.csr_matrix(np.diag([12.0 * q[0] ** 2 - 4.0, 2.0]))
        Kp = sp.csr_matrix(np.diag([max(12.0 * q[0] ** 2 - 4.0, 0.0), 2.0]))
        return K, Kp

    return U, g, H
