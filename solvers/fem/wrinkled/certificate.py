"""Full-space minimum certificate of the fem wrinkled state, and the escape from a symmetric saddle.

:func:`certify_full_space`: the full-sheet Hessian's inertia as the sum over the mirror sectors of the
symmetric state (:func:`mirror_sectors`, Sylvester), each sector factorized (Cholesky ⇔ positive
definite) or its negative eigenvalues counted (``fem.eigen.inertia``).  :func:`saddle_to_escape` picks the
lowest converged saddle below every certified minimum, :func:`escape_class` leaves it along its unstable
direction (:func:`unstable_direction`) by a minimization in the half space, and
:func:`classify_branches` does both for a set of class solves and lists the branches (see
:mod:`solvers.fem.wrinkled`, "Symmetry and branches").
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import scipy.sparse as sp

from solvers.api import Branch, MinimumCertificate, Scene, saddle_below_minima
from solvers.fem.eigen import inertia
from solvers.fem.fvk import FvKProblem, state_parities
from solvers.fem.linalg import SPDSolver
from solvers.fem.newton import MinimizeResult, minimize
from solvers.fem.wrinkled.class_solve import (ClassSolve, _scale, condition_and_release, energy_scale,
                                              in_plane_relaxation)
from solvers.fem.wrinkled.field import WrinkledField, wrinkle_count
from solvers.fem.wrinkled.starts import planar_state

__all__ = ["CERTIFICATE_RTOL", "ESCAPE", "ESCAPE_MIX", "ESCAPE_EIGENPAIRS", "ESCAPE_MAX_ITERATIONS",
           "unstable_direction", "escape_class", "mirror_sectors", "certify_full_space", "saddle_to_escape",
           "classify_branches"]

#: Relative Newton decrement at which the full-space certificate accepts the gradient as small.
CERTIFICATE_RTOL = 1e-7
#: When the lowest symmetric branch is a saddle, minimize once more in the half space (``escape_class``),
#: from that saddle displaced along its unstable direction by ESCAPE_MIX of its largest ζ.
ESCAPE = True
ESCAPE_MIX = 0.05
#: Eigenpairs nearest 0 searched for the saddle's unstable direction (``unstable_direction``).
ESCAPE_EIGENPAIRS = 6
#: Newton steps allowed to the escape (the class solves: ``newton.MAX_ITERATIONS``).  NOTE: measured
#: (RESULTS_wrinkled_fem.md §14): from the y-even saddle of standard −1 at ε/ε_c = 0.015 (θ = −2.25e-9,
#: the soft wrinkle phase) the escape converges and is certified after 299 steps, most of them along the
#: soft valley with a decrement ≈ 1e-6; it stopped at the class solves' 200 before.  With the in-plane
#: field eliminated (``ESCAPE_ELIMINATES_IN_PLANE``) it takes 36 there (§17).
ESCAPE_MAX_ITERATIONS = 600
#: The escape eliminates the in-plane field exactly in every trial of its Newton iteration
#: (``class_solve.in_plane_relaxation``, nonlinear elimination).  NOTE: measured (RESULTS_wrinkled_fem.md
#: §17, standard −1's companion at ε/ε_c = 0.015): the escaped minimum differs from the saddle by 1.5 % of
#: max |ζ|, a shift of the pattern's phase, yet on the straight segment between them U rises by 1e-7
#: (5·10⁵ × the 2.2e-13 gained) as [t(1 − t)]² — the membrane strain ½|∇ζ|² is quadratic in the step and
#: the in-plane field does not follow it — and 3e-11 with the in-plane field eliminated at each point.
#: So the coupled Newton crawls along the valley (263 steps, 360 factorizations) and the eliminated one
#: does not (36 steps, 54 factorizations), to the same U.  The class solves keep the coupled iteration
#: (``class_solve.IN_PLANE_RELAXATION``: measured slower for the pattern search).
ESCAPE_ELIMINATES_IN_PLANE = True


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
    the saddle, so the minimum found does too), max |Δζ| = ``ESCAPE_MIX`` max |ζ|, the sign of lower U;
    the in-plane field eliminated in every trial (``ESCAPE_ELIMINATES_IN_PLANE``).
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
        """q_s ± dq, the sign of lower U (+ on a tie), and U − U(saddle) (``enthalpy_change``: exact where
        the difference is below U's round-off)."""
        dU_plus, dU_minus = problem.enthalpy_change(q_s, dq), problem.enthalpy_change(q_s, -dq)
        return (q_s - dq, dU_minus) if dU_minus < dU_plus else (q_s + dq, dU_plus)

    q0, dU0 = lower_side(dq)
    if unstable is not None:  # below the saddle: shorten the displacement until U(q0) < U(saddle)
        for _ in range(12):
            if dU0 < 0.0:
                break
            dq *= 0.5
            q0, dU0 = lower_side(dq)
    relax = in_plane_relaxation(problem, solver) if ESCAPE_ELIMINATES_IN_PLANE else None
    if relax is not None:
        q0 = relax(q0)  # U only falls: the exact minimizer over u at this ζ
    res = minimize(problem, q0, s, energy_scale=energy_scale(scene), deadline=deadline, solver=solver,
                   relax=relax, max_iterations=ESCAPE_MAX_ITERATIONS)
    cond, res = condition_and_release(res)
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
        if k == 0 and reduced.converged:
            dec = reduced.decrement  # δ at q and μ = 0: the factor at q existed, the sector is PD
            continue
        Hs = factor = None  # the previous sector's, released before this one's are built (issue 22)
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
