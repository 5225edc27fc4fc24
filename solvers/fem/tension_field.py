"""Tension-field (ε = 0) state of the FEM solver: minimize the relaxed membrane energy.

Model (Xin & Davidovitch, Part II, Sec. II.B–C and Sec. IV; App. A).  A sheet with stretching modulus
Y and no bending rigidity: the enthalpy (Eq. 1–2) over in-plane displacements u = (u_x, u_y),

    U_TFT[u] = ∫ w_relaxed(sym ∇u) dx dy − Work,        Work = 2 T W u_x(L/2)   (load control),

with the Pipkin-relaxed plane-stress density of ``solvers.fem.relaxed`` (compression is wasted into
free wrinkles; σ_TFT is compression-free, Eq. 8).  For displacement control u_x(±L̃/2) = ±T̃L̃/2 and
U = E.  Clamps: u_y = 0 ("clamped") or free ("sliding", a verification scene); long edges free.

Discretization: continuous P2 vector elements on a structured triangulation of the rectangle graded
towards the clamps and the free edges (symmetric under x → −x and y → −y), quadrature of order 4;
the regime (taut / wrinkled / slack) is classified per quadrature point.  A rigid grip is one reduced
unknown a (u_x = ±a on the two clamps).

Solver (default, ``continuation``): the exact relaxed density is C¹ but not C², and on the ribbon the
planar bulk is marginal (e₂ ≈ −ν e₁), so quadrature points near the free edges sit on the
taut/wrinkled boundary; semismooth Newton on it stalls at residuals ~1e-5 on meshes ≳ 3000 triangles.
Instead, Newton minimizes the smoothed enthalpy U_h (``relaxed.smoothed_energy``, the C^∞ softplus
square of width h = η T̃ in place of (·)₊²) for η = 1e-1, 1e-2, …, 1e-6, each stage warm started from
the previous one; U_h is convex with a Lipschitz Hessian, so each stage converges quadratically in a
few iterations.  Convergence is then judged on the *exact* relaxed enthalpy (a few semismooth steps on
it follow if needed): ‖Pᵀ∇U‖₂ ≤ rtol · ‖R‖₂ with rtol = 1e-10, R being the nodal reaction forces on the
clamps of the Hookean (planar) solution on the same mesh (a force scale ≈ T̃ on that mesh).  The
returned displacement, energy, stress (``sample_stress``: the exact relaxed stress) and scalars are
those of the exact density at the final iterate.  Each Newton step uses the line search
``_line_search`` (a point of the convex φ(α) = U(q + αd) with |φ′(α)| ≤ ¼|φ′(0)|) and CHOLMOD when
scikit-sparse is installed.  The Newton matrix is regularized by δ·D_Hooke at the wrinkled/slack
quadrature points, δ = 1e-12 for the continuation (NOTE: δ = 1e-6 stalls it: the soft mode of the
wrinkled zone has curvature ~1e-6·Hooke) and δ = 1e-6 for ``method="newton"`` (plain semismooth
Newton on the exact density, the earlier method, kept for comparison).  The regularization changes
only the search direction, never the energy or the residual.

Symmetry: the mesh, the clamps and the load are invariant under x → −x and y → −y, and the relaxed
problem is convex, so the mirror-symmetrized average of any minimizer is a minimizer (the stress field
is the same, the displacement one of the equally good ones).  By default (``quarter=True``) the solve is
on the quadrant [0, L̃/2] × [0, ½] of the same mesh with u_x = 0 on x = 0 and u_y = 0 on y = 0, a quarter
of the work, and the fields are mirrored back (u_x odd in x, u_y odd in y); ``quarter=False`` solves the
full sheet (the two agree to rounding: ``test_quarter_equals_full_sheet``), at ≈ 4× the cost.

Cost bound: every solve stops after ``default_time_budget(n_triangles)`` wall seconds (10 ms per
solved triangle, clipped to [10, 120] s) and then returns converged = False with the reason in
``meta.message``; measured runs on the shared 2-core machine are in
benchmarks/RESULTS_tension_field_fem.md (ci 0: ≈ 4 s on the quadrant, converged).
NOTE: a wall-time bound makes the iteration count of an *unconverged* solve machine dependent;
converged solves do not depend on it.

The initial guess is the planar (Hookean) solution, computed on the same mesh (it also gives the
planar reference values U_plane, x*_plane reported in ``diagnostics``), or, with mesh sequencing, the
solution on the next coarser mesh; ``scene.seed ≠ 0`` adds a seeded random smooth transverse
contraction to it, to probe non-uniqueness of the displacement.

Scalars (``Solution.diagnostics``): x_star (first zero, from the clamp, of the Hookean trial σ_yy(x, 0) =
(ε_yy + ν ε_xx)/(1−ν²), which is the relaxed σ_yy where the midline is taut and ≤ 0 where it is
wrinkled; mean of both clamps), U (= energy), U_plane and x_star_plane (planar state, same mesh),
sigma_min_over_T (min principal relaxed stress over the quadrature points / T̃; ≥ 0 by construction),
compression_violation = max(0, −sigma_min_over_T), taut/wrinkled/slack_fraction (quadrature-weighted
areas), Delta_0 = Δ̃(0) (Eq. 10), Phi2_slaving_0 = Δ̃(0) − ν T̃ (Eq. 11), Phi2_strain_0 = ∫ −(ε − ε_el)_yy dy
at x = 0 (the wasted transverse length from the wrinkling strain, Eq. 9 with ½(∂_yζ)² = ε_el,yy − ∂_y u_y).
Profiles: "Delta", "Delta_plane", "Phi2_slaving", "Phi2_strain" on 401 points in x, and "zone_map":
(element index, regime code at the centroid: 0 slack, 1 wrinkled, 2 taut; ``relaxed.REGIME_NAMES``).
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementTriP2, ElementVector, MeshTri

from solvers.api import Resolution, Scene, SolveMeta, Solution
from solvers.fem import relaxed
# NOTE: the SPD solver is shared (``fem/linalg.py``): CHOLMOD when installed, reusing its symbolic
# analysis while the sparsity pattern is unchanged (0.24 s against 1.15 s for spsolve on ci 0, 44k
# unknowns); without it SuperLU with MMD_AT_PLUS_A (was ``spsolve``: the same solution to rounding).
from solvers.fem.linalg import SPDSolver as _SPDSolver

__all__ = [
    "ribbon_mesh",
    "RelaxedProblem",
    "NewtonResult",
    "newton",
    "ContinuationResult",
    "continuation",
    "default_time_budget",
    "StructuredFinder",
    "PointEvaluator",
    "solve",
    "solve_tension_field",
]

#: Newton defaults (documented in the module docstring).
RTOL = 1e-10
MAX_ITERATIONS = 100
REGULARIZATION = 1e-6
#: (residual/rtol threshold, κ): the blend band used while the residual exceeds threshold·rtol.
#: NOTE: empty by default: blending the tangent over the marginal band slowed Newton down on the ribbon
#: (the planar bulk is marginal, e₂ ≈ −ν e₁, so the band covers it and keeps it Hooke-stiff).
BLEND_SCHEDULE: tuple[tuple[float, float], ...] = ()
#: Continuation (default method): smoothing widths h = η·T̃ of ``relaxed.smoothed_energy``, one Newton
#: solve per η (warm started), then a semismooth polish on the exact density if its residual > rtol.
ETA_SCHEDULE: tuple[float, ...] = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
#: Residual tolerance of the intermediate stages (the last stage and the exact check use ``rtol``).
STAGE_RTOL = 1e-8
#: Newton-matrix regularization of the continuation stages.  NOTE: δ = 1e-6 (the semismooth default)
#: stalls the smoothed solves on ci−1 at ~1e-5: the soft mode of the wrinkled zone has a curvature of
#: the order of 1e-6·Hooke, so the δ-term dominates it and the Newton step becomes too short.  The
#: smoothed tangent is positive definite in exact arithmetic; 1e-12 only guards the factorization.
CONTINUATION_REGULARIZATION = 1e-12
#: Iteration bounds: per continuation stage, and of the exact-density polish.
STAGE_MAX_ITERATIONS = 40
POLISH_ITERATIONS = 10
#: Mesh sequencing: solve first on coarser meshes (level − 1, …) down to this many triangles.
SEQUENCE_BASE_TRIANGLES = 1000
#: Cost bound of one ``solve_tension_field`` call (wall seconds, all sequencing levels together):
#: TIME_BUDGET_PER_TRIANGLE · n_triangles, clipped to [TIME_BUDGET_MIN, TIME_BUDGET_MAX].  A solve that
#: runs out of it stops and returns converged = False with the reason in ``meta.message``.
#: ``n_triangles`` counts the triangles actually solved (the quadrant by default).
#: NOTE: sized on the shared 2-core machine (≈ 0.6 s per Newton iteration on the quadrant of ci+1,
#: 10.8k triangles, 115 iterations: 69 s); it bounds the cost, it does not decide convergence (that
#: is the residual test).
TIME_BUDGET_PER_TRIANGLE = 1e-2
TIME_BUDGET_MIN = 10.0
TIME_BUDGET_MAX = 120.0


def default_time_budget(n_triangles: int) -> float:
    """Wall-time bound (s) of a solve on ``n_triangles`` triangles (see ``TIME_BUDGET_PER_TRIANGLE``)."""
    return min(TIME_BUDGET_MAX, max(TIME_BUDGET_MIN, TIME_BUDGET_PER_TRIANGLE * n_triangles))


# ----------------------------------------------------------------------------------------------- mesh
def _graded_nodes(n: int, half: float, ratio: float, width: float) -> np.ndarray:
    """n + 1 nodes on [−half, half], symmetric, denser by ``ratio`` within ~``width`` of both ends.

    Node spacing ∝ 1/ρ(s), ρ(s) = 1 + (ratio − 1) exp(−(half − |s|)/width) (inverse CDF of ρ).
    ``n`` must be even so that s = 0 is a node.
    """
    s = np.linspace(0.0, half, 4001)
    rho = 1.0 + (ratio - 1.0) * np.exp(-(half - s) / width)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(s))])
    levels = np.linspace(0.0, cdf[-1], n // 2 + 1)
    right = np.interp(levels, cdf, s)
    right[0], right[-1] = 0.0, half
    return np.concatenate([-right[:0:-1], right])


def ribbon_mesh(L: float, resolution: Resolution, *, grading: tuple[float, float] = (4.0, 2.0),
                quarter: bool = False) -> MeshTri:
    """Structured triangulation of [−L̃/2, L̃/2] × [−½, ½] with ≈ ``resolution.n_triangles(L)`` triangles.

    Graded towards the clamps (x-spacing ``grading[0]`` times finer within ≈ 0.4 W of them) and the
    free edges (y-spacing ``grading[1]`` times finer within ≈ 0.15 W); diagonals are flipped by
    quadrant so that the mesh is invariant under x → −x and y → −y.  ``quarter=True``: only the
    quadrant [0, L̃/2] × [0, ½] of that same mesh (node for node, a quarter of the triangles).
    """
    N = resolution.n_triangles(L)
    nx = max(2, 2 * round(math.sqrt(N * L / 2.0) / 2.0))
    ny = max(2, 2 * round(N / (2.0 * nx) / 2.0))
    xs = _graded_nodes(nx, L / 2.0, grading[0], 0.4)
    ys = _graded_nodes(ny, 0.5, grading[1], 0.15)
    if quarter:
        xs, ys = xs[nx // 2:], ys[ny // 2:]
        nx, ny = nx // 2, ny // 2
    X, Yg = np.meshgrid(xs, ys, indexing="ij")
    p = np.vstack([X.ravel(), Yg.ravel()])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    i, j = i.ravel(), j.ravel()
    a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
    xc = 0.5 * (xs[i] + xs[i + 1])
    yc = 0.5 * (ys[j] + ys[j + 1])
    same = xc * yc > 0.0  # diagonal a–c in quadrants I and III, b–d in II and IV
    t1 = np.where(same, np.vstack([a, b, c]), np.vstack([a, b, d]))
    t2 = np.where(same, np.vstack([a, c, d]), np.vstack([b, c, d]))
    return MeshTri(p, np.hstack([t1, t2]))


# -------------------------------------------------------------------------------------------- problem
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


# --------------------------------------------------------------------------------------------- newton
@dataclass
class NewtonResult:
    """Outcome of ``newton``: the iterate and an honest account of the iterations."""

    q: np.ndarray
    converged: bool
    iterations: int
    residual: float
    residual_history: list[float]
    enthalpy_history: list[float]
    step_history: list[float]
    message: str


def _line_search(
    problem: RelaxedProblem, q: np.ndarray, d: np.ndarray, g0: np.ndarray, max_evals: int = 30
) -> tuple[float, np.ndarray]:
    """Step α along d with |φ′(α)| ≤ ¼|φ′(0)| for the convex φ(α) = U(q + αd) (φ′ monotone).

    Tries α = 1; while φ′(α) < −¼|φ′(0)| the step is doubled (NOTE: this expansion matters: at the
    degenerate, non-quadratic minimum of the wrinkled zone plain Newton steps only converge linearly,
    with ratio ≈ 2/3 as for x⁴); then safeguarded regula falsi (Illinois) on φ′ within the bracket.
    Returns (α, ∇U(q + αd)).
    """
    dphi0 = float(g0 @ d)
    tol = 0.25 * abs(dphi0)
    lo, flo = 0.0, dphi0
    alpha = 1.0
    galpha = problem.gradient(q + alpha * d)
    fa = float(galpha @ d)
    n = 1
    while fa < -tol and n < max_evals // 2:
        lo, flo = alpha, fa
        alpha *= 2.0
        galpha = problem.gradient(q + alpha * d)
        fa = float(galpha @ d)
        n += 1
    if abs(fa) <= tol or fa < 0.0:
        return alpha, galpha
    hi, fhi = alpha, fa
    side = 0
    best = (abs(fa), alpha, galpha)
    while n < max_evals:
        alpha = (lo * fhi - hi * flo) / (fhi - flo)
        galpha = problem.gradient(q + alpha * d)
        fa = float(galpha @ d)
        n += 1
        if abs(fa) < best[0]:
            best = (abs(fa), alpha, galpha)
        if abs(fa) <= tol:
            break
        if fa < 0.0:
            lo, flo = alpha, fa
            if side == -1:  # Illinois modification: halve the stale end's value
                fhi *= 0.5
            side = -1
        else:
            hi, fhi = alpha, fa
            if side == 1:
                flo *= 0.5
            side = 1
    return best[1], best[2]


def newton(
    problem: RelaxedProblem,
    q0: np.ndarray,
    *,
    force_scale: float,
    rtol: float = RTOL,
    max_iterations: int = MAX_ITERATIONS,
    regularization: float = REGULARIZATION,
    deadline: float | None = None,
    linear_solver: _SPDSolver | None = None,
) -> NewtonResult:
    """Semismooth Newton with line search for the convex C¹ enthalpy of ``problem``.

    Parameters
    ----------
    problem : RelaxedProblem
    q0 : ndarray, shape (n,)
        Initial guess.
    force_scale : float
        ‖R‖₂ of a reference nodal force vector; converged iff ‖∇U‖₂ ≤ rtol · force_scale.
    rtol, max_iterations, regularization : float, int, float
        Tolerance, iteration bound, and δ of the Newton-matrix regularization.
    deadline : float, optional
        ``time.perf_counter()`` value after which no new iteration is started (a cost bound: the
        result then says converged = False and why).
    linear_solver : _SPDSolver, optional
        Reused between calls to keep CHOLMOD's symbolic analysis.
    """
    solver = linear_solver or _SPDSolver()
    q = q0.copy()
    g = problem.gradient(q)
    res_hist = [float(np.linalg.norm(g)) / force_scale]
    U_hist = [problem.enthalpy(q)]
    steps: list[float] = []
    converged = res_hist[-1] <= rtol
    it = 0
    message = "converged" if converged else ""
    while not converged and it < max_iterations:
        if deadline is not None and time.perf_counter() > deadline:
            message = f"time budget exhausted after {it} iterations (residual {res_hist[-1]:.1e} > {rtol:.0e})"
            break
        # blending band κ of the tangent (relaxed.tangent): wide while far from the solution, then
        # shrunk; κ = 0 (the exact generalized Hessian) once the residual is below 1e3·rtol.
        r = res_hist[-1]
        kappa = next((k for thr, k in BLEND_SCHEDULE if r > thr * rtol), 0.0)
        K = problem.hessian(q, regularization, kappa)
        try:
            d = -solver.solve(K, g)
        except RuntimeError as exc:  # singular factor
            message = f"linear solve failed: {exc}"
            break
        if not np.all(np.isfinite(d)) or float(g @ d) >= 0.0:
            message = "Newton direction is not a descent direction"
            break
        alpha, g = _line_search(problem, q, d, g)
        q = q + alpha * d
        it += 1
        steps.append(alpha)
        res_hist.append(float(np.linalg.norm(g)) / force_scale)
        U_hist.append(problem.enthalpy(q))
        converged = res_hist[-1] <= rtol
    if converged:
        message = message or "converged"
    elif not message:
        message = f"not converged after {it} iterations"
    return NewtonResult(q, converged, it, res_hist[-1], res_hist, U_hist, steps, message)


@dataclass
class ContinuationResult(NewtonResult):
    """Outcome of ``continuation``: the final iterate, judged on the *exact* relaxed enthalpy.

    ``residual`` is ‖Pᵀ∇U_exact‖₂ / force_scale at ``q``; ``stages`` has one record per stage
    (η, h, iterations, final smoothed residual, exact residual, exact enthalpy, message); the
    histories concatenate those of the stages (residual and enthalpy of the energy being minimized).
    """

    stages: list[dict[str, Any]] = field(default_factory=list)


def continuation(
    problem: RelaxedProblem,
    q0: np.ndarray,
    *,
    force_scale: float,
    strain_scale: float,
    rtol: float = RTOL,
    etas: tuple[float, ...] = ETA_SCHEDULE,
    stage_rtol: float = STAGE_RTOL,
    stage_max_iterations: int = STAGE_MAX_ITERATIONS,
    polish_iterations: int = POLISH_ITERATIONS,
    regularization: float = CONTINUATION_REGULARIZATION,
    deadline: float | None = None,
) -> ContinuationResult:
    """Minimize the exact relaxed enthalpy by continuation on the smoothed density, then polish.

    For η in ``etas`` (decreasing) Newton minimizes U_h, the enthalpy with the C^∞ density
    ``relaxed.smoothed_energy`` of width h = η·``strain_scale``, warm started from the previous stage,
    to ‖∇U_h‖ ≤ ``stage_rtol``·force_scale (``rtol`` on the last stage).  U_h is convex with a
    Lipschitz Hessian, so Newton converges quadratically once near its minimizer; U_h decreases
    monotonically to U as h ↓ 0 (φ_h ≥ φ_h′ ≥ (t)₊² for h ≥ h′), and the minimizer moves by O(h).
    Convergence is then judged on the exact relaxed enthalpy: if ‖Pᵀ∇U‖ > rtol·force_scale, at most
    ``polish_iterations`` semismooth Newton steps on the exact density follow, and the iterate of lowest
    exact residual is returned.

    Parameters
    ----------
    problem : RelaxedProblem
        The exact problem (``smoothing`` = 0).
    q0 : ndarray, shape (n,)
        Initial guess (the planar solution in ``solve_tension_field``).
    force_scale, strain_scale : float
        ‖R‖₂ of the reference forces (as in ``newton``), and the strain scale e_ref (T̃ for the ribbon).
    rtol, etas, stage_rtol, stage_max_iterations, polish_iterations, regularization, deadline
        Tolerances, schedule and bounds (module constants); δ of the Newton matrix; wall-time bound.

    References
    ----------
    Smoothing-plus-continuation for nonsmooth convex minimization: Chen & Mangasarian, Comput. Optim.
    Appl. 5, 97 (1996) (the softplus "neural network" smoothing of the plus function).
    """
    solver = _SPDSolver()
    q = q0.copy()
    res_hist: list[float] = []
    U_hist: list[float] = []
    steps: list[float] = []
    stages: list[dict[str, Any]] = []
    its = 0
    message = ""
    for k, eta in enumerate(etas):
        h = eta * strain_scale
        pb = problem.with_material(problem.material, h)
        last = k == len(etas) - 1
        r = newton(pb, q, force_scale=force_scale, rtol=rtol if last else stage_rtol,
                   max_iterations=stage_max_iterations, regularization=regularization,
                   deadline=deadline, linear_solver=solver)
        q = r.q
        its += r.iterations
        res_hist += r.residual_history
        U_hist += r.enthalpy_history
        steps += r.step_history
        g_exact = float(np.linalg.norm(problem.gradient(q))) / force_scale
        stages.append({"eta": eta, "h": h, "iterations": r.iterations, "residual_smoothed": r.residual,
                       "residual_exact": g_exact, "enthalpy_exact": problem.enthalpy(q),
                       "message": r.message})
        if "time budget" in r.message:
            message = f"stage η = {eta:.0e}: {r.message}"
            break
    residual = float(np.linalg.norm(problem.gradient(q))) / force_scale
    if residual > rtol and not message and polish_iterations > 0:
        r = newton(problem, q, force_scale=force_scale, rtol=rtol, max_iterations=polish_iterations,
                   regularization=regularization, deadline=deadline, linear_solver=solver)
        its += r.iterations
        res_hist += r.residual_history
        U_hist += r.enthalpy_history
        steps += r.step_history
        stages.append({"eta": 0.0, "h": 0.0, "iterations": r.iterations, "residual_smoothed": r.residual,
                       "residual_exact": r.residual, "enthalpy_exact": r.enthalpy_history[-1],
                       "message": "exact-density polish: " + r.message})
        if r.residual < residual:
            q, residual = r.q, r.residual
    converged = residual <= rtol
    if converged:
        message = f"converged (exact-density residual {residual:.1e} ≤ {rtol:.0e} after η = {etas[-1]:.0e})"
    elif not message:
        message = f"not converged: exact-density residual {residual:.1e} > {rtol:.0e} after {its} iterations"
    return ContinuationResult(q, converged, its, residual, res_hist, U_hist, steps, message, stages)


# ------------------------------------------------------------------------------------------- sampling
class StructuredFinder:
    """Element containing each point, for a mesh built by ``ribbon_mesh`` (tensor grid, flipped diagonals).

    NOTE: replaces skfem's generic ``element_finder`` (a k-d tree plus trial inversions), which took
    8 s for the 2·10⁵ sampled points of ``_observables`` on the ci−1 mesh; here: two ``searchsorted``.
    Points outside the rectangle are assigned to the nearest boundary cell (as the clamping of i, j).
    """

    def __init__(self, mesh: MeshTri) -> None:
        self.xs = np.unique(mesh.p[0])
        self.ys = np.unique(mesh.p[1])
        self.nx, self.ny = self.xs.size - 1, self.ys.size - 1
        if 2 * self.nx * self.ny != mesh.t.shape[1]:
            raise ValueError("StructuredFinder needs a mesh from ribbon_mesh (a structured grid)")

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(self.xs, x, side="right") - 1, 0, self.nx - 1)
        j = np.clip(np.searchsorted(self.ys, y, side="right") - 1, 0, self.ny - 1)
        sx = (x - self.xs[i]) / (self.xs[i + 1] - self.xs[i])
        sy = (y - self.ys[j]) / (self.ys[j + 1] - self.ys[j])
        xc = 0.5 * (self.xs[i] + self.xs[i + 1])
        yc = 0.5 * (self.ys[j] + self.ys[j + 1])
        same = xc * yc > 0.0  # as in ribbon_mesh: t1 = (a, b, c) below the diagonal a–c, else (a, b, d)
        first = np.where(same, sy <= sx, sx + sy <= 1.0)
        k = i * self.ny + j
        return np.where(first, k, k + self.nx * self.ny)


class PointEvaluator:
    """Values and gradients of a P2 vector field at arbitrary points of the (reference) mesh.

    ``finder`` maps points (x, y) to element indices; default: skfem's generic element finder.
    """

    def __init__(self, basis: Any, finder: Any = None) -> None:
        self.basis = basis
        self._finder = finder if finder is not None else basis.mesh.element_finder(mapping=basis.mapping)

    def __call__(self, u: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """u(x, y), shape (2, n), and ∇u, shape (2, 2, n) with [i, j] = ∂u_i/∂x_j."""
        x = np.atleast_1d(np.asarray(x, dtype=float)).ravel()
        y = np.atleast_1d(np.asarray(y, dtype=float)).ravel()
        cells = self._finder(x, y)
        X = np.vstack([x, y])
        pts = self.basis.mapping.invF(X[:, :, np.newaxis], tind=cells)
        val = np.zeros((2, x.size))
        grad = np.zeros((2, 2, x.size))
        for k in range(self.basis.Nbfun):
            phi = self.basis.elem.gbasis(self.basis.mapping, pts, k, tind=cells)[0]
            coef = u[self.basis.element_dofs[k, cells]]
            val += np.asarray(phi)[..., 0] * coef
            grad += phi.grad[..., 0] * coef
        return val, grad


class MirroredEvaluator:
    """A :class:`PointEvaluator` of a quarter-sheet solution, extended to the full sheet by symmetry.

    u_x is odd in x and even in y, u_y even in x and odd in y (the mirror symmetries of the clamped,
    loaded ribbon); hence ∂_j u_i(x, y) = s_i s_j ∂_j u_i(|x|, |y|) with s = (sign x, sign y).
    """

    def __init__(self, quarter: PointEvaluator) -> None:
        self.quarter = quarter

    def __call__(self, u: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.atleast_1d(np.asarray(x, dtype=float)).ravel()
        y = np.atleast_1d(np.asarray(y, dtype=float)).ravel()
        s = np.vstack([np.where(x < 0.0, -1.0, 1.0), np.where(y < 0.0, -1.0, 1.0)])
        val, grad = self.quarter(u, np.abs(x), np.abs(y))
        return val * s, grad * s[:, None, :] * s[None, :, :]


def _gamma(grad: np.ndarray) -> np.ndarray:
    return np.stack([grad[0, 0], grad[1, 1], grad[0, 1] + grad[1, 0]])


# --------------------------------------------------------------------------------------- ribbon set-up
def _ribbon_problem(scene: Scene, mesh: MeshTri, quarter: bool = False) -> tuple[RelaxedProblem, dict[str, Any]]:
    """Reduced problem for the ribbon: clamps at x = ±L̃/2, load or displacement control.

    ``quarter``: ``mesh`` is the quadrant [0, L̃/2] × [0, ½] with the symmetry conditions u_x = 0 on
    x = 0 and u_y = 0 on y = 0, one clamp, and a quarter of the work (Work/4 = ½ T W a).
    """
    basis = Basis(mesh, ElementVector(ElementTriP2()), intorder=4)
    N = basis.N
    ix, iy = basis.split_indices()
    xd = basis.doflocs[0]
    half = scene.L / 2.0
    tol = 1e-9 * scene.L
    right = np.abs(xd - half) < tol
    left = np.abs(xd + half) < tol
    comp = np.zeros(N, dtype=int)
    comp[iy] = 1
    clamp = right | left
    fixed = np.zeros(N, dtype=bool)
    u0 = np.zeros(N)
    if quarter:
        fixed |= (np.abs(xd) < tol) & (comp == 0)
        fixed |= (np.abs(basis.doflocs[1]) < tol) & (comp == 1)
    if scene.clamp == "clamped":
        fixed |= clamp & (comp == 1)
    elif not quarter:
        # sliding grips: u_y free; pin u_y at the centre DOF to remove the rigid y-translation
        # (u_y(0, 0) = 0 by the y → −y symmetry of the problem).
        centre = np.flatnonzero(comp == 1)[np.argmin(np.hypot(*basis.doflocs[:, comp == 1]))]
        fixed[centre] = True
    xdofs = clamp & (comp == 0)
    fixed |= xdofs
    if scene.loading == "displacement":
        u0[right & (comp == 0)] = scene.T * half
        u0[left & (comp == 0)] = -scene.T * half
    free = np.flatnonzero(~fixed)
    n_free = free.size
    rows = [free]
    cols = [np.arange(n_free)]
    vals = [np.ones(n_free)]
    f = np.zeros(n_free + (1 if scene.loading == "load" else 0))
    if scene.loading == "load":
        rd = np.flatnonzero(right & (comp == 0))
        ld = np.flatnonzero(left & (comp == 0))
        rows += [rd, ld]
        cols += [np.full(rd.size, n_free), np.full(ld.size, n_free)]
        vals += [np.ones(rd.size), -np.ones(ld.size)]
        # Work = 2 T W a (Eq. 2 with the symmetric grip u_x(±L/2) = ±a; W = 1); the quarter holds ¼ of it
        f[n_free] = (0.5 if quarter else 2.0) * scene.T
    P = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(N, f.size)
    ).tocsr()
    problem = RelaxedProblem(basis=basis, nu=scene.nu, Y=1.0, P=P, u0=u0, f=f)
    info = {"right_x": np.flatnonzero(right & (comp == 0)), "clamp_dofs": np.flatnonzero(fixed & clamp),
            "n_free": n_free, "comp": comp, "quarter": quarter}
    return problem, info


def _hooke_solution(problem: RelaxedProblem) -> np.ndarray:
    """Planar (Hookean) minimizer: one exact Newton step of the quadratic Hookean enthalpy from 0."""
    hooke = problem.with_material("hooke")
    q = np.zeros(problem.f.size)
    return -_SPDSolver().solve(hooke.hessian(q), hooke.gradient(q))


def _random_contraction(scene: Scene, problem: RelaxedProblem, info: dict[str, Any]) -> np.ndarray:
    """Seeded smooth extra transverse contraction δu_y = −A T̃ y · b(x) · (1 + ¼ Σ_k c_k cos(kπy)).

    b(x) = sin²(π(x + L̃/2)/L̃) vanishes at the clamps, so the clamp conditions are kept; A ∈ [0.5, 2).
    Returned in reduced coordinates (zero on grip unknowns).
    """
    rng = np.random.default_rng(scene.seed)
    xd, yd = problem.basis.doflocs
    A = rng.uniform(0.5, 2.0)
    ck = rng.normal(size=3)
    shape = 1.0 + 0.25 * sum(c * np.cos((k + 1) * np.pi * yd) for k, c in enumerate(ck))
    bx = np.sin(np.pi * (xd + scene.L / 2.0) / scene.L) ** 2
    du = np.where(info["comp"] == 1, -A * scene.T * yd * bx * shape, 0.0)
    dq = problem.PT @ du
    return dq


# -------------------------------------------------------------------------------------- observables
def _first_zero_from_clamp(x: np.ndarray, s: np.ndarray) -> float:
    """Distance from the clamp x[0] to the first sign change (+ → ≤ 0) of s along x (linear interp.).

    ``x`` runs from the clamp inwards.  Returns nan if s stays positive.
    """
    neg = np.flatnonzero(s <= 0.0)
    if neg.size == 0 or neg[0] == 0:
        return float("nan")
    k = neg[0]
    x0, x1, s0, s1 = x[k - 1], x[k], s[k - 1], s[k]
    xz = x0 + (x1 - x0) * s0 / (s0 - s1)
    return float(abs(xz - x[0]))


def _observables(
    scene: Scene,
    problem: RelaxedProblem,
    u: np.ndarray,
    u_plane: np.ndarray,
    ev: PointEvaluator | MirroredEvaluator,
    sheet: MeshTri,
    n_x: int = 401,
    n_y: int = 101,
) -> tuple[dict[str, float], dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Scalars and profiles of the relaxed solution u (full DOFs) and the planar one u_plane.

    ``ev`` evaluates on the full sheet; ``sheet`` is the full-sheet mesh of the zone map.
    """
    nu, T, L = scene.nu, scene.T, scene.L
    half = L / 2.0
    # --- x*: first zero, from each clamp, of the Hookean trial σ_yy(x, 0) = (ε_yy + ν ε_xx)/(1−ν²)
    # (positive exactly where the midline is taut; = the relaxed σ_yy there; ≤ 0 where wrinkled).
    xs = np.linspace(half, 0.0, 8001)
    xstar = {}
    for name, uu in (("tft", u), ("plane", u_plane)):
        vals = []
        for sgn in (1.0, -1.0):
            _, gr = ev(uu, sgn * xs, np.zeros_like(xs))
            gam = _gamma(gr)
            vals.append(_first_zero_from_clamp(sgn * xs, relaxed.hooke_stress(gam, nu)[1]))
        xstar[name] = 0.5 * (vals[0] + vals[1])
    # --- regimes and compression check at the quadrature points
    gam_q = problem.strain(u)
    reg = relaxed.classify(gam_q, nu)
    dx = problem.dx
    area = float(dx.sum())
    sig_q = relaxed.stress(gam_q, nu)
    # minor principal stress: principal values of σ via the same routine (σ_xy doubled)
    _, s2, _, _ = relaxed.principal_strains(np.stack([sig_q[0], sig_q[1], 2.0 * sig_q[2]]))
    sig_min = float(s2.min())
    gam_p = problem.strain(u_plane)
    sp_ = relaxed.hooke_stress(gam_p, nu)
    _, s2p, _, _ = relaxed.principal_strains(np.stack([sp_[0], sp_[1], 2.0 * sp_[2]]))
    # --- profiles on a grid in x: Δ̃(x), Φ² from slaving and from the wrinkling strain
    xg = np.linspace(-half, half, n_x)
    ytop = np.full_like(xg, 0.5)
    uv_bot, _ = ev(u, xg, -ytop)
    uv_top, _ = ev(u, xg, ytop)
    Delta = uv_bot[1] - uv_top[1]
    uvp_bot, _ = ev(u_plane, xg, -ytop)
    uvp_top, _ = ev(u_plane, xg, ytop)
    Delta_plane = uvp_bot[1] - uvp_top[1]
    yg = np.linspace(-0.5, 0.5, n_y)
    XX, YY = np.meshgrid(xg, yg, indexing="ij")
    _, gr = ev(u, XX.ravel(), YY.ravel())
    gam = _gamma(gr)
    wasted = -(gam - relaxed.elastic_strain(gam, nu))[1].reshape(n_x, n_y)  # = ½⟨(∂_yζ)²⟩ ≥ 0
    Phi2_strain = np.trapezoid(wasted, yg, axis=1)
    # element zone map: regime at the element centroid
    cent = sheet.p[:, sheet.t].mean(axis=1)
    _, grc = ev(u, cent[0], cent[1])
    zone = relaxed.classify(_gamma(grc), nu).astype(float)
    i0 = n_x // 2
    scalars = {
        "x_star": xstar["tft"],
        "x_star_plane": xstar["plane"],
        "U": float("nan"),  # filled by the caller
        "sigma_min_over_T": sig_min / T,
        "sigma_min_plane_over_T": float(s2p.min()) / T,
        "compression_violation": max(0.0, -sig_min) / T,
        "taut_fraction": float(dx[reg == relaxed.TAUT].sum()) / area,
        "wrinkled_fraction": float(dx[reg == relaxed.WRINKLED].sum()) / area,
        "slack_fraction": float(dx[reg == relaxed.SLACK].sum()) / area,
        "Delta_0": float(Delta[i0]),
        "Delta_plane_0": float(Delta_plane[i0]),
        "Phi2_slaving_0": float(Delta[i0] - nu * T),
        "Phi2_strain_0": float(Phi2_strain[i0]),
    }
    profiles = {
        "Delta": (xg, Delta),
        "Delta_plane": (xg, Delta_plane),
        "Phi2_slaving": (xg, Delta - nu * T),
        "Phi2_strain": (xg, Phi2_strain),
        "phi2_direct": (xg, Phi2_strain),
        "zone_map": (np.arange(zone.size, dtype=float), zone),
    }
    return scalars, profiles


# ---------------------------------------------------------------------------------------------- solve
def solve_tension_field(
    scene: Scene,
    resolution: Resolution,
    *,
    rtol: float = RTOL,
    max_iterations: int = MAX_ITERATIONS,
    regularization: float | None = None,
    initial: str = "planar",
    grading: tuple[float, float] = (4.0, 2.0),
    time_budget: float | None = None,
    method: str = "continuation",
    etas: tuple[float, ...] = ETA_SCHEDULE,
    quarter: bool = True,
    _deadline: float | None = None,
) -> Solution:
    """Tension-field solution of ``scene`` (state "tension_field") with solver options exposed.

    Parameters
    ----------
    method : {"continuation", "newton"}
        ``continuation`` (default): smoothed-density continuation over ``etas`` then the exact check
        (``continuation``); ``newton``: semismooth Newton on the exact density from the start (the
        earlier method, which stalls on meshes ≳ 3000 triangles; kept for comparison).
    regularization : float, optional
        δ of the Newton matrix; default ``CONTINUATION_REGULARIZATION`` or ``REGULARIZATION``.
    initial : {"planar", "zero", "sequenced"}
        Initial guess: the planar (Hookean) minimizer, or the zero displacement (plus the lift).
        ``scene.seed ≠ 0`` adds a seeded random transverse contraction (``_random_contraction``).
    quarter : bool
        Solve on the quadrant [0, L̃/2] × [0, ½] of the same mesh with the mirror conditions (default;
        exact, see the module docstring) or on the full sheet.
    time_budget : float, optional
        Wall-time bound in seconds for the whole call (coarser sequencing levels included); default
        ``default_time_budget(n_triangles)``.  When it runs out the iterate reached so far is returned
        with ``meta.converged = False`` and the reason in ``meta.message``.
    Other parameters: see the module docstring.
    """
    if method not in ("continuation", "newton"):
        raise ValueError(f"method must be 'continuation' or 'newton', got {method!r}")
    if regularization is None:
        regularization = CONTINUATION_REGULARIZATION if method == "continuation" else REGULARIZATION
    t0 = time.perf_counter()
    seq_iterations = 0
    sheet = ribbon_mesh(scene.L, resolution, grading=grading)
    mesh = ribbon_mesh(scene.L, resolution, grading=grading, quarter=True) if quarter else sheet
    mult = 4.0 if quarter else 1.0  # the quarter holds a quarter of the energy
    if time_budget is None:
        time_budget = default_time_budget(int(mesh.t.shape[1]))
    deadline = t0 + time_budget if _deadline is None else min(_deadline, t0 + time_budget)
    problem, info = _ribbon_problem(scene, mesh, quarter)
    q_plane = _hooke_solution(problem)
    hooke = problem.with_material("hooke")
    u_plane = hooke.full(q_plane)
    reaction = hooke.internal_force(u_plane)[info["clamp_dofs"]]
    force_scale = float(np.linalg.norm(reaction))
    if initial == "sequenced" and resolution.n_triangles(scene.L) > SEQUENCE_BASE_TRIANGLES \
            and resolution.level > -6:
        coarse = solve_tension_field(scene.replace(seed=0), Resolution(resolution.tier, resolution.level - 1),
                                     rtol=rtol, max_iterations=max_iterations,
                                     regularization=regularization, initial="sequenced", grading=grading,
                                     time_budget=time_budget, _deadline=deadline, method=method,
                                     etas=etas, quarter=quarter)
        seq_iterations = coarse.meta.iterations + coarse.meta.extra.get("sequence_iterations", 0)
        xd, yd = problem.basis.doflocs
        uc = coarse.sample_displacement(xd, yd)
        u_init = np.where(info["comp"] == 0, uc[0], uc[1])
        # P has one unit entry per row (free DOF or ±1 on a grip): PᵀP is diagonal
        weights = np.asarray(problem.P.multiply(problem.P).sum(axis=0)).ravel()
        q0 = (problem.PT @ (u_init - problem.u0)) / weights
    elif initial in ("planar", "sequenced"):
        q0 = q_plane.copy()
    elif initial == "zero":
        q0 = np.zeros_like(q_plane)
    else:
        raise ValueError(f"initial must be 'planar', 'sequenced' or 'zero', got {initial!r}")
    if scene.seed != 0:
        q0 = q0 + _random_contraction(scene, problem, info)
    stages: list[dict[str, Any]] = []
    if method == "continuation":
        cres = continuation(problem, q0, force_scale=force_scale, strain_scale=scene.T, rtol=rtol, etas=etas,
                            regularization=regularization, deadline=deadline)
        stages = cres.stages
        res: NewtonResult = cres
    else:
        res = newton(problem, q0, force_scale=force_scale, rtol=rtol, max_iterations=max_iterations,
                     regularization=regularization, deadline=deadline)
    u = problem.full(res.q)
    ev: PointEvaluator | MirroredEvaluator = PointEvaluator(problem.basis, StructuredFinder(mesh))
    if quarter:
        ev = MirroredEvaluator(ev)
    scalars, profiles = _observables(scene, problem, u, u_plane, ev, sheet)
    U = mult * problem.enthalpy(res.q)
    U_plane = mult * hooke.enthalpy(q_plane)
    scalars["U"] = U
    scalars["U_plane"] = U_plane
    fint = problem.internal_force(u)
    # clamp reaction per unit width (W = 1); the quarter's clamp is half the width
    realized = (2.0 if quarter else 1.0) * float(fint[info["right_x"]].sum())
    nu = scene.nu

    def sample_stress(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        _, gr = ev(u, x, y)
        return relaxed.stress(_gamma(gr), nu)

    def sample_displacement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        val, _ = ev(u, x, y)
        return np.vstack([val, np.zeros(val.shape[1])])

    meta = SolveMeta(
        solver="fem",
        converged=res.converged,
        iterations=res.iterations,
        residual=res.residual,
        n_dofs=problem.basis.N,
        wall_time=time.perf_counter() - t0,
        message=res.message,
        extra={
            "residual_definition": "||P^T grad U||_2 / ||clamp reactions of the planar solution||_2, "
                                   "U the exact relaxed enthalpy",
            "method": method,
            "stages": stages,
            "etas": tuple(etas) if method == "continuation" else (),
            "rtol": rtol,
            "regularization": regularization,
            "time_budget_s": time_budget,
            "residual_history": res.residual_history,
            "enthalpy_history": res.enthalpy_history,
            "step_history": res.step_history,
            "n_triangles": int(sheet.t.shape[1]),
            "n_triangles_solved": int(mesh.t.shape[1]),
            "quarter": quarter,
            "initial": initial,
            "sequence_iterations": seq_iterations,
            "zone_codes": dict(relaxed.REGIME_NAMES),
        },
    )
    x_phi, phi2 = profiles["phi2_direct"]

    def confinement(x: np.ndarray) -> np.ndarray:
        """Φ²(x) read off the wrinkling strain (Eq. 9), interpolated on the profile's grid."""
        return np.interp(np.asarray(x, dtype=float), x_phi, phi2)

    return Solution(
        scene=scene,
        resolution=resolution,
        meta=meta,
        points=sheet.p.T.copy(),
        triangles=sheet.t.T.copy(),
        sample_stress=sample_stress,
        sample_displacement=sample_displacement,
        energy=U,
        realized_tension=realized,
        reference_planar_energy=U_plane,
        confinement=confinement,
        diagnostics=scalars,
        profiles=profiles,
    )


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """State "tension_field" of the FEM solver (``solvers.api`` interface).

    Continuation on the smoothed relaxed density from the planar initial guess (``continuation``),
    within the wall-time bound ``default_time_budget``.  Convergence (exact-density residual ≤ RTOL)
    is reported in ``meta``, never assumed.
    """
    return solve_tension_field(scene, resolution, initial="planar", method="continuation")
