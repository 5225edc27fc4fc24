"""Starts of the wrinkled solve: the planar state, the threshold mode, seeded ζ₀, the relaxed start.

See :mod:`solvers.fem.wrinkled` (its docstring, "Starts"): ``seed_zeta`` builds ζ₀ of a start
(``Scene.start``) in the symmetry class of an ``FvKProblem``, scaled to max|ζ₀| = A₀ = λ₀ √(ν T̃)/(2π)
(the amplitude–wavelength slaving scale of Xin & Davidovitch, Part II, Sec. II.B, with Φ² ~ ν T̃);
``relaxed_start`` relaxes the in-plane field for it and optimizes its amplitude along the seed (exact: U
is a quadratic in c² there); ``threshold_mode`` is the threshold mode of the class about
``planar_state``.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from solvers.api import start_wavenumber
from solvers.fem.eigen import smallest_positive_reciprocal
from solvers.fem.fvk import FvKProblem
from solvers.fem.linalg import SPDSolver

__all__ = ["THRESHOLD_NOISE", "planar_state", "threshold_mode", "seed_zeta", "relaxed_start"]

#: Relative size of the seeded noise added to the threshold mode (start "threshold").
THRESHOLD_NOISE = 0.1


def planar_state(problem: FvKProblem, solver: SPDSolver) -> np.ndarray:
    """Minimizer with ζ = 0: the linear plane-stress problem on this mesh."""
    q = np.zeros(problem.n)
    su = slice(0, problem.slices["zeta"].start)
    H = problem.hessian(q)[su, su]
    g = problem.gradient(q)[su]
    q[su] = -solver.solve(H, g)
    return q


def relaxed_start(problem: FvKProblem, q_plane: np.ndarray, cz: np.ndarray, solver: SPDSolver) -> np.ndarray:
    """Start (u, c ζ₀): the in-plane field relaxed for the seed and the seed's amplitude optimized.

    For fixed ζ the enthalpy is quadratic in u with the constant elastic stiffness K_uu, and the FvK
    strain of c ζ₀ is c² times that of ζ₀, so the relaxed in-plane field is u(c) = u_plane + c² δu with
    δu = −K_uu⁻¹ ∇_u U(u_plane, ζ₀), and U(c) = U₀ + a c² + b c⁴ exactly.  Two evaluations give a, b;
    c² = −a/(2b) when the seed direction is unstable (a < 0), else the seed is kept as given (c = 1).
    """
    su = slice(0, problem.slices["zeta"].start)
    sz = problem.slices["zeta"]
    q1 = q_plane.copy()
    q1[sz] = cz
    du = -solver.solve(problem.hessian(q_plane)[su, su], problem.gradient(q1)[su])

    def state(t: float) -> np.ndarray:
        q = q_plane.copy()
        q[su] += t * du
        q[sz] = math.sqrt(t) * cz
        return q

    U0 = problem.enthalpy(q_plane)
    U1, U2 = problem.enthalpy(state(1.0)) - U0, problem.enthalpy(state(2.0)) - U0
    b = 0.5 * (U2 - 2.0 * U1)
    a = U1 - b
    t = -a / (2.0 * b) if (a < 0.0 and b > 0.0) else 1.0
    return state(t)


def threshold_mode(problem: FvKProblem, q_planar: np.ndarray) -> tuple[float, np.ndarray | None]:
    """ε_c of the class (largest μ of −G v = μ A v, G = geometric stiffness per unit T) and its mode."""
    sz = problem.slices["zeta"]
    Hz = problem.hessian(q_planar)[sz, sz]
    G = (Hz - problem.B * problem.A) / problem.T
    res = smallest_positive_reciprocal(problem.A, sp.csr_matrix(G), 1)
    if res.mu.size == 0:
        return math.nan, None
    return float(res.mu[0]), res.vectors[:, 0]


def _bump_raw(nodes: np.ndarray, L: float) -> np.ndarray:
    """Hermite coefficients (value, slope) of b(x) = cos²(πx/L̃): b = b′ = 0 at the clamps."""
    c = np.zeros(2 * nodes.size)
    c[0::2] = np.cos(np.pi * nodes / L) ** 2
    c[1::2] = -(np.pi / L) * np.sin(2 * np.pi * nodes / L)
    return c


def _wave_raw(nodes: np.ndarray, k: float, phase: float) -> np.ndarray:
    c = np.zeros(2 * nodes.size)
    c[0::2] = np.cos(2 * np.pi * k * nodes + phase)
    c[1::2] = -2 * np.pi * k * np.sin(2 * np.pi * k * nodes + phase)
    return c


def seed_zeta(problem: FvKProblem, start: str, parity_y: int, seed: int,
              mode: np.ndarray | None) -> tuple[np.ndarray, str]:
    """Coefficients of the start ζ₀ in the class of ``problem`` and the branch label."""
    x, y = problem.x_nodes, problem.y_nodes
    L = problem.L
    rng = np.random.default_rng(seed)
    bump = _bump_raw(x, L)
    k = start_wavenumber(start)
    lam0 = 0.2

    def random_raw() -> np.ndarray:
        C = np.zeros((2 * x.size, 2 * y.size))
        for m in range(1, 21):
            C += rng.standard_normal() / m * np.outer(bump, _wave_raw(y, m, rng.uniform(0, 2 * np.pi)))
        return C

    if k is not None:
        lam0 = 1.0 / k
        phase = 0.0 if parity_y == 1 else -np.pi / 2  # cos (y-even) or sin (y-odd)
        C = np.outer(bump, _wave_raw(y, k, phase))
        cz = _project_zeta(problem, C)
        label = f"sine k={k}"
    elif start == "random":
        cz = _project_zeta(problem, random_raw())
        label = f"random seed {seed}"
    elif start in ("default", "threshold"):
        if mode is None:  # no instability in this class: start from noise (it decays if stable)
            cz = _project_zeta(problem, random_raw())
        else:
            cz = np.array(mode, float)
            if start == "threshold":
                noise = _project_zeta(problem, random_raw())
                cz = cz / _max_abs(problem, cz) + THRESHOLD_NOISE * noise / _max_abs(problem, noise)
        label = "threshold mode" if start == "default" else f"threshold mode + noise seed {seed}"
    else:
        raise ValueError(f"unknown start {start!r}")
    amp = _max_abs(problem, cz)
    A0 = lam0 * math.sqrt(problem.nu * problem.T) / (2 * np.pi)
    return cz * (A0 / amp if amp > 0 else 0.0), label


def _project_zeta(problem: FvKProblem, C: np.ndarray) -> np.ndarray:
    zeros = np.zeros_like(C)
    return problem.from_raw({"ux": zeros, "uy": zeros, "zeta": C})[problem.slices["zeta"]]


def _max_abs(problem: FvKProblem, cz: np.ndarray) -> float:
    q = np.zeros(problem.n)
    q[problem.slices["zeta"]] = cz
    Z = problem.raw(q)["zeta"]
    return float(np.abs(Z[0::2, 0::2]).max())  # nodal values
