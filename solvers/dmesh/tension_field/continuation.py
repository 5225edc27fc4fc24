r"""Start of the zero-bending minimization: a perturbed planar state, or a coarser solve prolonged.

``planar_start``: the planar solution on the same mesh plus ζ₀ = a₀ h ξ (ξ uniform in [−1, 1] per vertex,
``scene.seed``); ``prolong``: the converged state of the next coarser level (:func:`coarser_foldable`)
interpolated onto this mesh, its fold envelope laid as this mesh's row-alternating zigzag (mesh
continuation, see :mod:`solvers.dmesh.tension_field`).
"""

from __future__ import annotations

import numpy as np

from solvers.api import Resolution, Scene, Solution
from solvers.dmesh.mesh import TriangleLocator, coarser_level
from solvers.dmesh.planar import solve_planar
from solvers.dmesh.sheet_problem import TensionFieldProblem

__all__ = ["FOLD_H", "coarser_foldable", "planar_start", "prolong", "row_spacing"]

#: Coarsest nominal mesh size (units of W) used as a continuation start.  Measured (T̃ = 0.01, L̃ = 8):
#: ci −1 (h = 0.083) folds, ci −2 (h = 0.165) does not — there the planar state is a stable discrete
#: minimum (benchmarks/RESULTS_tension_field_dmesh.md).
FOLD_H = 0.1


def planar_start(problem: TensionFieldProblem, scene: Scene, resolution: Resolution, mesh, amplitude: float,
           symmetric: bool) -> tuple[np.ndarray, float, Solution]:
    """Planar solution on the same mesh (quarter or full), plus the seeded out-of-plane perturbation.

    Returns (q₀, U_plane, the planar Solution).
    """
    planar = solve_planar(scene.replace(state="planar", eps=0.0), resolution, symmetric=symmetric, mesh=mesh)
    X = problem.ref.points
    u = planar.sample_displacement(X[:, 0], X[:, 1]).T.copy()
    h = resolution.h(scene.L)
    rng = np.random.default_rng(scene.seed)
    xi = rng.uniform(-1.0, 1.0, size=X.shape[0])
    u[:, 2] = amplitude * h * xi
    u[problem.right_clamp, 2] = 0.0
    u[problem.left_clamp, 2] = 0.0
    # unknowns() drops whatever the constraints fix (clamps, odd-parity mirror lines)
    return problem.unknowns(u), float(planar.energy), planar


def row_spacing(X: np.ndarray) -> float:
    """Mean spacing of the distinct vertex rows y = const (units of W)."""
    ys = np.unique(np.round(X[:, 1], 12))
    return float(np.mean(np.diff(ys)))


def prolong(problem: TensionFieldProblem, q: np.ndarray, coarse: Solution) -> np.ndarray:
    """Start on this mesh from a converged coarser state (mesh continuation), keeping the seeded ζ₀ in q.

    In-plane: the coarse (u_x, u_y), interpolated.  Out of plane: the coarse fold envelope |ζ_c|
    (interpolated vertex values) as this mesh's row-alternating zigzag, ζ = (dy/dy_c) |ζ_c| (−1)^j on
    vertex row j (y = j dy), which keeps Φ² ≈ 2ζ²/dy² — the folds of the converged solves (row-alternating
    under a smooth envelope, see benchmarks/RESULTS_tension_field_dmesh.md).
    NOTE: only the start depends on that observation: the minimizer and the full-space check decide
    the state.
    """
    X = problem.ref.points
    u = problem.displacement(q)
    Xc = coarse.points
    uc = coarse.sample_displacement(X[:, 0], X[:, 1]).T
    zc = np.abs(coarse.sample_displacement(Xc[:, 0], Xc[:, 1])[2])
    env = TriangleLocator.build(Xc, coarse.triangles).interpolate(zc, X[:, 0], X[:, 1])[0]
    dy, dyc = row_spacing(X), row_spacing(Xc)
    j = np.round(X[:, 1] / dy).astype(np.int64)
    u[:, :2] = uc[:, :2]
    u[:, 2] += env * (dy / dyc) * np.where(j % 2 == 0, 1.0, -1.0)
    u[problem.right_clamp, 2] = 0.0
    u[problem.left_clamp, 2] = 0.0
    return problem.unknowns(u)


def coarser_foldable(resolution: Resolution, L: float) -> Resolution | None:
    """The next coarser level if its mesh can fold (h ≤ :data:`FOLD_H`), else None."""
    return coarser_level(resolution, L, FOLD_H)
