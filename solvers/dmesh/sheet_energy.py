r"""Energy of the 3D sheet with bending on a linear subspace of displacements: U(q) = E_s + E_b − Work.

Model (Xin & Davidovitch, Part II, Sec. II, Eq. 1–3 and Sec. III): the Hookean sheet with stretching
modulus Y and bending modulus B = ε T W² (units Y W², W = 1: ``Scene.bending_modulus``),

    U = E_s[u] + E_b[u] − 2 T W a,                                                          (U1)

E_s the discrete Green–Lagrange stretching energy (:mod:`solvers.dmesh.stretching`, Eq. S1), E_b the
discrete Kirchhoff bending energy (:mod:`solvers.dmesh.bending`, Eq. B1–B2) and a the rigid-grip
displacement (load control; the work term is absent for displacement control).

The displacement is an affine function of the unknowns, u = c + A q (flat dofs 3·vertex + component), with
A one nonzero per full dof: constraints and grip, composed with the mirror expansion of a symmetric
subspace or a symmetry-sector basis (:mod:`solvers.dmesh.symmetry`).  On a mirror-symmetric mesh and a
state in S1 (or a perturbation in one sector of S1's Hessian) every term of E_s and E_b on a triangle equals
the one on its three mirror images, so the energy (and its Hessian restricted to one sector) is exactly
``multiplicity`` × the sum over the quarter's triangles only (``faces``): the cost is a quarter's, the
answer the full sheet's.  (Checked against the full-sheet energy in tests/solvers/dmesh/test_wrinkled.py.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from solvers.dmesh.assembly import PatchAssembler
from solvers.dmesh.bending import (
    BendingStencil,
    bending_element_hessians,
    bending_energy,
    bending_gradient,
    restrict_stencil,
)
from solvers.dmesh.stretching import (
    ReferenceTriangles,
    reference_triangles,
    stretching_energy,
    stretching_gradient,
)
from solvers.dmesh.tension_field.hessian import ReducedAssembler, element_hessians

__all__ = ["SheetEnergy", "sheet_energy"]

Y_MODULUS = 1.0


@dataclass
class SheetEnergy:
    """U(q) of Eq. (U1) with u = c + A q.

    Attributes
    ----------
    ref : ReferenceTriangles
        The triangles summed (full-mesh vertex numbering), e.g. the quarter's.
    stencil : BendingStencil
        The bending patches of those triangles.
    A : csr_matrix, shape (3 n_vertices, n_q)
    c : ndarray, shape (3 n_vertices,)
    nu, B : float
        Poisson ratio and bending modulus (Y W²).
    multiplicity : float
        Copies of the summed triangles that make up the sheet (4: quarter faces of a symmetric state).
    work_rate : float
        ∂Work/∂q[-1] = 2 T W for load control (the grip is the last unknown), 0 otherwise.
    """

    ref: ReferenceTriangles
    stencil: BendingStencil
    A: sp.csr_matrix
    AT: sp.csr_matrix
    c: np.ndarray
    nu: float
    B: float
    multiplicity: float
    work_rate: float
    s_asm: ReducedAssembler
    b_asm: PatchAssembler

    @property
    def n_unknowns(self) -> int:
        return int(self.A.shape[1])

    def displacement(self, q: np.ndarray) -> np.ndarray:
        """Full-mesh vertex displacements (n, 3) = (u_x, u_y, ζ)."""
        return (self.c + self.A @ q).reshape(-1, 3)

    def parts(self, q: np.ndarray) -> tuple[float, float]:
        """(E_s, E_b) of the whole sheet, units of Y W²."""
        u = self.displacement(q)
        m = self.multiplicity
        return (m * stretching_energy(self.ref, u, Y_MODULUS, self.nu),
                m * bending_energy(self.stencil, u, self.B, self.nu))

    def energy(self, q: np.ndarray) -> float:
        es, eb = self.parts(q)
        return es + eb - (self.work_rate * float(q[-1]) if self.work_rate else 0.0)

    def gradient(self, q: np.ndarray) -> np.ndarray:
        u = self.displacement(q)
        gf = (stretching_gradient(self.ref, u, Y_MODULUS, self.nu)
              + bending_gradient(self.stencil, u, self.B, self.nu))
        g = self.multiplicity * (self.AT @ gf.ravel())
        if self.work_rate:
            g[-1] -= self.work_rate
        return g

    def hessians(self, q: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """(K_s, K_s⁺, K_b): the exact stretching Hessian (Eq. H1 of
        :mod:`solvers.dmesh.tension_field.hessian`), its tension-field (compression-clamped, PSD) part (H2),
        and the bending Hessian, all in the unknowns."""
        u = self.displacement(q)
        m = self.multiplicity
        Ke, Kpe = element_hessians(self.ref, u, Y_MODULUS, self.nu)
        Hb = [0.5 * (H + H.transpose(0, 2, 1))
              for _, H in bending_element_hessians(self.stencil, u, self.B, self.nu, method="own")]
        Kb = self.b_asm.assemble(Hb)
        return m * self.s_asm.assemble(Ke), m * self.s_asm.assemble(Kpe), m * Kb


def sheet_energy(points: np.ndarray, triangles: np.ndarray, faces: np.ndarray, stencil: BendingStencil,
                 A: sp.spmatrix, c: np.ndarray, nu: float, B: float, multiplicity: float, work_rate: float
                 ) -> SheetEnergy:
    """Build :class:`SheetEnergy` summing over ``faces`` of the mesh (points, triangles) whose full
    bending stencil is ``stencil``."""
    faces = np.asarray(faces, np.int64)
    ref = reference_triangles(points, triangles[faces])
    st = restrict_stencil(stencil, faces)
    A = sp.csr_matrix(A)
    return SheetEnergy(ref=ref, stencil=st, A=A, AT=A.T.tocsr(), c=np.asarray(c, float).ravel(), nu=float(nu),
                       B=float(B), multiplicity=float(multiplicity), work_rate=float(work_rate),
                       s_asm=ReducedAssembler(ref.triangles, A),
                       b_asm=PatchAssembler([g.vertices for g in st.groups], A))
