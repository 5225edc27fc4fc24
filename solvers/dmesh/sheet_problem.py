r"""The zero-bending problem on a triangulated sheet: unknowns, constraints, enthalpy and its derivatives.

U(q) = E_s(u_bc + P q) − 2 T W a (load control) or E_s (displacement control), E_s the Green–Lagrange
stretching energy (:mod:`solvers.dmesh.stretching`, Eq. S1), q the free vertex dofs of (u_x, u_y, ζ)
and the rigid-grip unknown a.  :func:`build_tension_field_problem` poses it on the full sheet,
:func:`build_quarter_problem` on the mirror-symmetric subspace S1(p_x, p_y) of the quarter mesh (see
:mod:`solvers.dmesh.tension_field`); :func:`expand_quarter` maps a quarter state back to the sheet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from solvers.api import Scene
from solvers.dmesh.constraints import TOL, clamp_constraints, prolongation
from solvers.dmesh.stretching import (
    ReferenceTriangles,
    reference_triangles,
    stretching_energy,
    stretching_gradient,
)
from solvers.dmesh.symmetry import expand_quarter
from solvers.dmesh.stretching_hessian import ReducedAssembler, element_hessians

__all__ = ["Y_MODULUS", "TensionFieldProblem", "build_tension_field_problem", "build_quarter_problem",
           "expand_quarter"]

Y_MODULUS = 1.0


@dataclass(frozen=True)
class TensionFieldProblem:
    """3D problem on the full sheet: unknowns q = (free dofs of (u_x, u_y, ζ), [grip a]); u = u_bc + P q.

    Attributes
    ----------
    ref : ReferenceTriangles
    P : csr_matrix, shape (3n, n_q)
        Prolongation (dof = 3·vertex + component); the grip column has ±1 on the clamp u_x dofs.
    u_bc : ndarray, shape (3n,)
        Prescribed displacements (clamp u_x for displacement control).
    work_rate : float
        ∂Work/∂a = 2 T W for load control, 0 otherwise.
    mass : ndarray, shape (n_q,)
        Lumped reference area of each unknown (sum over the clamp for the grip).
    right_clamp, left_clamp : ndarray of int
    assembler : ReducedAssembler
        Scatters element Hessians straight into Pᵀ K P.
    multiplicity : float
        Copies of ``ref`` that make up the sheet: 1 (full mesh) or 4 (quarter, :func:`build_quarter_problem`).
    dof_scale : ndarray or None
        q = dof_scale · u on the free dofs (None: 1), the √n_v scaling of :func:`build_quarter_problem`.
    """

    ref: ReferenceTriangles
    L: float
    nu: float
    T: float
    loading: str
    clamp: str
    P: sp.csr_matrix
    PT: sp.csr_matrix
    u_bc: np.ndarray
    free: np.ndarray
    work_rate: float
    mass: np.ndarray
    right_clamp: np.ndarray
    left_clamp: np.ndarray
    assembler: ReducedAssembler
    multiplicity: float = 1.0
    dof_scale: np.ndarray | None = None

    @property
    def n_unknowns(self) -> int:
        return int(self.P.shape[1])

    def displacement(self, q: np.ndarray) -> np.ndarray:
        """Vertex displacements (n, 3) = (u_x, u_y, ζ)."""
        return (self.u_bc + self.P @ q).reshape(-1, 3)

    def unknowns(self, u: np.ndarray) -> np.ndarray:
        """q from a displacement (n, 3) satisfying the constraints (inverse of :meth:`displacement`)."""
        flat = np.asarray(u, float).ravel()
        q = flat[self.free] if self.dof_scale is None else flat[self.free] * self.dof_scale
        if self.loading == "load":
            q = np.append(q, flat[3 * self.right_clamp[0]])
        return q

    def grip(self, q: np.ndarray) -> float:
        return float(q[-1]) if self.loading == "load" else 0.5 * self.T * self.L

    def enthalpy(self, q: np.ndarray) -> float:
        """U = E_s − 2TW a (load) or E_s (displacement), units of Y W²."""
        e = self.multiplicity * stretching_energy(self.ref, self.displacement(q), Y_MODULUS, self.nu)
        return e - self.work_rate * q[-1] if self.loading == "load" else e

    def gradient(self, q: np.ndarray) -> np.ndarray:
        g = self.PT @ stretching_gradient(self.ref, self.displacement(q), Y_MODULUS, self.nu).ravel()
        if self.multiplicity != 1.0:
            g *= self.multiplicity
        if self.loading == "load":
            g[-1] -= self.work_rate
        return g

    def hessians(self, q: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """(K, K⁺) restricted to the unknowns (Eq. H1, H2 of :mod:`solvers.dmesh.stretching_hessian`)."""
        Ke, Kpe = element_hessians(self.ref, self.displacement(q), Y_MODULUS, self.nu)
        if self.multiplicity != 1.0:
            Ke *= self.multiplicity
            Kpe *= self.multiplicity
        return self.assembler.assemble(Ke), self.assembler.assemble(Kpe)

    def reaction_tension(self, q: np.ndarray) -> float:
        """Clamp reaction per unit reference width, averaged over both clamps (nominal stress)."""
        g = stretching_gradient(self.ref, self.displacement(q), Y_MODULUS, self.nu)
        return float(0.5 * (g[self.right_clamp, 0].sum() - g[self.left_clamp, 0].sum()))


def build_tension_field_problem(points: np.ndarray, triangles: np.ndarray, scene: Scene
                                ) -> TensionFieldProblem:
    """Constraints on the full-sheet mesh (see module docstring).  ``clamp="sliding"``: u_y is free on the
    clamps except at their midpoint vertex (y = 0), which removes the rigid translation in y."""
    ref = reference_triangles(points, triangles)
    n = ref.n_vertices
    X = ref.points
    L, T = scene.L, scene.T
    c = clamp_constraints(X, scene, 3, quarter=False)
    right, left, u_bc = c.right, c.left, c.u_bc
    P, free = prolongation(c, scene.loading == "load")
    vmass = np.bincount(ref.triangles.ravel(), weights=np.repeat(ref.area / 3.0, 3), minlength=n)
    mass = P.multiply(P).T @ np.repeat(vmass, 3)  # diagonal of Pᵀ M P (M lumped; one nonzero per row of P)
    return TensionFieldProblem(
        ref=ref, L=L, nu=scene.nu, T=T, loading=scene.loading, clamp=scene.clamp, P=P, PT=P.T.tocsr(),
        u_bc=u_bc, free=free, work_rate=2.0 * T if scene.loading == "load" else 0.0, mass=np.asarray(mass),
        right_clamp=right, left_clamp=left, assembler=ReducedAssembler(ref.triangles, P),
    )


def build_quarter_problem(
    points: np.ndarray, triangles: np.ndarray, scene: Scene, zeta_parity: tuple[int, int] = (1, 1)
) -> TensionFieldProblem:
    """The full-sheet problem restricted to the mirror-symmetric subspace, on the quarter mesh.

    ``points, triangles``: the quarter mesh of [0, L̃/2] × [0, ½] whose :func:`mirror_quarter` image is the
    full mesh.  The symmetric subspace (S1 of the module docstring) is u_x odd in x and even in y, u_y even
    in x and odd in y, ζ with parity ``zeta_parity = (p_x, p_y)`` (+1 even, −1 odd).  On the mirror lines
    that fixes u_x = 0 (x = 0), u_y = 0 (y = 0) and ζ = 0 where its parity is odd.

    NOTE: the unknowns are scaled, q_k = √n_v · u_k (n_v = 4, 2, 1 images of vertex v in the full mesh),
    so that on the subspace the Euclidean norm of ∇_q U equals the full-sheet ‖∇U‖₂ and the lumped mass
    equals the full vertex area: the gradient criterion and κ mean exactly what they mean for the full
    solve.  U = 4 E_s(quarter) − 2TW a is the full-sheet enthalpy (``multiplicity`` = 4).
    """
    ref = reference_triangles(points, triangles)
    n = ref.n_vertices
    X = ref.points
    L, T = scene.L, scene.T
    if X[:, 0].min() < -TOL or X[:, 1].min() < -TOL:
        raise ValueError("build_quarter_problem needs the quarter mesh x ≥ 0, y ≥ 0")
    c = clamp_constraints(X, scene, 3, quarter=True)
    right, u_bc = c.right, c.u_bc
    on_x = np.abs(X[:, 0]) < TOL
    on_y = np.abs(X[:, 1]) < TOL
    if zeta_parity[0] < 0:
        c.fixed[3 * np.flatnonzero(on_x) + 2] = True
    if zeta_parity[1] < 0:
        c.fixed[3 * np.flatnonzero(on_y) + 2] = True
    n_images = (np.where(on_x, 1, 2) * np.where(on_y, 1, 2)).astype(float)
    # one grip unknown, no images: its entries stay 1 (grip_vals)
    P, free = prolongation(c, scene.loading == "load", 1.0 / np.sqrt(np.repeat(n_images, 3)))
    scale = np.sqrt(n_images[free // 3])
    multiplicity = 4.0
    vmass = np.bincount(ref.triangles.ravel(), weights=np.repeat(ref.area / 3.0, 3), minlength=n)
    mass = multiplicity * (P.multiply(P).T @ np.repeat(vmass, 3))
    return TensionFieldProblem(
        ref=ref, L=L, nu=scene.nu, T=T, loading=scene.loading, clamp=scene.clamp, P=P, PT=P.T.tocsr(),
        u_bc=u_bc, free=free, work_rate=2.0 * T if scene.loading == "load" else 0.0, mass=np.asarray(mass),
        right_clamp=right, left_clamp=np.zeros(0, np.int64), assembler=ReducedAssembler(ref.triangles, P),
        multiplicity=multiplicity, dof_scale=scale,
    )

