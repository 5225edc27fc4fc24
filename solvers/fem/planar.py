"""Planar (ζ = 0) state of the stretched ribbon: linear plane-stress elasticity, P2 (or P3) elements.

Model (Xin & Davidovitch, Part II, Sec. II, Eqs. 1–2; Part I, Sec. II, Eqs. 1–2).  In units of W and Y,
with ε = sym ∇u the small strain and ν the Poisson ratio, the (thickness-integrated) Hookean stress is

    σ = [(1 − ν) ε + ν tr(ε) I] / (1 − ν²),

and the planar state minimizes the enthalpy U = E − Work over u = (u_x, u_y), with

    E = ½ ∫ σ : ε dx dy,        Work = 2 T W u_x(L/2)   (load control; Work = 0 for displacement control).

Boundary conditions: long edges y = ±1/2 free; short edges x = ±L̃/2 clamped (u_y = 0) or, for
verification only, sliding (u_y free), and pulled either by a prescribed displacement
u_x(±L̃/2, y) = ±T̃ L̃/2 ("displacement") or by rigid grips, u_x(±L̃/2, y) = ±a with a one unknown, loaded by
a force T per unit width ("load").  The grip is one extra degree of freedom: u = P z + g, where the
columns of P are the free nodal unknowns plus one column equal to ±1 on every clamp u_x unknown, so the
reduced system PᵀKP z = Pᵀ(F − K g) is the stationarity of U restricted to rigid grips.

By symmetry (u_x odd in x and even in y, u_y even in x and odd in y) the quarter [0, L̃/2] × [0, 1/2]
with u_x = 0 on x = 0 and u_y = 0 on y = 0 suffices; it is the default and the samplers mirror the
fields back onto the full sheet.  The mesh is graded towards the clamped–free corners (``mesh.py``).

The sampled stress is that of the discrete displacement (for P2 piecewise linear, discontinuous across
elements), not a recovered one: it is what an energy computed from this state sees.  The realized
tension is the consistent (variational) reaction on the clamp u_x unknowns divided by the clamp width,
i.e. the mean σ_xx over the clamp, which converges faster than averaging sampled stresses next to the
singular corners.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, BilinearForm, ElementTriP2, ElementTriP3, ElementVector
from skfem.helpers import ddot, eye, sym_grad, trace

from solvers.api import Resolution, Scene, SceneError, Solution, SolveMeta
from solvers.fem.mesh import DEFAULT_GRADING, GradedRectangle, Grading, full_sheet_arrays, ribbon_mesh
from solvers.fem.ribbon import grip_prolongation
from solvers.fem.sampling import StructuredLocator, mirror_back, to_quadrant

__all__ = [
    "LINEAR_SOLVERS",
    "DEFAULT_LINEAR_SOLVER",
    "plane_stress",
    "plane_stress_stiffness",
    "ELEMENTS",
    "DEFAULT_ELEMENT",
    "lagrange_nodes",
    "lagrange_shape",
    "PlanarField",
    "solve_planar",
    "solve",
]

#: Sparse direct/iterative solvers of the reduced SPD system (see benchmarks/RESULTS_planar_fem.md).
LINEAR_SOLVERS = ("splu", "spsolve", "cholmod", "pyamg-cg")
#: Chosen by measurement (benchmarks/bench_planar_fem.py).
DEFAULT_LINEAR_SOLVER = "splu"

#: Relative residual below which a direct solve counts as converged.
RESIDUAL_TOL = 1e-10


def plane_stress(strain: np.ndarray, nu: float) -> np.ndarray:
    """Hookean plane stress σ = [(1 − ν) ε + ν tr(ε) I] / (1 − ν²), in units of Y (Part I, Eq. 2).

    Parameters
    ----------
    strain : numpy.ndarray, shape (2, 2, ...)
        Small strain tensor ε.
    nu : float
        Poisson ratio ν.

    Returns
    -------
    numpy.ndarray, shape (2, 2, ...)
    """
    return ((1.0 - nu) * strain + nu * eye(trace(strain), 2)) / (1.0 - nu * nu)


@BilinearForm
def plane_stress_stiffness(u: Any, v: Any, w: Any) -> Any:
    """Bilinear form ∫ σ(ε(u)) : ε(v) dx dy of plane-stress elasticity (Poisson ratio ``w.nu``)."""
    return ddot(plane_stress(sym_grad(u), w.nu), sym_grad(v))


#: Edges of the reference triangle, in the order of their Lagrange nodes below.
_EDGES = ((0, 1), (1, 2), (2, 0))


def lagrange_nodes(degree: int) -> np.ndarray:
    """Barycentric coordinates (3, n_k) of the Lagrange nodes of degree 1–3 on a triangle.

    Order: vertices, then the nodes on edges 01, 12, 20 (from the first vertex on), then the centroid.
    """
    nodes = [np.eye(3)]
    for a, b in _EDGES:
        for m in range(1, degree):
            lam = np.zeros(3)
            lam[a], lam[b] = (degree - m) / degree, m / degree
            nodes.append(lam[:, np.newaxis])
    if degree == 3:
        nodes.append(np.full((3, 1), 1.0 / 3.0))
    return np.hstack(nodes)


def lagrange_shape(degree: int, lam: np.ndarray) -> np.ndarray:
    """Lagrange shape functions of degree 1–3 at barycentric points ``lam`` (3, n) → (n_k, n).

    Degree 1: λ_i.  Degree 2: λ_i(2λ_i − 1), 4 λ_a λ_b.  Degree 3: ½ λ_i (3λ_i − 1)(3λ_i − 2),
    (9/2) λ_a λ_b (3λ_a − 1) and (9/2) λ_a λ_b (3λ_b − 1) on edge ab, 27 λ_0 λ_1 λ_2 (``lagrange_nodes``).
    """
    if degree == 1:
        return lam
    if degree == 2:
        edge = [4.0 * lam[a] * lam[b] for a, b in _EDGES]
        return np.vstack([lam * (2.0 * lam - 1.0), *edge])
    if degree == 3:
        edge = []
        for a, b in _EDGES:
            ab = 4.5 * lam[a] * lam[b]
            edge += [ab * (3.0 * lam[a] - 1.0), ab * (3.0 * lam[b] - 1.0)]
        vertex = 0.5 * lam * (3.0 * lam - 1.0) * (3.0 * lam - 2.0)
        return np.vstack([vertex, *edge, 27.0 * lam[0] * lam[1] * lam[2]])
    raise ValueError(f"degree must be 1, 2 or 3, got {degree}")


#: Lagrange elements by name.
ELEMENTS = {"P2": (ElementTriP2, 2), "P3": (ElementTriP3, 3)}
#: Chosen by measurement (benchmarks/RESULTS_planar_fem.md).
DEFAULT_ELEMENT = "P2"


@dataclass
class PlanarField:
    """A Lagrange (P_k) displacement field on a ``GradedRectangle`` with fast vectorized evaluation.

    On each triangle u is a polynomial of degree k and ∇u of degree k − 1, so both are stored once as
    their values at the Lagrange nodes of those degrees on every triangle; a sample is then a point
    location (``sampling.StructuredLocator``), an affine inverse map and a combination of Lagrange shape
    functions.  A quarter solution is mirrored onto the full sheet (``sampling.to_quadrant``,
    ``sampling.mirror_back``).

    NOTE: the values are tabulated here rather than sampled through ``sampling.PointEvaluator`` (shape
    functions evaluated at each point): 5× faster on the harness grid (321 × 41 points, ci−1: 1.8 ms
    against 9 ms), and the two round differently (u by ~1e-18 W), which the planar Φ² from slaving,
    Δ̃(x) − ν T̃ ≈ 1e-11…1e-7 on |x| < 2, turns into relative changes up to 2e-8 (measured).

    Attributes
    ----------
    grid : GradedRectangle
        The mesh (quarter or full sheet).
    basis : skfem.CellBasis
        Vector P_k basis on ``grid.mesh``.
    u : numpy.ndarray, shape (basis.N,)
        Nodal values of (u_x, u_y), units of W.
    nu : float
        Poisson ratio.
    degree : int
        Polynomial degree k of the element (2 or 3).
    """

    grid: GradedRectangle
    basis: Basis
    u: np.ndarray
    nu: float
    degree: int = 2
    _u_nodes: np.ndarray = field(init=False, repr=False)  # (n_triangles, n_k, 2): u_i at P_k nodes
    _grad_nodes: np.ndarray = field(init=False, repr=False)  # (n_triangles, n_{k−1}, 4): ∂_j u_i
    locate: StructuredLocator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.locate = StructuredLocator(self.grid)
        self._u_nodes = self._tabulate(self.degree, gradient=False)
        self._grad_nodes = self._tabulate(self.degree - 1, gradient=True)

    def _tabulate(self, degree: int, *, gradient: bool) -> np.ndarray:
        """u (or ∇u) at the Lagrange nodes of ``degree`` on every triangle, triangle index first."""
        mapping, elem = self.basis.mapping, self.basis.elem
        n_el = self.grid.mesh.t.shape[1]
        ref = lagrange_nodes(degree)[1:]  # reference coordinates (ξ, η) = (λ_1, λ_2)
        X = np.broadcast_to(ref[:, np.newaxis, :], (2, n_el, ref.shape[1]))
        tind = np.arange(n_el)
        out = np.zeros((2, 2, n_el, ref.shape[1]) if gradient else (2, n_el, ref.shape[1]))
        for k in range(self.basis.Nbfun):
            phi = elem.gbasis(mapping, X, k, tind=tind)[0]
            c = self.u[self.basis.element_dofs[k]][:, np.newaxis]
            out += (phi.grad if gradient else np.asarray(phi)) * c
        if gradient:
            out = out.reshape(4, n_el, ref.shape[1])
        # Triangle index first, so that gathering the rows of the sampled triangles is contiguous.
        return np.ascontiguousarray(np.moveaxis(out, 0, -1))

    def _barycentric(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cells = self.locate(x, y)
        X = self.basis.mapping.invF(np.vstack([x, y])[:, :, np.newaxis], tind=cells)[..., 0]
        return cells, np.array([1.0 - X[0] - X[1], X[0], X[1]])  # (n,), (3, n)

    def _evaluate(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """u (2, n) and ∇u (2, 2, n) (∇u[i, j] = ∂_j u_i) at points inside the meshed region."""
        cells, lam = self._barycentric(x, y)
        return self._u_at(cells, lam), self._grad_at(cells, lam)

    def _grad_at(self, cells: np.ndarray, lam: np.ndarray) -> np.ndarray:
        shape = lagrange_shape(self.degree - 1, lam)
        return np.einsum("kn,nkc->cn", shape, self._grad_nodes[cells]).reshape(2, 2, -1)

    def _u_at(self, cells: np.ndarray, lam: np.ndarray) -> np.ndarray:
        return np.einsum("kn,nkc->cn", lagrange_shape(self.degree, lam), self._u_nodes[cells])

    def _evaluate_sheet(
        self, x: np.ndarray, y: np.ndarray, *, want_u: bool = True, want_grad: bool = True
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """u and ∇u at points of the full sheet, mirroring a quarter solution by symmetry."""
        x = np.asarray(x, dtype=float).ravel()
        y = np.asarray(y, dtype=float).ravel()
        if self.grid.quarter:
            x, y, s = to_quadrant(x, y)
        cells, lam = self._barycentric(x, y)
        val = self._u_at(cells, lam) if want_u else None
        grad = self._grad_at(cells, lam) if want_grad else None
        if self.grid.quarter:
            val, grad = mirror_back(val, grad, s)
        return val, grad

    def displacement(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(u_x, u_y, ζ = 0) at points of the full sheet, array (3, n), units of W."""
        val, _ = self._evaluate_sheet(x, y, want_grad=False)
        return np.vstack([val, np.zeros((1, val.shape[1]))])

    def stress(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(σ_xx, σ_yy, σ_xy) of the discrete field at points of the full sheet, array (3, n), units of Y."""
        _, grad = self._evaluate_sheet(x, y, want_u=False)
        strain = 0.5 * (grad + grad.transpose(1, 0, 2))
        s = plane_stress(strain, self.nu)
        return np.vstack([s[0, 0], s[1, 1], s[0, 1]])


def _solve_spd(A: sp.csr_matrix, b: np.ndarray, method: str) -> np.ndarray:
    """Solve the reduced symmetric positive-definite system A z = b."""
    if method == "splu":
        # Symmetric fill-reducing ordering of A + Aᵀ; no partial pivoting is needed for SPD A.
        lu = spla.splu(
            A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        )
        return lu.solve(b)
    if method == "spsolve":
        return spla.spsolve(A.tocsc(), b)
    if method == "cholmod":
        from sksparse.cholmod import cholesky  # optional dependency (scikit-sparse), only for this method

        return cholesky(A.tocsc())(b)
    if method == "pyamg-cg":
        import pyamg  # optional dependency, only for this method

        ml = pyamg.smoothed_aggregation_solver(A.tocsr(), symmetry="symmetric")
        # Not converging within maxiter shows up in the caller's residual check, not as an exception.
        z, _ = spla.cg(A, b, rtol=1e-13, maxiter=2000, M=ml.aspreconditioner())
        return z
    raise ValueError(f"linear solver must be one of {LINEAR_SOLVERS}, got {method!r}")


def solve_planar(
    scene: Scene,
    resolution: Resolution,
    *,
    quarter: bool = True,
    grading: Grading = DEFAULT_GRADING,
    linear_solver: str = DEFAULT_LINEAR_SOLVER,
    element: str = DEFAULT_ELEMENT,
) -> Solution:
    """Planar state on a graded P2 (or P3) mesh, quarter by default; the model is in the module docstring.

    Parameters
    ----------
    scene : Scene
        ``state == "planar"``; uses L, nu, T, loading, clamp.
    resolution : Resolution
        Triangle budget ``n_triangles(L)`` on the full sheet (the quarter gets a quarter of it).
    quarter : bool
        Solve on the quarter with symmetry conditions (True) or on the full sheet.
    grading : Grading
        Mesh grading towards the clamped–free corners.
    linear_solver : {"splu", "spsolve", "cholmod", "pyamg-cg"}
        Solver of the reduced system.
    element : {"P2", "P3"}
        Lagrange element of the displacement.

    Returns
    -------
    Solution
        ``energy`` is U = E − 2 T W u_x(L/2) (load) or E (displacement), units of Y W²;
        ``realized_tension`` is the consistent reaction force per width on the clamp (mean σ_xx);
        ``diagnostics``: ``clamp_displacement`` u_x(L/2) and ``Delta_center`` Δ̃(0) = u_y(0,−½) − u_y(0,½).
    """
    if scene.state != "planar":
        raise SceneError(f"fem.planar solves state 'planar', got {scene.state!r}")
    t0 = time.perf_counter()
    L, nu, T = scene.L, scene.nu, scene.T
    grid = ribbon_mesh(L, resolution.n_triangles(L), quarter=quarter, grading=grading)
    if element not in ELEMENTS:
        raise ValueError(f"element must be one of {tuple(ELEMENTS)}, got {element!r}")
    elem_cls, degree = ELEMENTS[element]
    # ∇u is of degree k − 1, the stiffness integrand of degree 2k − 2: integrated exactly.
    basis = Basis(grid.mesh, ElementVector(elem_cls()), intorder=2 * degree - 2)
    K = plane_stress_stiffness.assemble(basis, nu=nu).tocsr()
    N = basis.N

    # Unknowns by role.  ``clamp_sign`` is +1 (−1) on u_x at the right (left) clamp.
    right = basis.get_dofs(lambda p: np.isclose(p[0], L / 2.0))
    fixed: list[np.ndarray] = []
    clamp_ux = [right.all("u^1")]
    signs = [np.ones(clamp_ux[0].size)]
    if quarter:
        fixed += [basis.get_dofs(lambda p: np.isclose(p[0], 0.0)).all("u^1")]
        fixed += [basis.get_dofs(lambda p: np.isclose(p[1], 0.0)).all("u^2")]
        clamp_uy = [right.all("u^2")]
        clamp_length = 0.5  # half of one clamp
    else:
        left = basis.get_dofs(lambda p: np.isclose(p[0], -L / 2.0))
        clamp_ux.append(left.all("u^1"))
        signs.append(-np.ones(clamp_ux[1].size))
        clamp_uy = [right.all("u^2"), left.all("u^2")]
        clamp_length = 2.0  # two clamps of width W
    clamp_dofs = np.concatenate(clamp_ux)
    clamp_sign = np.concatenate(signs)
    if scene.clamp == "clamped":
        fixed += clamp_uy
    elif not quarter:
        # Sliding grips on the full sheet leave a rigid translation in y: pin u_y on the clamps at y = 0.
        uy_dofs = np.concatenate(clamp_uy)
        fixed += [uy_dofs[np.isclose(basis.doflocs[1, uy_dofs], 0.0)]]
    fixed_dofs = np.unique(np.concatenate(fixed))

    g = np.zeros(N)
    free = np.setdiff1d(np.arange(N), np.union1d(fixed_dofs, clamp_dofs))
    if scene.loading == "displacement":
        g[clamp_dofs] = clamp_sign * T * L / 2.0
        P = grip_prolongation(N, free)
    else:
        # Rigid grip: one unknown a with u_x = ±a on the clamps; its column is ±1 on every clamp u_x unknown.
        P = grip_prolongation(N, free, clamp_dofs, clamp_sign)
    A = (P.T @ K @ P).tocsr()
    b = P.T @ (-(K @ g))
    if scene.loading == "load":
        # ∂Work/∂a on this domain: force T per width times the clamp length it acts on.
        b[-1] += T * clamp_length
    z = _solve_spd(A, b, linear_solver)
    u = P @ z + g
    residual = float(np.linalg.norm(A @ z - b) / np.linalg.norm(b))

    Ku = K @ u
    mult = 4.0 if quarter else 1.0  # the quarter holds a quarter of the energy
    energy_elastic = 0.5 * float(u @ Ku) * mult
    a = float(u[clamp_dofs[clamp_sign > 0]].mean())
    work = 2.0 * T * 1.0 * a if scene.loading == "load" else 0.0
    realized = float(clamp_sign @ Ku[clamp_dofs]) / clamp_length

    planar_field = PlanarField(grid=grid, basis=basis, u=u, nu=nu, degree=degree)
    uy_edge = planar_field.displacement(np.array([0.0, 0.0]), np.array([-0.5, 0.5]))[1]
    points, triangles = full_sheet_arrays(grid)
    wall = time.perf_counter() - t0
    meta = SolveMeta(
        solver="fem",
        converged=bool(residual < RESIDUAL_TOL),
        iterations=1,
        residual=residual,
        n_dofs=int(A.shape[0]),
        wall_time=wall,
        message=f"{element} plane stress, {'quarter' if quarter else 'full'} sheet, "
        f"{grid.n_triangles} triangles, {linear_solver}",
        extra={
            "n_triangles_meshed": grid.n_triangles,
            "n_dofs_total": int(N),
            "quarter": quarter,
            "element": element,
            "linear_solver": linear_solver,
            "grading": grading,
            "elastic_energy": energy_elastic,
        },
    )
    return Solution(
        scene=scene,
        resolution=resolution,
        meta=meta,
        points=points,
        triangles=triangles,
        sample_stress=planar_field.stress,
        sample_displacement=planar_field.displacement,
        energy=energy_elastic - work,
        realized_tension=realized,
        diagnostics={"clamp_displacement": a, "Delta_center": float(uy_edge[0] - uy_edge[1])},
    )


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """Planar state (``scene.state == "planar"``) with the default quarter mesh, grading and solver.

    See ``solve_planar`` and the module docstring (Part II, Eqs. 1–2).
    """
    return solve_planar(scene, resolution)
