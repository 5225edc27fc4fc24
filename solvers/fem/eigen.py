"""Certified generalized eigen solve for the buckling threshold: −G v = μ A v, largest μ.

A (bending, SPD once the clamps are imposed) and G (geometric stiffness, indefinite) come from
``solvers.fem.plate``.  ε_c = max μ (Part I's threshold, Part II Eq. 4).  The wanted μ ≈ 1e-6 sits next
to the accumulation point μ = 0 (short-wavelength modes) while tension-dominated modes have μ ≈ −L̃²/π²,
so a Lanczos iteration on μ directly cannot separate it.  We therefore solve the reciprocal pencil

    A v = θ (−G) v,     θ = 1/μ,   wanted: the smallest positive θ,

by shift-invert Lanczos (ARPACK ``mode="buckling"``: OP = (A + σG)⁻¹ (−G) in the A-inner product) with
a shift 0 < σ < θ₁.  For such σ, A + σG is positive definite; in general, by Sylvester's law of inertia,

    ν(σ) := #{negative eigenvalues of A + σG} = #{θ_i ∈ (0, σ)}  = #{μ_i > 1/σ}        (spectrum slicing)

so the shift is chosen by inertia counts, and the same counts certify that no eigenvalue was missed.
The inertia comes from a sparse LDLᵀ: SuperLU in symmetric mode with diagonal pivoting only
(``diag_pivot_thresh=0``, ``perm_r == perm_c`` is checked), i.e. P (A + σG) Pᵀ = L D Lᵀ with D = diag(U);
small problems fall back to / are cross-checked by the dense Bunch–Kaufman ``scipy.linalg.ldl``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as sla

__all__ = ["inertia", "certify", "EigenResult", "smallest_positive_reciprocal", "DENSE_LIMIT"]

#: Below this size the eigen solve and the inertia counts are done densely (exact LAPACK).
DENSE_LIMIT = 600


def inertia(M: sp.spmatrix | np.ndarray, *, dense: bool | None = None) -> tuple[int, int, int]:
    """(n_negative, n_zero, n_positive) eigenvalues of the symmetric matrix M.

    Sparse: SuperLU LDLᵀ with diagonal pivoting (raises RuntimeError if SuperLU had to pivot off the
    diagonal, since then diag(U) no longer gives the inertia).  Dense: ``scipy.linalg.ldl``.
    """
    n = M.shape[0]
    if dense is None:
        dense = n <= DENSE_LIMIT
    if dense:
        Md = M.toarray() if sp.issparse(M) else np.asarray(M)
        _, D, _ = la.ldl(Md)
        ev = []
        i = 0
        while i < n:  # D is block diagonal with 1×1 and 2×2 blocks
            if i + 1 < n and D[i + 1, i] != 0.0:
                ev.extend(np.linalg.eigvalsh(D[i : i + 2, i : i + 2]))
                i += 2
            else:
                ev.append(D[i, i])
                i += 1
        d = np.asarray(ev)
    else:
        lu = sla.splu(
            sp.csc_matrix(M),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options=dict(SymmetricMode=True),
        )
        if not np.array_equal(lu.perm_r, lu.perm_c):
            raise RuntimeError("SuperLU pivoted off the diagonal; inertia from diag(U) is invalid")
        d = lu.U.diagonal()
    tol = 1e-14 * max(1.0, float(np.abs(d).max()))
    return int((d < -tol).sum()), int((np.abs(d) <= tol).sum()), int((d > tol).sum())


@dataclass
class EigenResult:
    """Result of ``smallest_positive_reciprocal``.

    Attributes
    ----------
    mu : ndarray, shape (k,)
        Largest eigenvalues μ of −G v = μ A v, descending (μ = ε values).
    vectors : ndarray, shape (n, k)
        Eigenvectors, A-normalized (vᵀ A v = 1).
    certificate : dict
        ``residuals`` (relative ‖(−G − μA) v‖ / (‖G v‖ + |μ| ‖A v‖)), ``shift`` σ, ``inertia_below`` ν at
        θ₁(1 − δ) (must be 0), ``inertia_above`` ν at θ_k(1 + δ) and ``expected_above`` (the number of
        computed θ below that point; equal when none was missed), ``delta``, ``certified`` and ``message``.
    """

    mu: np.ndarray
    vectors: np.ndarray
    certificate: dict[str, Any] = field(default_factory=dict)


def _solve_dense(A: np.ndarray, mG: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    mu, V = la.eigh(mG, A)  # ascending μ, Vᵀ A V = I
    return mu[::-1][:k], V[:, ::-1][:, :k]


def smallest_positive_reciprocal(
    A: sp.spmatrix,
    G: sp.spmatrix,
    k: int,
    *,
    mu_guess: float | None = None,
    rtol_residual: float = 1e-8,
    max_shift_steps: int = 40,
    sigma_max: float = 1e12,
) -> EigenResult:
    """The k largest μ of −G v = μ A v (A SPD, G symmetric indefinite), with an inertia certificate.

    Parameters
    ----------
    A : sparse (n, n)
        Bending matrix, symmetric positive definite.
    G : sparse (n, n)
        Geometric stiffness, symmetric.
    k : int
        Number of eigenpairs (k + 1 are computed internally, to size the certificate's margin).
    mu_guess : float, optional
        Estimate of μ₁ (e.g. from a coarser mesh); the shift starts at σ = 0.9/mu_guess.
    rtol_residual : float
        Residual bound for ``certified``.
    max_shift_steps : int
        Bound on the inertia-guided shift search.
    sigma_max : float
        Largest shift tried: if ν(σ_max) = 0 there is no μ > 1/σ_max and the planar state is certified
        stable for every ε > 1/σ_max (``certificate["stable"]``).

    Returns
    -------
    EigenResult
        μ descending.  If fewer than k positive μ exist, only those are returned.
    """
    n = A.shape[0]
    A = sp.csr_matrix(A)
    G = sp.csr_matrix(G)
    kk = min(k + 1, n - 1)
    cert: dict[str, Any] = {"n": n}
    messages: list[str] = []

    if n <= DENSE_LIMIT:
        mu, V = _solve_dense(A.toarray(), -G.toarray(), kk)
        cert["method"] = "dense eigh"
        cert["shift"] = float("nan")
    else:
        # --- shift search: largest σ (geometric steps) with ν(σ) = 0, i.e. σ < θ₁ -----------------
        sigma = 0.9 / mu_guess if mu_guess else 1.0 / _rayleigh_seed(A, G)
        steps = 0
        counts: list[tuple[float, int]] = []
        nneg = inertia(A + sigma * G)[0]
        counts.append((sigma, nneg))
        if nneg > 0:  # σ ≥ θ₁: walk down
            while nneg > 0 and steps < max_shift_steps:
                sigma /= 2.0
                nneg = inertia(A + sigma * G)[0]
                counts.append((sigma, nneg))
                steps += 1
        elif not mu_guess:  # no estimate: walk up ×8 to bracket θ₁, then two geometric bisections
            hi = None
            while steps < max_shift_steps and sigma < sigma_max:
                trial = min(8.0 * sigma, sigma_max)
                m = inertia(A + trial * G)[0]
                counts.append((trial, m))
                steps += 1
                if m > 0:
                    hi = trial
                    break
                sigma = trial
            for _ in range(2 if hi else 0):
                mid = math.sqrt(sigma * hi)
                m = inertia(A + mid * G)[0]
                counts.append((mid, m))
                if m > 0:
                    hi = mid
                else:
                    sigma = mid
        cert["shift_search"] = [(float(s), int(c)) for s, c in counts]
        if counts[-1][1] == 0 and counts[-1][0] >= sigma_max:
            cert.update(
                certified=True, stable=True, shift=float(sigma),
                message=f"inertia ν(σ = {sigma_max:.0e}) = 0: no μ > {1 / sigma_max:.0e} (stable)",
            )
            return EigenResult(np.empty(0), np.empty((n, 0)), cert)
        if inertia(A + sigma * G)[0] > 0:
            messages.append("no shift below θ₁ found")
        cert["shift"] = float(sigma)
        lu = sla.splu(sp.csc_matrix(A + sigma * G))
        OPinv = sla.LinearOperator((n, n), matvec=lu.solve, dtype=float)
        try:
            # NOTE: a fixed start vector: ARPACK's default one comes from a generator whose state persists
            # across calls in a process, so a result depended on what the process had solved before
            v0 = np.random.default_rng(0).standard_normal(n)
            theta, V = sla.eigsh(
                A, k=kk, M=-G, sigma=sigma, which="LA", mode="buckling", OPinv=OPinv, tol=1e-12, maxiter=5000,
                v0=v0,
            )
        except sla.ArpackNoConvergence as exc:
            theta, V = exc.eigenvalues, exc.eigenvectors
            messages.append(f"ARPACK converged {len(theta)} of {kk} pairs")
        keep = theta > 0
        theta, V = theta[keep], V[:, keep]
        order = np.argsort(theta)
        theta, V = theta[order], V[:, order]
        mu = 1.0 / theta
        cert["method"] = "ARPACK shift-invert (buckling mode) + SuperLU LDLᵀ inertia"

    # NOTE: μ below 1e-12 (θ above σ_max) is round-off of a zero/negative eigenvalue (the spectrum's
    # scale is |μ| ~ L̃²/π² ~ 1), never a physical threshold.
    pos = mu > 1.0 / sigma_max
    mu, V = mu[pos], V[:, pos]
    if mu.size == 0:
        if n <= DENSE_LIMIT:  # exact dense spectrum: no positive μ at all
            cert.update(certified=True, stable=True, message="no positive μ (dense): stable for every ε > 0")
        else:
            cert.update(certified=False, stable=False, message="ARPACK returned no positive μ")
        return EigenResult(mu, V, cert)
    cert["stable"] = False
    V = V / np.sqrt(np.einsum("ij,ij->j", V, A @ V))[None, :]
    kc = min(k, mu.size)
    cert.update(certify(A, G, mu, V, kc, rtol_residual=rtol_residual))
    if messages:
        cert["certified"] = False
        cert["message"] = "; ".join(messages + [cert["message"]])
    return EigenResult(mu[:kc], V[:, :kc], cert)


def certify(
    A: sp.spmatrix, G: sp.spmatrix, mu: np.ndarray, V: np.ndarray, k: int, *, rtol_residual: float = 1e-8
) -> dict[str, Any]:
    """Residual and inertia certificate of the k largest computed μ (descending) with vectors V.

    Let θ_i = 1/μ_i (ascending).  Certified when every relative residual ‖(−G − μA)v‖/(‖Gv‖ + |μ|‖Av‖)
    is below ``rtol_residual``, ν(θ₁(1 − δ)) = 0 (no μ above μ₁ exists) and ν(θ_k(1 + δ)) equals the
    number of computed θ below θ_k(1 + δ) (none missed in between).  δ = min(10⁻³, half the relative gap
    from θ_k to the next computed θ_{k+1}), so pass k + 1 pairs when available.
    """
    mu = np.asarray(mu, float)
    res = np.linalg.norm(-(G @ V) - mu[None, :] * (A @ V), axis=0) / (
        np.linalg.norm(G @ V, axis=0) + np.abs(mu) * np.linalg.norm(A @ V, axis=0)
    )
    theta = 1.0 / mu
    gap = (theta[k] - theta[k - 1]) / theta[k - 1] if theta.size > k else 2e-3
    delta = float(min(1e-3, 0.5 * gap)) if gap > 0 else 1e-3
    below = inertia(A + theta[0] * (1 - delta) * G)[0]
    above_at = theta[k - 1] * (1 + delta)
    above = inertia(A + above_at * G)[0]
    expected = int((theta < above_at).sum())
    messages = []
    if below != 0:
        messages.append(f"inertia {below} ≠ 0 just below θ₁: a larger μ was missed")
    if above != expected:
        messages.append(f"inertia {above} ≠ {expected} just above θ_k: eigenvalues missed")
    if not np.all(res[:k] < rtol_residual):
        messages.append(f"residual {res[:k].max():.2e} ≥ {rtol_residual:.0e}")
    return {
        "residuals": [float(r) for r in res[:k]],
        "inertia_below": int(below),
        "inertia_above": int(above),
        "expected_above": expected,
        "delta": delta,
        "certified": not messages,
        "message": "; ".join(messages) if messages else "certified",
    }


def _rayleigh_seed(A: sp.csr_matrix, G: sp.csr_matrix) -> float:
    """A lower bound on μ₁ to start the shift search: max_i (−G_ii / A_ii), the largest Rayleigh
    quotient of a single basis function (μ₁ is the maximum of all Rayleigh quotients).  Its reciprocal
    is ≥ θ₁, so the search then walks the shift down until the inertia count is zero."""
    d = -G.diagonal() / A.diagonal()
    m = float(d.max())
    return m if m > 0 else 1.0
