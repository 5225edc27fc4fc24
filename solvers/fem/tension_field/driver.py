"""The fem tension-field state's solve (:func:`solve_tension_field`): mesh, start, Newton, the Solution.

The model, the solver and its cost bound are described in :mod:`solvers.fem.tension_field`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from solvers.api import Resolution, Scene, SolveMeta, Solution, budget_clock
from solvers.fem import relaxed
from solvers.fem.mesh import TENSION_FIELD_GRADING, DensityGrading, GradedRectangle, ribbon_mesh
from solvers.fem.semismooth import (
    CONTINUATION_REGULARIZATION,
    ETA_SCHEDULE,
    SEMISMOOTH_MAX_ITERATIONS,
    SEMISMOOTH_REGULARIZATION,
    SEMISMOOTH_RTOL,
    SemismoothResult,
    continuation,
    semismooth_newton,
)
from solvers.fem.relaxed_problem import RelaxedProblem, hooke_solution
from solvers.fem.ribbon import relaxed_ribbon_problem
from solvers.fem.sampling import MirroredEvaluator, PointEvaluator, StructuredLocator
from solvers.fem.tension_field.diagnostics import tension_field_diagnostics

__all__ = ["default_time_budget", "tension_field_grid", "solve", "solve_tension_field"]

#: Mesh sequencing: solve first on coarser meshes (level − 1, …) down to this many triangles.
SEQUENCE_BASE_TRIANGLES = 1000
#: Cost bound of one ``solve_tension_field`` call (CPU seconds of the solving thread,
#: ``solvers.api.budget_clock``, so the machine's load does not change the rows; all sequencing levels):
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
    """CPU-time bound (s) of a solve on ``n_triangles`` triangles (see ``TIME_BUDGET_PER_TRIANGLE``)."""
    return min(TIME_BUDGET_MAX, max(TIME_BUDGET_MIN, TIME_BUDGET_PER_TRIANGLE * n_triangles))


def tension_field_grid(
    L: float,
    resolution: Resolution,
    *,
    quarter: bool = False,
    grading: DensityGrading = TENSION_FIELD_GRADING,
) -> GradedRectangle:
    """The tension-field mesh: ≈ ``resolution.n_triangles(L)`` triangles on the full sheet, graded
    towards the clamps and the free edges (``grading``), mirror symmetric; ``quarter=True``: the
    quadrant [0, L̃/2] × [0, ½] of that same mesh (node for node, a quarter of the triangles).

    NOTE: the blocked triangle numbering is the one the state was measured with (``mesh`` docstring).
    """
    return ribbon_mesh(L, resolution.n_triangles(L), quarter=quarter, grading=grading, blocked=True)


def random_contraction(scene: Scene, problem: RelaxedProblem, info: dict[str, Any]) -> np.ndarray:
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


# ---------------------------------------------------------------------------------------------- solve
def solve_tension_field(
    scene: Scene,
    resolution: Resolution,
    *,
    rtol: float = SEMISMOOTH_RTOL,
    max_iterations: int = SEMISMOOTH_MAX_ITERATIONS,
    regularization: float | None = None,
    initial: str = "planar",
    grading: DensityGrading = TENSION_FIELD_GRADING,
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
        δ of the Newton matrix; default ``CONTINUATION_REGULARIZATION`` or ``SEMISMOOTH_REGULARIZATION``.
    initial : {"planar", "zero", "sequenced"}
        Initial guess: the planar (Hookean) minimizer, or the zero displacement (plus the lift).
        ``scene.seed ≠ 0`` adds a seeded random transverse contraction (``random_contraction``).
    quarter : bool
        Solve on the quadrant [0, L̃/2] × [0, ½] of the same mesh with the mirror conditions (default;
        exact, see the module docstring) or on the full sheet.
    grading : DensityGrading
        Mesh grading towards the clamps and the free edges (``tension_field_grid``).
    time_budget : float, optional
        CPU-time bound in seconds (``budget_clock``) for the whole call (coarser sequencing levels
        included); default
        ``default_time_budget(n_triangles)``.  When it runs out the iterate reached so far is returned
        with ``meta.converged = False`` and the reason in ``meta.message``.
    Other parameters: see the module docstring.
    """
    if method not in ("continuation", "newton"):
        raise ValueError(f"method must be 'continuation' or 'newton', got {method!r}")
    if regularization is None:
        continued = method == "continuation"
        regularization = CONTINUATION_REGULARIZATION if continued else SEMISMOOTH_REGULARIZATION
    t0 = time.perf_counter()
    sheet_grid = tension_field_grid(scene.L, resolution, grading=grading)
    grid = tension_field_grid(scene.L, resolution, grading=grading, quarter=True) if quarter else sheet_grid
    mesh = grid.mesh
    if time_budget is None:
        time_budget = default_time_budget(int(mesh.t.shape[1]))
    c0 = budget_clock()  # the budget counts this thread's CPU seconds (solvers.api.budget_clock)
    deadline = c0 + time_budget if _deadline is None else min(_deadline, c0 + time_budget)
    problem, info = relaxed_ribbon_problem(scene, mesh, quarter)
    q_plane = hooke_solution(problem)
    hooke = problem.with_material("hooke")
    u_plane = hooke.full(q_plane)
    reaction = hooke.internal_force(u_plane)[info["clamp_dofs"]]
    force_scale = float(np.linalg.norm(reaction))
    options = dict(rtol=rtol, max_iterations=max_iterations, regularization=regularization, grading=grading,
                   time_budget=time_budget, method=method, etas=etas, quarter=quarter)
    q0, seq_iterations = _initial_guess(scene, resolution, problem, info, q_plane, initial, deadline, options)
    stages: list[dict[str, Any]] = []
    if method == "continuation":
        cres = continuation(problem, q0, force_scale=force_scale, strain_scale=scene.T, rtol=rtol, etas=etas,
                            regularization=regularization, deadline=deadline)
        stages = cres.stages
        res: SemismoothResult = cres
    else:
        res = semismooth_newton(problem, q0, force_scale=force_scale, rtol=rtol,
                                max_iterations=max_iterations, regularization=regularization,
                                deadline=deadline)
    extra = {"stages": stages, "initial": initial, "sequence_iterations": seq_iterations, **options}
    return _solution(scene, resolution, problem, info, hooke, q_plane, u_plane, res, grid, sheet_grid.mesh,
                     extra, t0)


def _initial_guess(scene: Scene, resolution: Resolution, problem: RelaxedProblem, info: dict[str, Any],
                   q_plane: np.ndarray, initial: str, deadline: float, options: dict[str, Any]
                   ) -> tuple[np.ndarray, int]:
    """The start q0 (``initial``: the planar state, zero, or the next coarser level's solution
    interpolated), plus the seeded contraction where ``scene.seed ≠ 0``; and the coarser levels' Newton
    iterations."""
    seq_iterations = 0
    if initial == "sequenced" and resolution.n_triangles(scene.L) > SEQUENCE_BASE_TRIANGLES \
            and resolution.level > -6:
        coarse = solve_tension_field(scene.replace(seed=0), Resolution(resolution.tier, resolution.level - 1),
                                     rtol=options["rtol"], max_iterations=options["max_iterations"],
                                     regularization=options["regularization"], initial="sequenced",
                                     grading=options["grading"], time_budget=options["time_budget"],
                                     _deadline=deadline, method=options["method"], etas=options["etas"],
                                     quarter=options["quarter"])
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
        q0 = q0 + random_contraction(scene, problem, info)
    return q0, seq_iterations


def _solution(scene: Scene, resolution: Resolution, problem: RelaxedProblem, info: dict[str, Any],
              hooke: RelaxedProblem, q_plane: np.ndarray, u_plane: np.ndarray, res: SemismoothResult,
              grid: GradedRectangle, sheet: Any, options: dict[str, Any], t0: float) -> Solution:
    """The Solution of the final iterate ``res.q``: samplers, U and U_plane, the clamp reaction, the
    diagnostics (``diagnostics``) and the SolveMeta."""
    quarter, method, etas = options["quarter"], options["method"], options["etas"]
    mesh = grid.mesh
    mult = 4.0 if quarter else 1.0  # the quarter holds a quarter of the energy
    u = problem.full(res.q)
    ev: PointEvaluator | MirroredEvaluator = PointEvaluator(problem.basis, StructuredLocator(grid))
    if quarter:
        ev = MirroredEvaluator(ev)
    scalars, profiles = tension_field_diagnostics(scene, problem, u, u_plane, ev, sheet)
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
        return relaxed.stress(relaxed.engineering_strain(gr), nu)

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
            "stages": options["stages"],
            "etas": tuple(etas) if method == "continuation" else (),
            "rtol": options["rtol"],
            "regularization": options["regularization"],
            "time_budget_s": options["time_budget"],
            "residual_history": res.residual_history,
            "enthalpy_history": res.enthalpy_history,
            "step_history": res.step_history,
            "n_triangles": int(sheet.t.shape[1]),
            "n_triangles_solved": int(mesh.t.shape[1]),
            "quarter": quarter,
            "initial": options["initial"],
            "sequence_iterations": options["sequence_iterations"],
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
    within the CPU-time bound ``default_time_budget``.  Convergence (exact-density residual ≤ RTOL)
    is reported in ``meta``, never assumed.
    """
    return solve_tension_field(scene, resolution, initial="planar", method="continuation")
