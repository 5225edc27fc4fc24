"""The discrete relaxed-membrane problem: the tension-field enthalpy on a P2 vector basis.

Model (Xin & Davidovitch, Part II, Sec. II.B–C, Eq. 8; Sec. IV).  With the Pipkin-relaxed plane-stress
density w of ``solvers.fem.relaxed`` (or its smoothed version, or plain Hooke), the discrete enthalpy is

    U(q) = Σ_qp w(γ(u)) dx − fᵀq,        u = P q + u0,

on a P2 vector basis with quadrature of order 4: q are the reduced unknowns (free DOFs and rigid-grip
displacements, ``ribbon.ribbon_constraints``), u0 the prescribed lift and f the load (the work
conjugate of q).  Gradient and generalized Hessian are assembled by quadrature; the regime (taut /
wrinkled / slack) is classified per quadrature point.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from solvers.fem import relaxed
from solvers.fem.linalg import SPDSolver

__all__ = ["RelaxedProblem", "hooke_solution"]


@dataclass
class RelaxedProblem:
    """Discrete enthalpy U(q) = Σ_qp w(γ(u)) dx − fᵀq, u = P q + u0, on a P2 vector basis.

    Attributes
    ----------
    basis : skfem.Basis
        P2 vector basis (N DOFs) with quadrature of order 4.
    nu, Y : float
        Poisson ratio and stretching modulus.
    P : scipy.sparse matrix, shape (N, n)
        Prolongation from the n reduced unknowns (free DOFs and rigid-grip displacements) to all DOFs.
    u0 : ndarray, shape (N,)
        Prescribed (lifted) displacement.
    f : ndarray, shape (n,)
        Reduced external load (work conjugate of q).
    material : {"relaxed", "hooke"}
        Relaxed (tension-field) or plain Hookean density.
    smoothing : float
        Width h (a strain) of the smoothed relaxed density ``relaxed.smoothed_energy`` used instead of
        the exact one when h > 0 (continuation only; h = 0: the exact relaxed density).
    """

    basis: Any
    nu: float
    Y: float
    P: sp.csr_matrix
    u0: np.ndarray
    f: np.ndarray
    material: str = "relaxed"
    smoothing: float = 0.0
    B: np.ndarray = field(init=False, repr=False)  # (nb, 3, ne, nq) engineering strain of each basis fn
    dx: np.ndarray = field(init=False, repr=False)  # (ne, nq) quadrature weights × Jacobians
    PT: sp.csr_matrix = field(init=False, repr=False)  # Pᵀ

    def __post_init__(self) -> None:
        g = np.array([phi[0].grad for phi in self.basis.basis])  # (nb, 2, 2, ne, nq): ∂u_i/∂x_j
        self.B = np.stack([g[:, 0, 0], g[:, 1, 1], g[:, 0, 1] + g[:, 1, 0]], axis=1)  # (nb, 3, ne, nq)
        self.dx = np.asarray(self.basis.dx)
        self.PT = self.P.T.tocsr()

    # -- fields
    def full(self, q: np.ndarray) -> np.ndarray:
        """All DOFs u = P q + u0, shape (N,)."""
        return self.P @ q + self.u0

    def strain(self, u: np.ndarray) -> np.ndarray:
        """Engineering strain at the quadrature points, shape (3, ne, nq)."""
        ul = u[self.basis.element_dofs]  # (nb, ne)
        return np.einsum("aieq,ae->ieq", self.B, ul)

    def _w(self, gam: np.ndarray) -> np.ndarray:
        if self.material == "hooke":
            return relaxed.hooke_energy(gam, self.nu, self.Y)
        if self.smoothing > 0.0:
            return relaxed.smoothed_energy(gam, self.nu, self.smoothing, self.Y)
        return relaxed.energy(gam, self.nu, self.Y)

    def _sigma(self, gam: np.ndarray) -> np.ndarray:
        if self.material == "hooke":
            return relaxed.hooke_stress(gam, self.nu, self.Y)
        if self.smoothing > 0.0:
            return relaxed.smoothed_stress(gam, self.nu, self.smoothing, self.Y)
        return relaxed.stress(gam, self.nu, self.Y)

    # -- energy and derivatives
    def elastic_energy(self, q: np.ndarray) -> float:
        """E = Σ_qp w dx."""
        return float(np.sum(self._w(self.strain(self.full(q))) * self.dx))

    def enthalpy(self, q: np.ndarray) -> float:
        """U = E − fᵀq."""
        return self.elastic_energy(q) - float(self.f @ q)

    def internal_force(self, u: np.ndarray) -> np.ndarray:
        """Full-DOF internal force ∂E/∂u, shape (N,)."""
        sig = self._sigma(self.strain(u))
        fl = np.einsum("aieq,ieq,eq->ae", self.B, sig, self.dx)
        return np.bincount(self.basis.element_dofs.ravel(), fl.ravel(), minlength=self.basis.N)

    def gradient(self, q: np.ndarray) -> np.ndarray:
        """Reduced gradient ∂U/∂q = Pᵀ ∂E/∂u − f, shape (n,)."""
        return self.PT @ self.internal_force(self.full(q)) - self.f

    def hessian(self, q: np.ndarray, regularization: float = 0.0, blend: float = 0.0) -> sp.csr_matrix:
        """Reduced generalized Hessian Pᵀ K P (+ δ Hooke at non-taut quadrature points), sparse (n, n)."""
        gam = self.strain(self.full(q))
        if self.material == "hooke":
            D = relaxed.hooke_tangent(gam, self.nu, self.Y)
        else:
            if self.smoothing > 0.0:
                D = relaxed.smoothed_tangent(gam, self.nu, self.smoothing, self.Y)
            else:
                D = relaxed.tangent(gam, self.nu, self.Y, blend)
            if regularization > 0.0:
                soft = relaxed.classify(gam, self.nu) != relaxed.TAUT
                D = D + regularization * soft * relaxed.hooke_tangent(gam, self.nu, self.Y)
        DB = np.einsum("ijeq,bjeq,eq->bieq", D, self.B, self.dx)
        Kl = np.einsum("aieq,bieq->abe", self.B, DB)
        ed = self.basis.element_dofs
        nb = ed.shape[0]
        rows = np.broadcast_to(ed[:, None, :], (nb, nb, ed.shape[1])).ravel()
        cols = np.broadcast_to(ed[None, :, :], (nb, nb, ed.shape[1])).ravel()
        K = sp.coo_matrix((Kl.ravel(), (rows, cols)), shape=(self.basis.N, self.basis.N)).tocsr()
        return (self.PT @ K @ self.P).tocsc()

    def with_material(self, material: str, smoothing: float = 0.0) -> RelaxedProblem:
        """The same discrete problem with another density (``smoothing``: see the class docstring)."""
        # NOTE: a shallow copy, not dataclasses.replace, so that B, dx and Pᵀ are shared, not rebuilt.
        new = copy.copy(self)
        new.material, new.smoothing = material, float(smoothing)
        return new


def hooke_solution(problem: RelaxedProblem) -> np.ndarray:
    """Planar (Hookean) minimizer: one exact Newton step of the quadratic Hookean enthalpy from 0."""
    hooke = problem.with_material("hooke")
    q = np.zeros(problem.f.size)
    return -SPDSolver().solve(hooke.hessian(q), hooke.gradient(q))

