"""Wrinkled state (0 < ε < ε_c) of the ``fem`` solver: a certified local minimum of the FvK enthalpy.

Model (Xin & Davidovitch, Part II, Sec. II, Eqs. 1–3; Secs. III and V): the Föppl–von Kármán plate of
``solvers.fem.fvk`` — small-strain membrane ε_ij = ½(∂_i u_j + ∂_j u_i) + ½ ∂_iζ ∂_jζ with plane-stress
Hooke's law, Kirchhoff bending with B = ε T̃ (units Y W²), rigid grips pulled by T (enthalpy
U = E − 2 T a, load control) or u_x(±L̃/2) = ±T̃L̃/2 (displacement control); clamps u_y = ζ = ∂ₓζ = 0 at
x = ±L̃/2, long edges free.  All of u_x, u_y, ζ are bicubic Bogner–Fox–Schmit fields on one tensor mesh,
graded towards the clamps along x and uniform across the width (``WRINKLE_Y_SHARE``).

Symmetry and branches.  The problem is invariant under x ↦ −x and y ↦ −y.  The solve is done on the
quadrant in a symmetry class: ζ even in x (the wrinkles of Part II, Sec. V, run along the whole length
without a nodal line at x = 0), and ζ even **or** odd in y (``Y_PARITIES``; which one the minimum has
is not known in advance: the number of wrinkles across the width decides it).  Each class is solved,
each gives a ``Branch``; the lower-energy one is returned.  Whatever class was solved, the returned
state is certified in the **full space** (no symmetry): the full-sheet Hessian with the clamps imposed
has no negative (or zero) eigenvalue.  It is block diagonal in the mirror sectors of the symmetric state
(``mirror_sectors``: every field's x- and/or y-parity flipped), so each sector's Hessian is factorized —
a Cholesky factor exists iff it has no negative (or zero) eigenvalue — and otherwise its negative
eigenvalues are counted by Sylvester inertia of a SuperLU LDLᵀ (``fem.eigen.inertia``); the counts add
up to the full sheet's (Sylvester; tested against the assembled full-sheet Hessian).
``meta.converged`` is True only when the reduced Newton converged and that certificate holds.
When the lowest symmetric branch is a saddle (found on ci 0 of the ci default scene: both y-parities have
one negative eigenvalue, a near-free shift of the pattern across the width; and on ci 0 of the benchmark
scene, where the y-odd saddle lies below the certified y-even minimum), it is left along its unstable
direction by a minimization in the half space (ζ even in x, no parity in y, ``escape_class``), which is
certified the same way and listed as a further branch.

Starts (``Scene.start``):
  * ``"threshold"``: the threshold mode of the class (the largest ε-eigenvalue μ of −G v = μ A v about
    the planar state on this mesh, ``fem.eigen``; ε_c = μ₁ is reported) plus seeded noise (10 %);
  * ``"default"``: the threshold mode without noise (the documented path);
  * ``"sine<k>"``: ζ₀ ∝ cos²(πx/L̃) cos(2πk y) in the y-even class, cos²(πx/L̃) sin(2πk y) in the
    y-odd class (k full periods across the width in both);
  * ``"random"``: seeded smooth noise cos²(πx/L̃) Σ_m r_m cos(2πm y + φ_m), m ≤ 20.
  Every seed is scaled to max|ζ₀| = A₀ = λ₀ √(ν T̃)/(2π) (the amplitude–wavelength slaving scale of
  Sec. II.B with Φ² ~ ν T̃, λ₀ = 1/k or 0.2 W); then the in-plane field is relaxed for it and its
  amplitude optimized along the seed (``relaxed_start``: exact, U is a quadratic in c² there).
  The starts are built in ``wrinkled_starts``; the fields are sampled by ``wrinkled_field``.

Unknown scaling: the Newton systems are solved in p = q / s with s = 1/√diag(H_ref) (``SCALINGS``:
"jacobi"), H_ref the linear in-plane stiffness plus, for ζ, B·A + T̃·(tension-scale geometric
stiffness) (``FvKProblem.reference_diagonal``).  That keeps the scaled Hessian's diagonal O(1) for any
ε (the bending part B·A_ii ~ ε T̃ h⁻⁴ shrinks with ε, the tension part does not).  The convergence test
is the Newton decrement (scaling invariant), and the result does not depend on s (tested).  A 1-norm
condition estimate of the scaled Hessian at the solution is reported (``diagnostics``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import scipy.sparse as sp

from solvers.api import (Branch, MinimumCertificate, NotSupported, Resolution, Scene, Solution, SolveMeta,
                         budget_clock, saddle_below_minima)
from solvers.fem.eigen import inertia
from solvers.fem.fvk import FvKProblem, state_parities
from solvers.fem.linalg import SPDSolver, condition_estimate
from solvers.fem.mesh import plate_nodes, tensor_triangles
from solvers.fem.newton import MinimizeResult, minimize
from solvers.fem.plate import HermiteSpace1D
from solvers.fem.wrinkled_field import WrinkledField, prolong, wrinkle_count
from solvers.fem.wrinkled_starts import planar_state, relaxed_start, seed_zeta, threshold_mode

__all__ = [
    "Y_PARITIES",
    "SCALINGS",
    "WRINKLE_Y_SHARE",
    "ROWS_NEEDED",
    "wrinkle_nodes",
    "energy_scale",
    "ClassSolve",
    "solve_class",
    "certify_full_space",
    "mirror_sectors",
    "saddle_to_escape",
    "unstable_direction",
    "solve_wrinkled",
    "solve",
]

#: y-parities of ζ solved (ζ even in x throughout; see module docstring).
Y_PARITIES = (1, -1)
SCALINGS = ("jacobi", "none")
#: ny² ≈ WRINKLE_Y_SHARE · N_rect: more rows across the width than the buckling mesh (0.8), because the
#: wrinkles are finer than the threshold mode and vary slowly along x in the bulk.
WRINKLE_Y_SHARE = 2.0
#: Rows per wavelength this discretization needs for 1 % on λ, A and U, in the harness's convention
#: (``repro/observables/wrinkled.py``): rows per *full period* 2|y⁺ − y⁻|/h, the paper's λ = |y⁺ − y⁻|
#: being the half period.  Measured (benchmarks/RESULTS_wrinkled_fem.md, section 2): one branch
#: (y-even, from sine8, t/W = 4e-5) followed across ci −1, 0, +1 by mesh sequencing; at 10.7 rows per
#: period (5.4 per |y⁺ − y⁻|, ci 0) it differs from the 21.6-row solution (ci +1) by 0.52 % in λ,
#: 0.35 % in A, 2.3e-6 in U and 0.66 % in U_plane − U; with an order ≥ 2 the error of the finer solution
#: is ≤ 1/3 of that difference, so the error at 10.7 rows is < 0.9 % (< 1 %).  At 6.1 rows (ci −1) the
#: branch is not even the same (13 against 11 half-waves; λ off by 14 %).
ROWS_NEEDED = 10.8
#: Relative Newton decrement at which the full-space certificate accepts the gradient as small.
CERTIFICATE_RTOL = 1e-7
#: Nonlinear elimination of the in-plane field in the Newton iteration (``in_plane_relaxation``).
#: NOTE: off.  Measured at t/W = 4e-5, ci −1, start "default": 200 (not converged) and 192 Newton
#: iterations with it, 96 and 107 without; the shifted steps are made for the coupled system.
IN_PLANE_RELAXATION = False
#: When the lowest symmetric branch is a saddle, minimize once more in the half space (``escape_class``),
#: from that saddle displaced along its unstable direction by ESCAPE_MIX of its largest ζ.
ESCAPE = True
ESCAPE_MIX = 0.05
#: Eigenpairs nearest 0 searched for the saddle's unstable direction (``unstable_direction``).
ESCAPE_EIGENPAIRS = 6
#: Mesh sequencing: each solve starts on this level of its tier (at most SEQUENCE_MAX_STEPS below the
#: requested one) and refines level by level (``sequence_levels``).
#: NOTE: off by default (0 steps).  Measured at t/W = 4e-5 on ci −1 (benchmarks/RESULTS_wrinkled_fem.md):
#: started from ci −2, whose rows cannot resolve the wrinkles (it buckles at the grid scale, λ = h), the
#: finer level needed 145 and 67 Newton iterations (after 77 and 76 on ci −2), against 96 and 107 for
#: the direct solve; prolonging a converged coarse state lands in a strongly indefinite region.  Mesh
#: sequencing is used to follow one branch across meshes (``trace``) in the convergence study.
#: Ladders sized from the wavelength instead (5–8 rows per period on the coarse level, ``wrinkled_nested``,
#: issue 19) did not make the fine level a polish either: 48–105 steps there (RESULTS §11).
SEQUENCE_BASE_LEVEL = -2
SEQUENCE_MAX_STEPS = 0
#: Cost bound of one solve (CPU s of the solving thread, ``solvers.api.budget_clock``; all classes); a
#: solve that runs out returns converged = False.
TIME_BUDGET = 600.0


def wrinkle_nodes(L: float, resolution: Resolution) -> tuple[np.ndarray, np.ndarray]:
    """Mesh lines of the wrinkled state: the triangle budget / 2 rectangles (``mesh.plate_nodes``)."""
    return plate_nodes(L, resolution, "graded", y_share=WRINKLE_Y_SHARE)


def energy_scale(scene: Scene) -> float:
    """T̃² L̃: the planar enthalpy's magnitude (−½ T̃² L̃ for a uniform strip), the unit of convergence."""
    return scene.T**2 * scene.L


# --------------------------------------------------------------------------------------- the solves
@dataclass
class ClassSolve:
    """One symmetry class solved from one start: the Newton record and what it gives."""

    parity_y: int
    label: str
    problem: FvKProblem
    result: MinimizeResult
    raw: dict[str, np.ndarray]
    energy: float
    planar_energy: float
    eps_c: float = math.nan
    condition: float = math.nan
    wall_time: float = 0.0
    info: dict[str, float] = field(default_factory=dict)


def _scale(problem: FvKProblem, scaling: str, perturbation_seed: int | None) -> np.ndarray:
    if scaling == "jacobi":
        s = 1.0 / np.sqrt(problem.reference_diagonal())
    elif scaling == "none":
        s = np.ones(problem.n)
    else:
        raise ValueError(f"scaling must be one of {SCALINGS}, got {scaling!r}")
    if perturbation_seed is not None:  # for the invariance test: random factors in [0.1, 10]
        s = s * 10.0 ** np.random.default_rng(perturbation_seed).uniform(-1.0, 1.0, s.size)
    return s




def in_plane_relaxation(problem: FvKProblem, solver: SPDSolver) -> Callable[[np.ndarray], np.ndarray]:
    """q ↦ q with the in-plane part replaced by its exact minimizer at fixed ζ.

    The FvK enthalpy is quadratic in u at fixed ζ with the constant linear elastic stiffness K_uu, so
    u ← u − K_uu⁻¹ ∇_u U(u, ζ) is exact; K_uu is factorized once.
    """
    su = slice(0, problem.slices["zeta"].start)
    solve_uu = SPDSolver(solver.method).factor(problem.hessian(np.zeros(problem.n))[su, su])
    if solve_uu is None:
        raise RuntimeError("in-plane stiffness not positive definite")

    def relax(q: np.ndarray) -> np.ndarray:
        out = q.copy()
        out[su] -= solve_uu(problem.gradient(q)[su])
        return out

    return relax



def sequence_levels(resolution: Resolution) -> list[Resolution]:
    """Mesh sequence of a solve: from ``SEQUENCE_BASE_LEVEL`` of the tier (or the requested level, if
    coarser) up to the requested level, each level started from the solution of the previous one."""
    base = min(resolution.level, max(SEQUENCE_BASE_LEVEL, resolution.level - SEQUENCE_MAX_STEPS))
    return [Resolution(resolution.tier, lev) for lev in range(base, resolution.level + 1)]


def solve_class(
    scene: Scene,
    meshes: list[tuple[np.ndarray, np.ndarray]],
    parity_y: int,
    *,
    scaling: str = "jacobi",
    scale_perturbation_seed: int | None = None,
    deadline: float | None = None,
    solver: SPDSolver | None = None,
    trace: list[dict[str, Any]] | None = None,
) -> ClassSolve:
    """Minimize the FvK enthalpy in the class (ζ even in x, parity ``parity_y`` in y) from scene.start,
    on the mesh sequence ``meshes`` (coarse to fine; the start is built on the first).  ``trace``, if
    given, receives one record per mesh (nodes, raw fields, U, U_plane, Newton result): a branch
    followed across meshes, for convergence studies."""
    t0 = time.perf_counter()
    solver = solver or SPDSolver()
    parity = "even" if parity_y == 1 else "odd"
    raw: dict[str, np.ndarray] | None = None
    info: dict[str, float] = {}
    for m, (x_nodes, y_nodes) in enumerate(meshes):
        problem = FvKProblem(x_nodes, y_nodes, nu=scene.nu, T=scene.T, B=scene.bending_modulus,
                             loading=scene.loading, parities=state_parities(1, parity_y))
        level_solver = SPDSolver(solver.method)
        q_plane = planar_state(problem, level_solver)
        U_plane = problem.enthalpy(q_plane)
        eps_c = math.nan
        if raw is None:
            mode = None
            if scene.start in ("default", "threshold"):
                eps_c, mode = threshold_mode(problem, q_plane)
            cz, label = seed_zeta(problem, scene.start, parity_y, scene.seed, mode)
            q0 = relaxed_start(problem, q_plane, cz, level_solver)
        else:
            q0 = problem.from_raw(prolong(raw, meshes[m - 1], (x_nodes, y_nodes)))
        s = _scale(problem, scaling, scale_perturbation_seed)
        relax = in_plane_relaxation(problem, level_solver) if IN_PLANE_RELAXATION else None
        res = minimize(problem, q0, s, energy_scale=energy_scale(scene), deadline=deadline,
                       solver=level_solver, relax=relax)
        info[f"iterations_mesh_{m}"] = float(res.iterations)
        raw = problem.raw(res.q)
        if trace is not None:
            trace.append({"x": x_nodes, "y": y_nodes, "raw": raw, "energy": res.energy,
                          "planar_energy": U_plane, "result": res})
        if m == 0:
            eps_c0 = eps_c
        if not res.converged and m < len(meshes) - 1 and "time budget" in res.message:
            break
    cond = math.nan
    if res.factor is not None and res.scaled_hessian is not None:
        cond = condition_estimate(res.scaled_hessian, res.factor)
    return ClassSolve(parity_y=parity_y, label=f"{label}, ζ y-{parity}", problem=problem, result=res,
                      raw=raw, energy=res.energy, planar_energy=U_plane, eps_c=eps_c0,
                      condition=cond, wall_time=time.perf_counter() - t0, info=info)


def unstable_direction(problem: FvKProblem, q: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, float] | None:
    """(v, θ): the eigenvector of the most negative eigenvalue θ of the scaled Hessian S H S at q found
    among the ``ESCAPE_EIGENPAIRS`` eigenvalues nearest 0 (shift-invert Lanczos about σ = 0, ARPACK with
    a fixed start vector), returned in the unknowns q (v ← s ⊙ v); None when none of them is negative."""
    import scipy.sparse.linalg as spla

    S = sp.diags(s)
    Hs = sp.csc_matrix(S @ problem.hessian(q) @ S)
    k = min(ESCAPE_EIGENPAIRS, q.size - 2)
    try:
        theta, V = spla.eigsh(Hs, k=k, sigma=0.0, which="LM", v0=np.ones(q.size))
    except (RuntimeError, spla.ArpackNoConvergence):
        return None
    i = int(np.argmin(theta))
    return (s * V[:, i], float(theta[i])) if theta[i] < 0.0 else None


def escape_class(
    scene: Scene,
    mesh: tuple[np.ndarray, np.ndarray],
    saddle: ClassSolve,
    other: ClassSolve | None,
    *,
    scaling: str = "jacobi",
    deadline: float | None = None,
) -> ClassSolve:
    """Leave a symmetric saddle: minimize in the half space (ζ even in x, no parity in y) from the saddle
    displaced along its unstable direction (``unstable_direction`` in the half space: the start lies below
    the saddle, so the minimum found does too), max |Δζ| = ``ESCAPE_MIX`` max |ζ|, the sign of lower U.
    Where no negative eigenvalue is found near 0, the displacement is the other y-parity branch's ζ
    (cos + η sin is a shift of the pattern across the width), or seeded noise without one."""
    t0 = time.perf_counter()
    x, y = mesh
    solver = SPDSolver()
    problem = FvKProblem(x, y, nu=scene.nu, T=scene.T, B=scene.bending_modulus, loading=scene.loading,
                         parities=state_parities(1, None))
    U_plane = problem.enthalpy(planar_state(problem, solver))
    q_s = problem.from_raw(saddle.raw)
    s = _scale(problem, scaling, None)
    sz = problem.slices["zeta"]
    unstable = unstable_direction(problem, q_s, s)
    if unstable is not None:
        dq = unstable[0]
        how = f"unstable direction (θ = {unstable[1]:.2e})"
    elif other is not None and np.abs(other.raw["zeta"]).max() > 0:
        zeros = np.zeros_like(other.raw["zeta"])
        dq = np.zeros(problem.n)
        dq[sz] = problem.from_raw({"ux": zeros, "uy": zeros, "zeta": other.raw["zeta"]})[sz]
        how = "other parity's pattern"
    else:
        dq = np.zeros(problem.n)
        dq[sz] = np.random.default_rng(scene.seed).standard_normal(sz.stop - sz.start)
        how = f"seeded noise (seed {scene.seed})"
    dq *= ESCAPE_MIX * np.abs(q_s[sz]).max() / max(np.abs(dq[sz]).max(), 1e-300)

    def lower_side(dq: np.ndarray) -> tuple[np.ndarray, float]:
        """q_s ± dq, the sign of lower U (+ on a tie), and its U."""
        U_plus, U_minus = problem.enthalpy(q_s + dq), problem.enthalpy(q_s - dq)
        return (q_s - dq, U_minus) if U_minus < U_plus else (q_s + dq, U_plus)

    q0, U0 = lower_side(dq)
    if unstable is not None:  # below the saddle: shorten the displacement until U(q0) < U(saddle)
        U_s = problem.enthalpy(q_s)
        for _ in range(12):
            if U0 < U_s:
                break
            dq *= 0.5
            q0, U0 = lower_side(dq)
    res = minimize(problem, q0, s, energy_scale=energy_scale(scene), deadline=deadline, solver=solver)
    cond = math.nan
    if res.factor is not None and res.scaled_hessian is not None:
        cond = condition_estimate(res.scaled_hessian, res.factor)
    return ClassSolve(parity_y=0, label=f"{saddle.label} → escaped along {how}, ζ y-free", problem=problem,
                      result=res, raw=problem.raw(res.q), energy=res.energy, planar_energy=U_plane,
                      eps_c=saddle.eps_c, condition=cond, wall_time=time.perf_counter() - t0,
                      info={"iterations_mesh_0": float(res.iterations)})


def mirror_sectors(parities: dict[str, tuple[int, int | None]]) -> list[dict[str, tuple[int, int | None]]]:
    """The parity sectors of the full space at a state of the class ``parities`` (its own first).

    At a state invariant under the mirror x ↦ −x (ζ of parity p_x, u_x odd, u_y even in x) the Hessian
    commutes with that reflection, so a perturbation space splits into the reflection-even part (the
    class's own parities) and the reflection-odd one (every field's x-parity flipped); likewise in y.
    The sectors' bases together are a basis of the full space, mutually orthogonal and H-orthogonal, so
    (Sylvester) the full-space Hessian's inertia is the sum of the sectors' — 4 sectors for a quadrant
    class, 2 for the half space (no y-parity), 1 for the full space."""
    flips_x = (1, -1) if all(par[0] is not None for par in parities.values()) else (1,)
    flips_y = (1, -1) if all(par[1] is not None for par in parities.values()) else (1,)
    return [{f: (None if sx is None else a * sx, None if sy is None else b * sy)
             for f, (sx, sy) in parities.items()} for a in flips_x for b in flips_y]


def certify_full_space(scene: Scene, problem: FvKProblem, q: np.ndarray, reduced: MinimizeResult,
                       symmetry: str) -> tuple[MinimumCertificate, dict[str, float]]:
    """Full-space (no symmetry) minimum certificate of the state q of the class ``problem``.

    The full-space Hessian is not assembled: its inertia is the sum over the mirror sectors
    (``mirror_sectors``) of the sector Hessians at the state, each a Cholesky factorization (PD) or,
    where that fails, a SuperLU LDLᵀ inertia count (``fem.eigen.inertia``).  The class's own sector is the
    Newton matrix at q: its factor from ``reduced`` is reused when it exists.  The gradient of the full
    space lies in the class's sector (the state is symmetric), so where every sector is positive definite
    the full-space Newton decrement is the class's.  (Equal to the direct full-space computation:
    tests/solvers/fem/test_wrinkled.py.)"""
    state = problem.at_quadrature(q)
    es = energy_scale(scene)
    info: dict[str, float] = {}
    n_neg, counted, dofs, dec = 0, False, 0, math.nan
    failures: list[str] = []
    sectors = mirror_sectors(dict(problem.parities)) if problem.parities else [None]
    for k, parities in enumerate(sectors):
        sector = problem if k == 0 else dataclasses.replace(problem, parities=parities)
        dofs += sector.n
        if k == 0 and reduced.factor is not None and reduced.converged:
            dec = reduced.decrement  # δ at q and μ = 0: the factor at q exists, the sector is PD
            continue
        s = 1.0 / np.sqrt(sector.reference_diagonal())
        Hs = sp.diags(s) @ sector.hessian_at(state) @ sp.diags(s)
        factor = SPDSolver().factor(Hs)
        if factor is not None:
            if k == 0:
                gs = s * problem.gradient(q)
                dec = math.sqrt(max(float(gs @ factor(gs)), 0.0) / es)
            continue
        counted = True
        try:
            neg, zero, _ = inertia(sp.csr_matrix(Hs))
            n_neg += neg + zero
        except RuntimeError as exc:
            n_neg += 1
            failures.append(f"sector {k}: Cholesky failed, inertia count failed: {exc}")
    info["full_space_dofs"] = float(dofs)
    info["mirror_sectors"] = float(len(sectors))
    if not counted:
        grad = dec
        note = (f"full-space Hessian positive definite (Cholesky of its {len(sectors)} mirror sectors); "
                "gradient_norm = relative Newton decrement")
    else:
        note = (f"full-space Hessian not positive definite: negative eigenvalues counted over its "
                f"{len(sectors)} mirror sectors (SuperLU LDLᵀ inertia)" + "".join(f"; {m}" for m in failures))
        s0 = 1.0 / np.sqrt(problem.reference_diagonal())
        fs = np.linalg.norm(s0 * problem.f) or 1.0
        grad = float(np.linalg.norm(s0 * problem.gradient(q)) / fs)
    info["full_space_gradient"] = grad
    certified = bool(reduced.converged and n_neg == 0 and grad <= CERTIFICATE_RTOL)
    return MinimumCertificate(gradient_norm=grad, n_negative=int(n_neg), symmetry=symmetry,
                              certified=certified, note=note), info


def saddle_to_escape(energies: list[float], converged: list[bool],
                     certificates: list[MinimumCertificate]) -> int | None:
    """Index of the branch to escape from: the lowest converged saddle (n_negative > 0), when it lies
    below every certified minimum or no branch is certified (``api.saddle_below_minima``); else None."""
    saddles = [i for i, c in enumerate(certificates) if converged[i] and c.n_negative > 0]
    if not saddles:
        return None
    i = min(saddles, key=lambda k: energies[k])
    minima = [energies[k] for k, c in enumerate(certificates) if c.certified]
    return i if saddle_below_minima(energies[i], minima) else None


def solve_wrinkled(
    scene: Scene,
    resolution: Resolution,
    *,
    scaling: str = "jacobi",
    scale_perturbation_seed: int | None = None,
    parities: tuple[int, ...] = Y_PARITIES,
) -> Solution:
    """The wrinkled state of ``scene`` (see module docstring); ``scaling`` and the perturbation seed
    exist for the invariance test, ``parities`` to restrict the classes solved."""
    if scene.clamp != "clamped":
        raise NotSupported("fem wrinkled: only clamped short edges (u_y = 0) are implemented")
    t0 = time.perf_counter()
    deadline = budget_clock() + TIME_BUDGET  # CPU seconds of this thread (solvers.api.budget_clock)
    meshes = [wrinkle_nodes(scene.L, r) for r in sequence_levels(resolution)]
    x, y = meshes[-1]
    solver = SPDSolver()
    solves = [solve_class(scene, meshes, py, scaling=scaling, scale_perturbation_seed=scale_perturbation_seed,
                          deadline=deadline, solver=solver) for py in parities]
    return finish_wrinkled(scene, resolution, (x, y), solves, scaling=scaling, t0=t0, deadline=deadline)


def classify_branches(scene: Scene, mesh: tuple[np.ndarray, np.ndarray], solves: list[ClassSolve], *,
                      scaling: str = "jacobi", deadline: float | None = None,
                      ) -> tuple[list[ClassSolve], list[tuple[MinimumCertificate, dict[str, float]]],
                                 list[Branch]]:
    """Certify each class solve on ``mesh`` in the full space, escape from the lowest saddle when it lies
    below every certified minimum (``ESCAPE``), and list the branches: (solves, certificates, branches)."""
    x, y = mesh
    branches: list[Branch] = []
    certs: list[tuple[MinimumCertificate, dict[str, float]]] = []

    def record(cs: ClassSolve) -> None:
        sym = ("half: ζ x-even, y-free" if cs.parity_y == 0
               else f"quadrant: ζ x-even, y-{'even' if cs.parity_y == 1 else 'odd'}")
        cert, info = certify_full_space(scene, cs.problem, cs.result.q, cs.result, sym)
        certs.append((cert, info))
        field_ = WrinkledField(x, y, cs.raw, scene.nu)
        lam, n_half = wrinkle_count(*field_.center_profile())
        branches.append(Branch(label=cs.label, energy=cs.energy, wavelength=lam, n_wrinkles=n_half,
                               certified=cert.certified, n_negative=cert.n_negative))

    for cs in solves:
        record(cs)
    i = saddle_to_escape([s_.energy for s_ in solves], [s_.result.converged for s_ in solves],
                         [c for c, _ in certs])
    if ESCAPE and i is not None:
        other = next((s_ for j, s_ in enumerate(solves) if j != i), None)
        solves.append(escape_class(scene, (x, y), solves[i], other, scaling=scaling, deadline=deadline))
        record(solves[-1])
    return solves, certs, branches


def best_branch(solves: list[ClassSolve], certs: list[tuple[MinimumCertificate, dict[str, float]]]) -> int:
    """Index of the lowest-energy certified branch, else of the lowest-energy one."""
    return sorted(range(len(solves)), key=lambda i: (not certs[i][0].certified, solves[i].energy))[0]


def finish_wrinkled(scene: Scene, resolution: Resolution, mesh: tuple[np.ndarray, np.ndarray],
                    solves: list[ClassSolve], *, scaling: str, t0: float, deadline: float | None,
                    extra: dict[str, Any] | None = None, diagnostics_extra: dict[str, float] | None = None,
                    ) -> Solution:
    """The Solution of the class solves on ``mesh`` (``classify_branches``, then the lowest branch)."""
    x, y = mesh
    solves, certs, branches = classify_branches(scene, mesh, solves, scaling=scaling, deadline=deadline)
    # the lowest-energy certified branch, else the lowest-energy one
    best = best_branch(solves, certs)
    cs, (cert, info) = solves[best], certs[best]
    wfield = WrinkledField(x, y, cs.raw, scene.nu)
    p, t = tensor_triangles(x, y, np.ones((x.size - 1, y.size - 1), dtype=bool))
    res = cs.result
    messages = [f"{b.label}: U = {b.energy:.12g}, {'certified' if c.certified else 'NOT certified'} "
                f"(n_neg = {c.n_negative}, decrement {s.result.decrement:.1e}; {s.result.message})"
                for b, (c, _), s in zip(branches, certs, solves)]
    diagnostics: dict[str, float] = {
        "eps_c_mesh": float(np.nanmax([s.eps_c for s in solves])) if any(np.isfinite(s.eps_c) for s in solves)
        else math.nan,
        "condition_scaled_hessian": cs.condition,
        "newton_decrement": res.decrement,
        "newton_iterations": float(res.iterations),
        "parity_y": float(cs.parity_y),
        "nx": float(x.size - 1),
        "ny": float(y.size - 1),
        **info,
        **(diagnostics_extra or {}),
    }
    for s_ in solves:
        tag = {1: "even", -1: "odd", 0: "free"}[s_.parity_y]
        diagnostics.update({f"{k}_y_{tag}": v for k, v in s_.info.items()})
        diagnostics[f"energy_y_{tag}"] = s_.energy
        diagnostics[f"iterations_y_{tag}"] = float(s_.result.iterations)
        diagnostics[f"wall_time_y_{tag}"] = s_.wall_time
    rt = scene.T
    if cs.problem.has_grip:
        g = cs.problem.gradient(res.q)
        rt = float(scene.T + 0.5 * g[cs.problem.grip_index])  # ∂E/∂a / (2W): the variational reaction
    else:
        yq, wq = HermiteSpace1D(y).quadrature()
        rt = float(wq @ wfield.stress(np.full_like(yq, scene.L / 2), yq)[0])
    meta = SolveMeta(
        solver="fem",
        converged=bool(cert.certified),
        iterations=int(sum(s_.result.iterations for s_ in solves)),
        residual=float(cert.gradient_norm),
        n_dofs=int(sum(s_.problem.n for s_ in solves)),
        wall_time=time.perf_counter() - t0,
        message="; ".join(messages),
        extra={"element": "BFS (bicubic Hermite) for u_x, u_y, ζ; tensor mesh", "nx": x.size - 1,
               "ny": y.size - 1, "scaling": scaling, **(extra or {})},
    )
    return Solution(
        scene=scene,
        resolution=resolution,
        meta=meta,
        points=p.T.copy(),
        triangles=t.T.copy(),
        sample_stress=wfield.stress,
        sample_displacement=wfield.displacement,
        energy=float(cs.energy),
        realized_tension=rt,
        reference_planar_energy=float(cs.planar_energy),
        certificate=cert,
        branches=tuple(branches),
        h_across=float(np.diff(y)[y.size // 2]),
        rows_needed=ROWS_NEEDED,
        diagnostics={k: float(v) for k, v in diagnostics.items()},
    )


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """The ``wrinkled`` state (``state="wrinkled"``, ε > 0)."""
    return solve_wrinkled(scene, resolution)
