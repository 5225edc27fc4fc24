r"""Full-space minimum certificate of a wrinkled state: the gradient over all unknowns and the inertia of
the constrained full-sheet Hessian, block by block in the mirror sectors (exact block diagonalization at
a symmetric state); and the most negative direction of a Hessian found by an inertia bracket.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import scipy.sparse as sp

from solvers.dmesh.bending import bending_gradient
from solvers.dmesh.eigen import inertia
from solvers.dmesh.sheet_energy import sheet_energy
from solvers.dmesh.symmetry import sector_bases
from solvers.dmesh.sheet_problem import build_tension_field_problem
from solvers.dmesh.spd_factor import SPDFactor
from solvers.dmesh.wrinkled.problem import HalfProblem, WrinkledProblem

__all__ = ["count_negative", "certify", "certify_half", "negative_direction", "is_spd"]


def count_negative(K: sp.spmatrix) -> tuple[int, bool]:
    """Number of non-positive eigenvalues of the symmetric K by inertia, and whether the count is reliable.

    A supernodal Cholesky that succeeds proves K positive definite (0, reliable).  Otherwise the signs of D
    of an LDLᵀ without pivoting (Sylvester): CHOLMOD's simplicial LDLᵀ if installed, else SuperLU
    (:func:`solvers.dmesh.eigen.inertia`); reliable if a solve with it has a small residual.
    """
    try:
        SPDFactor(strict=True).factor(K)
        return 0, True
    except np.linalg.LinAlgError:
        pass
    try:
        from sksparse.cholmod import cholesky  # optional dependency
    except Exception:  # pragma: no cover - depends on the environment
        _, nneg, nzero, ok = inertia(K)
        return int(nneg + nzero), bool(ok)
    Kc = sp.csc_matrix(K)
    f = cholesky(Kc, mode="simplicial")
    d = f.D()
    b = np.random.default_rng(0).standard_normal(Kc.shape[0])
    res = float(np.linalg.norm(Kc @ f(b) - b) / np.linalg.norm(b))
    return int(np.sum(d <= 0.0)), bool(np.all(np.isfinite(d)) and res < 1e-6)


def certify(prob: WrinkledProblem, q: np.ndarray, rtol: float, stencil: Any) -> dict[str, Any]:
    """Full-space certificate at the expanded state of ``q``: gradient over all unknowns and the inertia
    of the constrained full-sheet Hessian, sector by sector (see the module docstring)."""
    t0 = time.perf_counter()
    scene = prob.scene
    u = prob.energy.displacement(q)
    full = build_tension_field_problem(prob.points, prob.triangles, scene)
    qf = full.unknowns(u)
    g = full.gradient(qf) + full.PT @ bending_gradient(stencil, u, scene.bending_modulus, scene.nu).ravel()
    gnorm = float(np.linalg.norm(g)) / (2.0 * scene.T)
    sectors = sector_bases(full, prob.source, prob.flip_x, prob.flip_y, prob.parity)
    per: dict[str, int] = {}
    reliable = True
    faces = np.arange(prob.energy.ref.n_triangles)
    for name, R in sectors.items():
        As = (full.P @ R).tocsr()
        # the state enters through c; the Hessian is evaluated at q = 0 of the sector coordinates
        en = sheet_energy(prob.points, prob.triangles, faces, stencil, As, u.ravel(), scene.nu,
                          scene.bending_modulus, 4.0, 0.0)
        Ks, _, Kb = en.hessians(np.zeros(As.shape[1]))
        K = (Ks + Kb).tocsc()
        per[name], ok = count_negative(K)
        reliable &= ok
    n_neg = int(sum(per.values()))
    return {"gradient_norm": gnorm, "n_negative": n_neg, "per_sector": per, "inertia_reliable": reliable,
            "certified": bool(gnorm <= rtol and n_neg == 0 and reliable), "wall": time.perf_counter() - t0}


def certify_half(half: HalfProblem, q: np.ndarray, rtol: float, stencil: Any) -> dict[str, Any]:
    """Full-space certificate of an x-symmetric state: gradient over all unknowns, inertia of the x-even
    block (the solve's own space) and of the x-odd block (exact block diagonalization by the x mirror)."""
    t0 = time.perf_counter()
    scene = half.scene
    u = half.energy.displacement(q)
    full = half.full
    g = full.gradient(full.unknowns(u)) + full.PT @ bending_gradient(stencil, u, scene.bending_modulus,
                                                                       scene.nu).ravel()
    gnorm = float(np.linalg.norm(g)) / (2.0 * scene.T)
    per: dict[str, int] = {}
    K, _ = half.hessians(q)
    per["x-even"], ok1 = count_negative(K.tocsc())
    en = sheet_energy(half.points, half.triangles, half.faces, stencil, (full.P @ half.R_odd).tocsr(),
                      u.ravel(), scene.nu, scene.bending_modulus, 2.0, 0.0)
    Ks, _, Kb = en.hessians(np.zeros(half.R_odd.shape[1]))
    per["x-odd"], ok2 = count_negative((Ks + Kb).tocsc())
    n_neg = int(sum(per.values()))
    reliable = bool(ok1 and ok2)
    return {"gradient_norm": gnorm, "n_negative": n_neg, "per_sector": per, "inertia_reliable": reliable,
            "certified": bool(gnorm <= rtol and n_neg == 0 and reliable), "wall": time.perf_counter() - t0}



def negative_direction(K: sp.spmatrix, mass: np.ndarray) -> np.ndarray | None:
    """Eigenvector of the most negative eigenvalue of K d = λ M d, M = diag(mass), when K has one or
    more negative eigenvalues: s doubles until K + sM is positive definite (Cholesky), a bisection to a
    factor 1.5 leaves λ_min ∈ (−s_hi, −s_lo], and shift-invert Lanczos at σ = −(s_lo + s_hi)/2 returns
    it (it is the eigenvalue nearest σ).  None if no bracket is found."""
    import scipy.sparse.linalg as spla

    Kc = sp.csc_matrix(K)
    M = sp.diags(mass).tocsc()
    scale = float(np.max(np.abs(Kc.diagonal()) / mass))
    s_lo, s_hi = 0.0, 1e-16 * scale
    while not is_spd(Kc + s_hi * M):
        s_lo, s_hi = s_hi, 2.0 * s_hi
        if s_hi > scale:
            return None
    while s_lo == 0.0 or s_hi / s_lo > 1.5:
        mid = 0.5 * (s_lo + s_hi) if s_lo > 0 else 0.5 * s_hi
        if mid <= 1e-18 * scale:
            break
        if is_spd(Kc + mid * M):
            s_hi = mid
        else:
            s_lo = mid
    sigma = -0.5 * (s_lo + s_hi)
    try:
        # a fixed start vector (ARPACK's default depends on what the process solved before)
        v0 = np.random.default_rng(0).standard_normal(Kc.shape[0])
        _, V = spla.eigsh(Kc, k=1, M=M, sigma=sigma, which="LM", tol=1e-10, v0=v0)
    except Exception:  # ARPACK failure: no direction (the certificate stays failed)
        return None
    return V[:, 0]


def is_spd(A: sp.spmatrix) -> bool:
    try:
        SPDFactor(strict=True).factor(A)
        return True
    except np.linalg.LinAlgError:
        return False


