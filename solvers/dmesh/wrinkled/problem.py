r"""One parity class of the wrinkled problem: the quarter (S1) or half (x-mirror) subspace and U on it.

U = E_s + E_b − 2TWa (:mod:`solvers.dmesh.sheet_energy`, Eq. U1) restricted to the mirror-symmetric
subspace S1(p_x, p_y) of the quarter mesh (:class:`WrinkledProblem`), or to the x-mirror-symmetric
subspace of the full sheet (:class:`HalfProblem`, where no y-symmetry is imposed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from solvers.api import Scene
from solvers.dmesh.bending import bending_stencil
from solvers.dmesh.mesh import mirror_quarter, mirror_quarter_sources
from solvers.dmesh.sheet_energy import SheetEnergy, sheet_energy
from solvers.dmesh.symmetry import expansion_matrix, x_mirror_basis
from solvers.dmesh.sheet_problem import (
    TensionFieldProblem,
    build_quarter_problem,
    build_tension_field_problem,
)

__all__ = ["WrinkledProblem", "build_wrinkled_problem", "HalfProblem", "build_half_problem"]


@dataclass
class WrinkledProblem:
    """One parity class on one mesh: the quarter problem (constraints, grip, mass) and U on S1.

    ``quarter`` holds the constraints and unknowns (q = scaled free quarter dofs, [grip]); ``energy`` the
    full-sheet enthalpy U(q) evaluated on the quarter's triangles of the full mesh.
    """

    scene: Scene
    parity: tuple[int, int]
    quarter: TensionFieldProblem
    energy: SheetEnergy
    points: np.ndarray
    triangles: np.ndarray
    source: np.ndarray
    flip_x: np.ndarray
    flip_y: np.ndarray
    n_quarter_vertices: int

    def hessians(self, q: np.ndarray, mode: str = "exact") -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """(K, K_mod): K = K_s + K_b exact; K_mod = K ("exact") or K_s⁺ + K_b ("tension_field")."""
        if mode == "exact":  # one cached pattern, no tension-field part (SheetEnergy.exact_hessian)
            K = self.energy.exact_hessian(q)
            return K, K
        Ks, Ksp, Kb = self.energy.hessians(q)
        K = (Ks + Kb).tocsr()
        return K, (K if mode == "exact" else (Ksp + Kb).tocsr())


def build_wrinkled_problem(pq: np.ndarray, tq: np.ndarray, scene: Scene, parity: tuple[int, int],
                           stencil: Any = None) -> WrinkledProblem:
    """The problem of parity ``parity`` = (p_x, p_y) on the quarter mesh (pq, tq) (its mirror is the
    sheet)."""
    quarter = build_quarter_problem(pq, tq, scene, parity)
    pts, tri = mirror_quarter(pq, tq)
    src, fx, fy = mirror_quarter_sources(pq)
    if stencil is None:
        stencil = bending_stencil(pts, tri, (-0.5 * scene.L, 0.5 * scene.L))
    D = expansion_matrix(src, fx, fy, parity)
    A = (D @ quarter.P).tocsr()
    c = D @ quarter.u_bc
    en = sheet_energy(pts, tri, np.arange(tq.shape[0]), stencil, A, c, scene.nu, scene.bending_modulus,
                      4.0, quarter.work_rate)
    return WrinkledProblem(scene, tuple(parity), quarter, en, pts, tri, src, fx, fy, int(pq.shape[0]))



@dataclass
class HalfProblem:
    """The x-mirror-symmetric subspace (u_x odd, u_y even, ζ even in x; no symmetry in y) of the full sheet:
    the sectors "++" ⊕ "+-" of :func:`solvers.dmesh.symmetry.sector_bases`, energy on the x ≥ 0 triangles
    × 2.  Used where a quarter minimum is a saddle only to y-asymmetric perturbations (the wrinkle pattern's
    phase across the width is nearly free, so the y-even and y-odd minima can both be saddles of it)."""

    scene: Scene
    parity: tuple[int, int]
    energy: SheetEnergy
    mass: np.ndarray
    R: sp.csr_matrix
    R_odd: sp.csr_matrix
    full: TensionFieldProblem
    faces: np.ndarray
    points: np.ndarray
    triangles: np.ndarray

    def hessians(self, q: np.ndarray, mode: str = "exact") -> tuple[sp.csr_matrix, sp.csr_matrix]:
        if mode == "exact":
            K = self.energy.exact_hessian(q)
            return K, K
        Ks, Ksp, Kb = self.energy.hessians(q)
        K = (Ks + Kb).tocsr()
        return K, (K if mode == "exact" else (Ksp + Kb).tocsr())


def build_half_problem(prob: WrinkledProblem, stencil: Any) -> HalfProblem:
    """:class:`HalfProblem` on the mesh of ``prob``."""
    scene = prob.scene
    full = build_tension_field_problem(prob.points, prob.triangles, scene)
    R = x_mirror_basis(full, prob.source, prob.flip_x, prob.flip_y, +1)  # the grip is its last column
    R_odd = x_mirror_basis(full, prob.source, prob.flip_x, prob.flip_y, -1)
    cen = prob.points[prob.triangles, 0].mean(axis=1)
    faces = np.flatnonzero(cen > 0.0)
    en = sheet_energy(prob.points, prob.triangles, faces, stencil, (full.P @ R).tocsr(), full.u_bc, scene.nu,
                      scene.bending_modulus, 2.0, full.work_rate)
    mass = np.asarray(R.multiply(R).T @ full.mass).ravel()
    return HalfProblem(scene, (1, 0), en, mass, R, R_odd, full, faces, prob.points, prob.triangles)


