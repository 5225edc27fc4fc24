r"""Certified top eigenpairs of a symmetric-definite pencil −G v = μ A v (A SPD), by Sylvester inertia.

Used for the buckling threshold (Eq. K2 of :mod:`solvers.dmesh.buckling`) and, through :func:`inertia`,
the wrinkled state's minimum certificate.

Method: shift-invert Lanczos (ARPACK, ``eigsh`` mode 3) with a shift σ above μ₁, so that the eigenvalues
nearest σ are the largest ones; σ is placed by LDLᵀ inertia counts of −G − mA (just above a guess, or
else a scan by decades and three geometric bisections), so that no eigenvalue lies above σ.  By
Sylvester's law of inertia the number of eigenvalues μ > m equals the number of positive eigenvalues of
−G − mA.  The result is certified by (i) that count at σ, (ii) relative residuals
‖Gv + μAv‖ / ((‖G‖ + μ‖A‖)‖v‖), and (iii) an inertia count at a cut below the reported modes equal to the
number of modes found above it (no eigenvalue missed).  Inertia comes from a sparse LU with symmetric
(minimum-degree) ordering and no pivoting (SuperLU ``SymmetricMode``), so that diag(U) carries the signs
of D in M = PᵀLDLᵀP; the factorization is accepted only if the row and column permutations agree and a
test solve has a small residual.  Problems up to :data:`DENSE_MAX` dofs are solved densely.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["DENSE_MAX", "RESIDUAL_TOL", "EigenResult", "inertia", "certify_top", "top_eigenpairs"]

#: Problems up to this many free dofs are solved densely (scipy.linalg.eigh on the full pencil).
DENSE_MAX = 1200
#: Residual below which an eigenpair counts as converged.
RESIDUAL_TOL = 1e-8

@dataclass
class EigenResult:
    """Top eigenpairs of (K2): ``values`` descending, ``vectors`` (n_free, k), and the certificate."""

    values: np.ndarray
    vectors: np.ndarray
    certified: bool
    certificate: dict[str, Any] = field(default_factory=dict)
    message: str = ""


def _ldlt(M: sp.spmatrix) -> tuple[Any, np.ndarray, bool]:
    """Sparse LU without pivoting under a symmetric ordering: (factor, diag(U), trustworthy)."""
    Mc = sp.csc_matrix(M)
    lu = spla.splu(Mc, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True})
    d = lu.U.diagonal()
    ok = bool(np.array_equal(lu.perm_r, lu.perm_c)) and bool(np.all(np.isfinite(d)))
    b = np.random.default_rng(0).standard_normal(Mc.shape[0])
    x = lu.solve(b)
    res = np.linalg.norm(Mc @ x - b) / (np.linalg.norm(b) + 1e-300)
    return lu, d, ok and bool(res < 1e-8)


def inertia(M: sp.spmatrix) -> tuple[int, int, int, bool]:
    """Sylvester inertia (n₊, n₋, n₀) of a sparse symmetric matrix and whether it is trustworthy.

    Sparse LU with symmetric minimum-degree ordering and no pivoting: P M Pᵀ = L U, U = D Lᵀ, so the
    signs of diag(U) are those of D.  Trustworthy if perm_r = perm_c (no pivoting happened) and a solve
    with a random right-hand side has relative residual < 1e-8.
    """
    _, d, ok = _ldlt(M)
    return int(np.sum(d > 0)), int(np.sum(d < 0)), int(np.sum(d == 0)), ok


def _count_above(G: sp.spmatrix, A: sp.spmatrix, m: float) -> tuple[int, bool]:
    """Number of eigenvalues μ > m of (K2): n₊(−G − mA) (Sylvester)."""
    npos, _, nzero, ok = inertia((-G - m * A).tocsc())
    return npos, ok and nzero == 0


def _residuals(G: sp.spmatrix, A: sp.spmatrix, values: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    nG = spla.norm(G, 1)
    nA = spla.norm(A, 1)
    R = -(G @ vectors) - (A @ vectors) * values[None, :]
    return np.linalg.norm(R, axis=0) / ((nG + np.abs(values) * nA) * np.linalg.norm(vectors, axis=0))


def certify_top(G: sp.spmatrix, A: sp.spmatrix, values: np.ndarray, vectors: np.ndarray, n_wanted: int,
             sigma: float | None, count_sigma: int | None) -> tuple[bool, dict[str, Any], str]:
    """Residual and inertia certificate of the top ``n_wanted`` of the computed eigenpairs."""
    res = _residuals(G, A, values, vectors)
    cert: dict[str, Any] = {"residuals": res.tolist(), "residual_tol": RESIDUAL_TOL}
    msgs = []
    ok = bool(np.all(res[:n_wanted] < RESIDUAL_TOL))
    if not ok:
        msgs.append(f"residual {np.max(res[:n_wanted]):.2e} > {RESIDUAL_TOL:g}")
    if sigma is not None:
        cert["shift"] = float(sigma)
        cert["count_above_shift"] = count_sigma
        if count_sigma != 0:
            ok = False
            msgs.append(f"{count_sigma} eigenvalues above the shift")
    # cut at the widest relative gap below the n_wanted-th value among the computed ones
    k = values.size
    if k > n_wanted:
        gaps = (values[n_wanted - 1 : k - 1] - values[n_wanted:k]) / np.abs(values[0])
        j = n_wanted - 1 + int(np.argmax(gaps))  # cut between values[j] and values[j+1]
        cut = 0.5 * (values[j] + values[j + 1])
    else:
        j = k - 1
        cut = values[-1] - 1e-3 * abs(values[0])
    cnt, cnt_ok = _count_above(G, A, cut)
    cert.update({"cut": float(cut), "count_above_cut": cnt, "expected_above_cut": j + 1,
                 "inertia_reliable": cnt_ok})
    if cnt != j + 1 or not cnt_ok:
        ok = False
        msgs.append(f"inertia above cut {cut:.4g}: {cnt} (expected {j + 1}, reliable={cnt_ok})")
    return ok, cert, "; ".join(msgs)


def _bracket_top(G: sp.spmatrix, A: sp.spmatrix, guess: float | None, m_min: float = 1e-14
                 ) -> tuple[float | None, float | None, list[tuple[float, int, bool]]]:
    """Shift σ with no eigenvalue of (K2) above it (inertia counts n(μ > m)).

    With a ``guess`` (from a coarser mesh): σ = 1.05·guess, raised by factors 1.5 until n(μ > σ) = 0.
    Without: m scans down from 1 by factors of 10 until n(μ > m) > 0, then three geometric bisections
    leave μ₁ within a factor 10^(1/8) ≈ 1.33 below σ.
    Returns (σ, lower end, [(m, count, reliable), ...]); σ is None when no
    eigenvalue exceeds ``m_min`` or an inertia count is unreliable.
    """
    tries: list[tuple[float, int, bool]] = []

    def count(m: float) -> int:
        c, ok = _count_above(G, A, m)
        tries.append((float(m), int(c), bool(ok)))
        if not ok:
            raise ArithmeticError
        return c

    try:
        if guess is not None and guess > 0:
            # a guess from a coarser mesh: σ just above it, raised until nothing is above
            hi = 1.05 * float(guess)
            while count(hi) > 0:
                hi *= 1.5
            return hi, None, tries
        m = 1.0
        while count(m) > 0:  # move up until nothing is above
            m *= 10.0
        hi = m
        lo = hi / 10.0
        while count(lo) == 0:
            hi, lo = lo, lo / 10.0
            if lo < m_min:
                return None, hi, tries
        for _ in range(3):
            mid = float(np.sqrt(lo * hi))
            if count(mid) == 0:
                hi = mid
            else:
                lo = mid
    except ArithmeticError:
        return None, None, tries
    return hi, lo, tries


def top_eigenpairs(G: sp.spmatrix, A: sp.spmatrix, k: int, shift_guess: float | None = None,
                   extra: int = 2) -> EigenResult:
    """The k largest eigenvalues μ of −G v = μ A v (A SPD), certified (see module docstring).

    Parameters
    ----------
    G, A : sparse matrices, shape (n, n)
        G₁ (indefinite) and A₁ (symmetric positive definite).
    k : int
        Number of wanted eigenpairs.
    shift_guess : float, optional
        Estimate of μ₁ (e.g. from a coarser mesh): starts the inertia scan that places the shift.
    extra : int
        Eigenpairs computed beyond k, to place the inertia cut in a gap.
    """
    n = G.shape[0]
    kk = min(k + extra, n - 1)
    if n <= DENSE_MAX:
        w, V = sla.eigh(-G.toarray(), A.toarray())
        idx = np.argsort(w)[::-1][:kk]
        vals, vecs = w[idx], V[:, idx]
        ok, cert, msg = certify_top(G, A, vals, vecs, k, None, None)
        cert["method"] = "dense eigh"
        return EigenResult(vals[:k], vecs[:, :k], ok, cert, msg)
    sigma, lo, tries = _bracket_top(G, A, shift_guess)
    if sigma is None:
        return EigenResult(np.zeros(0), np.zeros((n, 0)), False, {"shift_tries": tries},
                           f"no eigenvalue above {lo:.3g} (planar state stable for ε > {lo:.3g})"
                           if lo is not None else "could not bracket μ₁ (unreliable inertia)")
    M = (-G - sigma * A).tocsc()
    lu, _, _ = _ldlt(M)  # the factorization that certified n(μ > σ) = 0 also applies the shift-invert
    OPinv = spla.LinearOperator(M.shape, matvec=lu.solve, dtype=float)
    ncv = min(n - 1, max(2 * kk + 1, 40))
    # NOTE: a fixed start vector: ARPACK's default one comes from a generator whose state persists across
    # calls in a process, so a result depended on what the process had solved before
    v0 = np.random.default_rng(0).standard_normal(M.shape[0])
    w, V = spla.eigsh(-G.tocsc(), k=kk, M=A.tocsc(), sigma=sigma, which="LM", OPinv=OPinv, ncv=ncv,
                      tol=1e-12, maxiter=5000, v0=v0)
    idx = np.argsort(w)[::-1]
    vals, vecs = w[idx], V[:, idx]
    ok, cert, msg = certify_top(G, A, vals, vecs, k, sigma, 0)
    cert["method"] = "shift-invert Lanczos (ARPACK)"
    cert["shift_tries"] = tries
    return EigenResult(vals[:k], vecs[:, :k], ok, cert, msg)

