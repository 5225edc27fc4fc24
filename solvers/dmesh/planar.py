r"""Planar (unbuckled, ζ = 0) state of the clamped, stretched ribbon on a discrete triangulated mesh.

Model (Xin & Davidovitch, Part II, Sec. II, Eqs. 1–3; Part I for the planar state): minimize the discrete
Hookean stretching energy E_s (:mod:`solvers.dmesh.stretching`, Eq. S1 — Surface Evolver's
``linear_elastic`` energy of the Green–Lagrange strain) over in-plane vertex displacements (u_x, u_y),
with ζ ≡ 0, on the sheet [−L̃/2, L̃/2] × [−½, ½] (W = 1, stresses in units of Y):

* ``loading="displacement"``: u_x(±L̃/2, y) = ±T̃ L̃/2; minimize E_s.
* ``loading="load"``: each clamp is a rigid grip, u_x(±L̃/2, y) = ±a with one unknown a, pulled by a dead
  load T per unit *reference* width; minimize the enthalpy U = E_s − 2 T W a.
* ``clamp="clamped"``: u_y = 0 on the short edges; ``clamp="sliding"``: u_y free there (uniform uniaxial
  state, a verification scene).

By default the problem is reduced to the quarter [0, L̃/2] × [0, ½] with the mirror conditions u_x = 0 on
x = 0 and u_y = 0 on y = 0 (the planar state is symmetric under both reflections); a test solves the
mirrored full mesh and checks that the quarter reproduces it.  Newton starts from the linear-elastic
solution (Hessian at u = 0) and, by default, re-uses that factorization as the CG preconditioner of every
later Newton system (:class:`solvers.dmesh.newton.FrozenFactorPCG`).

Reported stress
---------------
NOTE: ``sample_stress`` reports the **second Piola–Kirchhoff** stress S = Y/(1−ν²)[(1−ν)E + ν tr(E) I]
(Eq. S2, per triangle, referred to the reference configuration) — the stress conjugate to the
Green–Lagrange strain of SE's ``linear_elastic`` energy.  It differs from the Cauchy and first Piola–
Kirchhoff stresses at O(T̃) relative order, as the finite-strain energy itself departs from linear
elasticity at O(T̃) (measured in tests/solvers/dmesh/test_planar.py).  Triangle values are recovered to
vertices by area-weighted averaging and interpolated linearly.  ``realized_tension`` is the clamp reaction
force per unit reference width (nominal stress), i.e. exactly T at equilibrium for load control.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from solvers.api import Resolution, Scene, SolveMeta, Solution
from solvers.dmesh.constraints import clamp_constraints, prolongation
from solvers.dmesh.mesh import TriangleLocator, mirror_quarter, rectangle_mesh, vertex_average
from solvers.dmesh.newton import LinearSolver, MinimizerResult, make_linear_solver, newton_minimize
from solvers.dmesh.stretching import (
    HessianPattern,
    ReferenceTriangles,
    hessian_pattern,
    reference_triangles,
    second_piola_kirchhoff,
    stretching_energy,
    stretching_gradient,
    stretching_hessian,
)

__all__ = ["PlanarProblem", "build_planar_problem", "planar_mesh", "solve_planar", "solve"]

#: Stretching modulus in the solver's units (stresses are in units of Y).
Y_MODULUS = 1.0


@dataclass(frozen=True)
class PlanarProblem:
    """Reduced in-plane problem: unknowns q = (free in-plane dofs, [grip displacement a]).

    The in-plane displacement vector (dof 2·vertex + component) is u = u_bc + P q.

    Attributes
    ----------
    ref : ReferenceTriangles
    nu, T : float
        Poisson ratio and load T̃.
    loading, clamp : str
    symmetric : bool
        True for the quarter domain with mirror conditions.
    P : scipy.sparse.csr_matrix, shape (2n, n_q)
        Prolongation from unknowns to in-plane dofs (identity on free dofs; the grip column has ±1 on the
        clamp u_x dofs).
    u_bc : ndarray, shape (2n,)
        Prescribed in-plane displacements.
    work_rate : float
        ∂Work/∂a = T × (total clamp width in the mesh) for load control, 0 otherwise.
    right_clamp, left_clamp : ndarray of int
        Vertex indices of the clamps x = +L̃/2 and x = −L̃/2 (empty for the quarter).
    clamp_width : float
        Width of one clamp in the mesh (½ for the quarter, 1 for the full sheet).
    pattern : HessianPattern
        In-plane (components (0, 1)) Hessian pattern.
    """

    ref: ReferenceTriangles
    L: float
    nu: float
    T: float
    loading: str
    clamp: str
    symmetric: bool
    P: sp.csr_matrix
    PT: sp.csr_matrix
    u_bc: np.ndarray
    work_rate: float
    right_clamp: np.ndarray
    left_clamp: np.ndarray
    clamp_width: float
    pattern: HessianPattern

    @property
    def n_unknowns(self) -> int:
        return int(self.P.shape[1])

    def displacement(self, q: np.ndarray) -> np.ndarray:
        """3D vertex displacement (n, 3), ζ = 0, from the unknowns q."""
        u2 = self.u_bc + self.P @ q
        u = np.zeros((self.ref.n_vertices, 3))
        u[:, :2] = u2.reshape(-1, 2)
        return u

    def grip(self, q: np.ndarray) -> float:
        """Clamp displacement u_x(L̃/2): the unknown a (load control) or T̃ L̃/2 (displacement control)."""
        if self.loading == "load":
            return float(q[-1])
        return 0.5 * self.T * self.L

    def enthalpy(self, q: np.ndarray) -> float:
        """U(q) = E_s(u(q)) − work_rate · a (= E_s for displacement control), units of Y W²."""
        e = stretching_energy(self.ref, self.displacement(q), Y_MODULUS, self.nu)
        return e - self.work_rate * q[-1] if self.loading == "load" else e

    def gradient(self, q: np.ndarray) -> np.ndarray:
        g = stretching_gradient(self.ref, self.displacement(q), Y_MODULUS, self.nu)[:, :2].ravel()
        gq = self.PT @ g
        if self.loading == "load":
            gq[-1] -= self.work_rate
        return gq

    def hessian(self, q: np.ndarray) -> sp.csr_matrix:
        K = stretching_hessian(self.ref, self.displacement(q), Y_MODULUS, self.nu, pattern=self.pattern)
        return (self.PT @ K @ self.P).tocsr()

    def reaction_tension(self, q: np.ndarray) -> float:
        """Clamp reaction force per unit reference width, Σ ∂E_s/∂u_x over the clamp vertices / width."""
        g = stretching_gradient(self.ref, self.displacement(q), Y_MODULUS, self.nu)
        f = g[self.right_clamp, 0].sum()
        if self.left_clamp.size:
            f = 0.5 * (f - g[self.left_clamp, 0].sum())
        return float(f / self.clamp_width)


def planar_mesh(L: float, n_triangles: int, symmetric: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Reference mesh: the quarter [0, L̃/2] × [0, ½] with n_triangles/4 triangles (``symmetric``), or the
    exact mirror image of that quarter mesh on the full sheet."""
    pts, tri = rectangle_mesh(0.5 * L, 0.5, max(2, int(round(n_triangles / 4))))
    if not symmetric:
        pts, tri = mirror_quarter(pts, tri)
    return pts, tri


def build_planar_problem(
    points: np.ndarray, triangles: np.ndarray, scene: Scene, symmetric: bool = True
) -> PlanarProblem:
    """Assemble the constraints of the planar problem on a given mesh.

    ``symmetric=True``: the mesh covers [0, L̃/2] × [0, ½]; u_x = 0 on x = 0, u_y = 0 on y = 0.
    ``symmetric=False``: the mesh covers the full sheet.  For ``clamp="sliding"`` u_y is then pinned at
    the clamp vertices on y = 0 (removing the rigid translation in y; u_y is odd in y by symmetry).
    """
    ref = reference_triangles(points, triangles)
    X = ref.points
    L, T = scene.L, scene.T
    c = clamp_constraints(X, scene, 2, quarter=symmetric)
    right, left, u_bc = c.right, c.left, c.u_bc
    P, _ = prolongation(c, scene.loading == "load")
    clamp_width = 0.5 if symmetric else 1.0
    n_clamps = 1 if symmetric else 2
    work_rate = T * clamp_width * n_clamps if scene.loading == "load" else 0.0
    return PlanarProblem(
        ref=ref,
        L=L,
        nu=scene.nu,
        T=T,
        loading=scene.loading,
        clamp=scene.clamp,
        symmetric=symmetric,
        P=P,
        PT=P.T.tocsr(),
        u_bc=u_bc,
        work_rate=work_rate,
        right_clamp=right,
        left_clamp=left,
        clamp_width=clamp_width,
        pattern=hessian_pattern(ref, (0, 1)),
    )


def _linear_start(problem: PlanarProblem, solver: LinearSolver) -> np.ndarray:
    """Linear-elastic solution: K₀ q = −∇U(0) with K₀ the Hessian at the reference state (u = 0).

    For load control this is exactly the first Newton step from q = 0; for displacement control it avoids
    starting Newton from a state in which only the clamp vertices have moved.
    """
    q0 = np.zeros(problem.n_unknowns)
    K0 = stretching_hessian(problem.ref, np.zeros((problem.ref.n_vertices, 3)), Y_MODULUS, problem.nu,
                            pattern=problem.pattern)
    K0r = (problem.PT @ K0 @ problem.P).tocsr()
    # ∇U at u = u_bc, linearized about u = 0: K₀ u_bc − f_ext
    b = -(problem.PT @ (K0 @ problem.u_bc))
    if problem.loading == "load":
        b[-1] += problem.work_rate
    dq, _ = solver.solve(K0r, b)
    return q0 + dq


def solve_planar(
    scene: Scene,
    resolution: Resolution,
    *,
    symmetric: bool = True,
    linear_solver: str = "auto",
    rtol: float = 1e-9,
    max_iter: int = 30,
    mesh: tuple[np.ndarray, np.ndarray] | None = None,
) -> Solution:
    """Planar state on the dmesh (see module docstring); options beyond :func:`solve` for tests/benchmarks.

    Parameters
    ----------
    scene : Scene
        ``state`` must be "planar" (ε is ignored: the planar state does not depend on it).
    resolution : Resolution
        ``n_triangles(L)`` is the full-sheet budget; the quarter gets a quarter of it.
    symmetric : bool
        Quarter domain with mirror conditions (default) or the mirrored full mesh.
    linear_solver : str
        See :data:`solvers.dmesh.newton.LINEAR_SOLVERS`.
    rtol : float
        Newton tolerance: ‖∇U‖₂ ≤ rtol · T · (total clamp width in the mesh).
    mesh : (points, triangles), optional
        Use this reference mesh instead of :func:`planar_mesh` (it must cover the quarter or full sheet).
    """
    t_start = time.perf_counter()
    if scene.state != "planar":
        raise ValueError(f"solvers.dmesh.planar solves state 'planar', got {scene.state!r}")
    n_budget = resolution.n_triangles(scene.L)
    pts, tri = mesh if mesh is not None else planar_mesh(scene.L, n_budget, symmetric)
    t = time.perf_counter()
    problem = build_planar_problem(pts, tri, scene, symmetric)
    t_build = time.perf_counter() - t
    solver = make_linear_solver(linear_solver)
    t = time.perf_counter()
    q0 = _linear_start(problem, solver)
    t_lin = time.perf_counter() - t
    force_scale = scene.T * problem.clamp_width * (1 if symmetric else 2)
    res: MinimizerResult = newton_minimize(
        problem.enthalpy, problem.gradient, problem.hessian, q0,
        force_scale=force_scale, rtol=rtol, max_iter=max_iter, linear_solver=solver,
    )
    t = time.perf_counter()
    q = res.q
    u = problem.displacement(q)
    S = second_piola_kirchhoff(problem.ref, u, Y_MODULUS, scene.nu)
    S3 = np.column_stack([S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]])
    Sv = vertex_average(problem.ref.n_vertices, problem.ref.triangles, problem.ref.area, S3)
    X = problem.ref.points
    if symmetric:
        # On a mirror line the (odd) shear stress averages to zero over the mirrored neighbourhood.
        Sv[(np.abs(X[:, 0]) < 1e-9) | (np.abs(X[:, 1]) < 1e-9), 2] = 0.0
    locator = TriangleLocator.build(X, problem.ref.triangles)
    U2 = u[:, :3].copy()

    def sample_stress(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x = np.asarray(x, float).ravel()
        y = np.asarray(y, float).ravel()
        if not symmetric:
            return locator.interpolate(Sv, x, y)
        out = locator.interpolate(Sv, np.abs(x), np.abs(y))
        out[2] *= np.sign(x) * np.sign(y)
        return out

    def sample_displacement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x = np.asarray(x, float).ravel()
        y = np.asarray(y, float).ravel()
        if not symmetric:
            return locator.interpolate(U2, x, y)
        out = locator.interpolate(U2, np.abs(x), np.abs(y))
        out[0] *= np.sign(x)
        out[1] *= np.sign(y)
        return out

    copies = 4.0 if symmetric else 1.0
    energy_full = copies * res.energy
    realized = problem.reaction_tension(q)
    delta_mid = float(-2.0 * sample_displacement(np.array([0.0]), np.array([0.5]))[1, 0])
    t_post = time.perf_counter() - t
    wall = time.perf_counter() - t_start
    meta = SolveMeta(
        solver="dmesh",
        converged=bool(res.converged),
        iterations=int(res.iterations),
        residual=float(res.residual),
        n_dofs=int(problem.n_unknowns),
        wall_time=wall,
        message=res.message,
        extra={
            "domain": "quarter" if symmetric else "full",
            "n_triangles_mesh": int(problem.ref.n_triangles),
            "n_triangles_full_equivalent": int(copies * problem.ref.n_triangles),
            "n_triangles_budget": int(n_budget),
            "linear_solver": solver.name,
            "stress_measure": "second Piola-Kirchhoff S = C:E",
            "newton_history": list(res.history),
            "timings": {"build": t_build, "linear_start": t_lin, **res.timings, "post": t_post},
            "grip_displacement": problem.grip(q),
        },
    )
    return Solution(
        scene=scene,
        resolution=resolution,
        meta=meta,
        points=X.copy(),
        triangles=problem.ref.triangles.copy(),
        sample_stress=sample_stress,
        sample_displacement=sample_displacement,
        energy=float(energy_full),
        realized_tension=realized,
        diagnostics={"delta_mid": delta_mid, "grip_displacement": problem.grip(q)},
    )


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """Planar state (``scene.state == "planar"``) on the quarter-domain dmesh; see :func:`solve_planar`."""
    return solve_planar(scene, resolution)
