r"""Buckling threshold ε_c of the planar state on the discrete mesh (linear stability, Part I's criterion).

Model (Xin & Davidovitch, Part II, Sec. II.A, Eq. 5; Part I for the stability analysis)
---------------------------------------------------------------------------------------
The total discrete energy is U = E_s + E_b − Work, with E_s the Green–Lagrange Hookean stretching
energy (:mod:`solvers.dmesh.stretching`, Eq. S1) and E_b the bending energy (:mod:`solvers.dmesh.bending`,
Eq. B1–B2) with B = ε T (units Y W², W = 1).  At the planar state (ζ = 0) the in-plane and out-of-plane
variations decouple and the out-of-plane block of the Hessian is

    ∂²U/∂ζ∂ζ = T (G₁ + ε A₁),                                                              (K1)

    ζᵀ G₁ ζ = Σ_τ A₀ s_ij ∂_iζ ∂_jζ ,  s = S/T             (geometric stiffness, unit-load prestress)
    ζᵀ A₁ ζ = ∂²E_b/∂ζ² at B = 1                           (bending stiffness)

with S the per-triangle second Piola–Kirchhoff stress of the discrete planar state (the ζζ block of the
stretching Hessian at ζ = 0 is exactly the geometric part) and ∂_iζ the linear-triangle gradients.  The
planar state is unstable iff (K1) has a negative eigenvalue; ε_c, the largest ε for which it does, is the
largest eigenvalue μ₁ of the symmetric-definite pencil

    −G₁ v = μ A₁ v       (A₁ positive definite once ζ = 0 at the clamps removes the rigid modes).    (K2)

By Sylvester's law of inertia the number of eigenvalues μ > m equals the number of positive eigenvalues
of −G₁ − m A₁, i.e. the number of unstable directions of (K1) at ε = m: the certificate.

Eigen solve
-----------
Shift-invert Lanczos (ARPACK, ``eigsh`` mode 3) on (K2) with a shift σ above μ₁, so that the eigenvalues
nearest σ are the largest ones; σ is placed by LDLᵀ inertia counts of −G₁ − mA₁ (just above a guess
from a 4× coarser mesh, or else a scan by decades and three geometric bisections), so that no eigenvalue
lies above σ.  The result is certified by (i) that count, (ii) relative residuals
‖G₁v + μA₁v‖ / ((‖G₁‖ + μ‖A₁‖)‖v‖), and (iii) an inertia count at a cut below the reported modes
equal to the number of modes found above it (no eigenvalue missed).  Inertia comes from a sparse LU
with symmetric (minimum-degree) ordering and no pivoting (SuperLU ``SymmetricMode``), so that diag(U)
carries the signs of D in M = PᵀLDLᵀP; the factorization is accepted only if the row and column
permutations agree and a test solve has a small residual.

Clamps: ζ = 0 on x = ±L̃/2 (dofs removed) and ∂ₓζ = 0 through the bending stencil's mirror ghosts.

Discretization error of ε_c has two parts of opposite sign on the ribbon: the buckling operators
(G₁, A₁ on a given prestress) and the planar prestress itself; they partly cancel, so a plain
Richardson extrapolation of ε_c over levels fails.  ``benchmarks/bench_buckling_dmesh.py --split-levels``
separates them by re-solving with a fine-level prestress interpolated onto each mesh.

Prestress in the linear (T̃ → 0) limit: the Green–Lagrange planar state departs from linear elasticity at
O(T̃) (:mod:`solvers.dmesh.planar`), so s = S/T depends weakly on T̃; :func:`buckling_spectrum` takes a
``prestress_T`` to solve the planar state at another load (e.g. 1e-6) and normalize by it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from solvers.api import NotSupported, Resolution, Scene, SolveMeta, Solution, Spectrum
from solvers.dmesh.bending import BendingStencil, bending_hessian, bending_stencil
from solvers.dmesh.mesh import TriangleLocator
from solvers.dmesh.planar import planar_mesh, solve_planar
from solvers.dmesh.stretching import reference_triangles, second_piola_kirchhoff, stretching_hessian

__all__ = [
    "BucklingOperators",
    "EigenResult",
    "buckling_operators",
    "uniform_prestress_operators",
    "inertia",
    "top_eigenpairs",
    "mode_observables",
    "buckling_spectrum",
    "solve",
]

#: Problems up to this many free dofs are solved densely (scipy.linalg.eigh on the full pencil).
DENSE_MAX = 1200
#: Residual below which an eigenpair counts as converged.
RESIDUAL_TOL = 1e-8


@dataclass(frozen=True)
class BucklingOperators:
    """Out-of-plane operators of (K2) on the free ζ dofs.

    Attributes
    ----------
    points : ndarray, shape (n, 2)
        Reference vertices of the (full-sheet) mesh.
    triangles : ndarray of int, shape (m, 3)
    free : ndarray of int, shape (n_free,)
        Vertices whose ζ is a dof (not clamped).
    G : scipy.sparse.csr_matrix, shape (n_free, n_free)
        Geometric stiffness G₁ with the unit-load prestress s = S/T.
    A : scipy.sparse.csr_matrix, shape (n_free, n_free)
        Bending stiffness A₁ (B = 1).
    stress : ndarray, shape (m, 3)
        Per-triangle unit-load prestress (s_xx, s_yy, s_xy).
    """

    points: np.ndarray
    triangles: np.ndarray
    free: np.ndarray
    G: sp.csr_matrix
    A: sp.csr_matrix
    stress: np.ndarray


@dataclass
class EigenResult:
    """Top eigenpairs of (K2): ``values`` descending, ``vectors`` (n_free, k), and the certificate."""

    values: np.ndarray
    vectors: np.ndarray
    certified: bool
    certificate: dict[str, Any] = field(default_factory=dict)
    message: str = ""


def _restrict(M: sp.spmatrix, free: np.ndarray) -> sp.csr_matrix:
    M = M.tocsr()
    return M[free][:, free].tocsr()


def buckling_operators(
    points: np.ndarray,
    triangles: np.ndarray,
    u_planar: np.ndarray,
    nu: float,
    T: float,
    clamps: tuple[float, ...],
    stencil: BendingStencil | None = None,
    bending_at_reference: bool = False,
) -> BucklingOperators:
    """G₁ and A₁ of (K2) at a planar state.

    Parameters
    ----------
    points, triangles : ndarray
        Reference mesh (counter-clockwise).
    u_planar : ndarray, shape (n, 3)
        Planar displacement (ζ = 0) solving the stretching problem at load T.
    nu : float
        Poisson ratio.
    T : float
        The load T̃ that produced ``u_planar`` (the prestress is normalized by it).
    clamps : tuple of float
        x positions of the clamped edges (ζ = 0 there; mirror ghosts for ∂ₓζ = 0).
    stencil : BendingStencil, optional
        Pre-built bending stencil for this mesh and clamps.
    bending_at_reference : bool
        Evaluate A₁ at the flat reference instead of the planar state (they differ at O(T̃)).
    """
    ref = reference_triangles(points, triangles)
    u = np.asarray(u_planar, float).reshape(-1, 3)
    if np.any(u[:, 2] != 0.0):
        raise ValueError("the prestressed state must be planar (ζ = 0)")
    st = stencil if stencil is not None else bending_stencil(points, triangles, clamps)
    Gfull = stretching_hessian(ref, u, 1.0, nu, components=(2,)) / T
    Afull = bending_hessian(st, np.zeros_like(u) if bending_at_reference else u, 1.0, nu, components=(2,))
    clamped = np.zeros(ref.n_vertices, bool)
    for xc in clamps:
        clamped |= np.abs(ref.points[:, 0] - xc) < 1e-9
    free = np.flatnonzero(~clamped)
    S = second_piola_kirchhoff(ref, u, 1.0, nu) / T
    return BucklingOperators(
        points=ref.points, triangles=ref.triangles, free=free,
        G=_restrict(Gfull, free), A=_restrict(Afull, free),
        stress=np.column_stack([S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]]),
    )


def uniform_prestress_operators(
    points: np.ndarray,
    triangles: np.ndarray,
    stress: tuple[float, float, float],
    nu: float,
    clamps: tuple[float, ...] = (),
    dirichlet: np.ndarray | None = None,
) -> BucklingOperators:
    """G₁ and A₁ for a prescribed uniform unit prestress (s_xx, s_yy, s_xy) on a flat sheet.

    ``dirichlet`` (bool per vertex) adds ζ = 0 vertices beyond the clamps (e.g. simply supported edges).
    Used for closed-form plate-buckling checks.
    """
    ref = reference_triangles(points, triangles)
    s = np.array([[stress[0], stress[2]], [stress[2], stress[1]]])
    g = ref.grad_shape
    Ke = np.einsum("mpa,ab,mqb->mpq", g, s, g) * ref.area[:, None, None]
    rows = np.repeat(ref.triangles, 3, axis=1).ravel()
    cols = np.tile(ref.triangles, (1, 3)).ravel()
    n = ref.n_vertices
    Gfull = sp.coo_matrix((Ke.ravel(), (rows, cols)), shape=(n, n)).tocsr()
    st = bending_stencil(points, triangles, clamps)
    Afull = bending_hessian(st, np.zeros((n, 3)), 1.0, nu, components=(2,))
    fixed = np.zeros(n, bool) if dirichlet is None else np.asarray(dirichlet, bool).copy()
    for xc in clamps:
        fixed |= np.abs(ref.points[:, 0] - xc) < 1e-9
    free = np.flatnonzero(~fixed)
    return BucklingOperators(
        points=ref.points, triangles=ref.triangles, free=free,
        G=_restrict(Gfull, free), A=_restrict(Afull, free),
        stress=np.tile(np.array(stress, float), (ref.n_triangles, 1)),
    )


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


def _certify(G: sp.spmatrix, A: sp.spmatrix, values: np.ndarray, vectors: np.ndarray, n_wanted: int,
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
        ok, cert, msg = _certify(G, A, vals, vecs, k, None, None)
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
    w, V = spla.eigsh(-G.tocsc(), k=kk, M=A.tocsc(), sigma=sigma, which="LM", OPinv=OPinv, ncv=ncv,
                      tol=1e-12, maxiter=5000)
    idx = np.argsort(w)[::-1]
    vals, vecs = w[idx], V[:, idx]
    ok, cert, msg = _certify(G, A, vals, vecs, k, sigma, 0)
    cert["method"] = "shift-invert Lanczos (ARPACK)"
    cert["shift_tries"] = tries
    return EigenResult(vals[:k], vecs[:, :k], ok, cert, msg)


def mode_observables(
    points: np.ndarray, triangles: np.ndarray, zeta: np.ndarray, L: float
) -> dict[str, float]:
    """Shape observables of a mode ζ (per vertex) on the full sheet.

    Returns
    -------
    dict with
        ``x_peak, y_peak`` : position of max |ζ|;
        ``clamp_distance`` : L̃/2 − |x_peak|;
        ``zero_spacing`` : |y⁺ − y⁻|, the zero crossings of ζ(x_peak, y) nearest y_peak (the paper's
        wavelength definition, Part II Sec. V; a half period of a sinusoid); NaN if one is missing;
        ``parity_x, parity_y`` : ⟨ζ(x,y) ζ(−x,y)⟩/⟨ζ²⟩ and ⟨ζ(x,y) ζ(x,−y)⟩/⟨ζ²⟩ (±1 for even/odd);
        ``corner_fraction`` : share of ∫ζ² within 0.25 W of the four corners.
    """
    z = np.asarray(zeta, float)
    loc = TriangleLocator.build(points, triangles)
    i = int(np.argmax(np.abs(z)))
    xp, yp = points[i]
    ys = np.linspace(-0.5, 0.5, 2001)
    prof = loc.interpolate(z, np.full_like(ys, xp), ys)[0] * np.sign(z[i])
    j = int(np.argmin(np.abs(ys - yp)))
    sgn = np.sign(prof)

    def crossing(step: int) -> float:
        k = j
        while 0 <= k + step < ys.size:
            if sgn[k + step] != sgn[j] and sgn[k + step] != 0:
                a, b = prof[k], prof[k + step]
                return float(ys[k] + (ys[k + step] - ys[k]) * a / (a - b))
            k += step
        return float("nan")

    yplus, yminus = crossing(+1), crossing(-1)
    zx = loc.interpolate(z, -points[:, 0], points[:, 1])[0]
    zy = loc.interpolate(z, points[:, 0], -points[:, 1])[0]
    nz = float(np.sum(z * z))
    ref = reference_triangles(points, triangles)
    zc = z[triangles].mean(axis=1)
    cen = points[triangles].mean(axis=1)
    dc = np.min(np.hypot(np.abs(cen[:, 0])[:, None] - 0.5 * L, np.abs(cen[:, 1])[:, None] - 0.5), axis=1)
    w2 = ref.area * zc * zc
    return {
        "x_peak": float(xp),
        "y_peak": float(yp),
        "clamp_distance": float(0.5 * L - abs(xp)),
        "zero_spacing": float(abs(yplus - yminus)),
        "parity_x": float(np.nansum(z * zx) / nz),
        "parity_y": float(np.nansum(z * zy) / nz),
        "corner_fraction": float(np.sum(w2[dc < 0.25]) / np.sum(w2)),
    }


def _full_planar_state(scene: Scene, n_triangles: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, Solution]:
    """Planar state on the full (mirrored quarter) mesh: points, triangles, displacement (n, 3), solution.

    The planar solver works on the quarter mesh; the full mesh is its exact mirror image, so sampling the
    quarter solution at the full mesh's vertices returns the vertex values exactly.
    """
    pscene = scene.replace(state="planar")
    res_budget = _BudgetResolution(n_triangles)
    sol = solve_planar(pscene, res_budget)  # type: ignore[arg-type]
    pts, tri = planar_mesh(scene.L, n_triangles, symmetric=False)
    u = sol.sample_displacement(pts[:, 0], pts[:, 1]).T.copy()
    u[:, 2] = 0.0
    if not np.all(np.isfinite(u)):
        raise RuntimeError("planar displacement could not be sampled at every vertex")
    return pts, tri, u, sol


class _BudgetResolution:
    """Duck-typed Resolution with a fixed triangle budget (budgets off the tier grid)."""

    def __init__(self, n: int) -> None:
        self._n = int(n)
        self.tier, self.level = "custom", 0

    def n_triangles(self, L: float) -> int:
        return self._n

    def key(self) -> str:
        return f"n{self._n}"


def buckling_spectrum(
    scene: Scene,
    n_triangles: int,
    *,
    prestress_T: float | None = None,
    shift_guess: float | None = None,
    bending_at_reference: bool = False,
) -> tuple[BucklingOperators, EigenResult, dict[str, Any]]:
    """Operators and certified top eigenpairs of (K2) for a scene on a mesh of ``n_triangles``.

    Parameters
    ----------
    scene : Scene
        Physical scene (L̃, ν, T̃, loading, clamp); ``n_modes`` eigenpairs are computed.
    n_triangles : int
        Full-sheet triangle budget.
    prestress_T : float, optional
        Load at which the planar prestress is solved (default ``scene.T``); s = S/prestress_T.
    shift_guess : float, optional
        Estimate of ε_c to place the shift; if omitted on a large problem, the same problem on a 4× coarser
        mesh provides it (recursively).
    bending_at_reference : bool
        Bending Hessian at the flat reference instead of the planar state.

    Returns
    -------
    (BucklingOperators, EigenResult, info) ; info has timings, planar convergence and the shift source.
    """
    if scene.clamp != "clamped":
        raise NotSupported("dmesh buckling is implemented for clamped short edges only")
    Tp = float(scene.T if prestress_T is None else prestress_T)
    t0 = time.perf_counter()
    pts, tri, u, psol = _full_planar_state(scene.replace(T=Tp), n_triangles)
    t_planar = time.perf_counter() - t0
    t0 = time.perf_counter()
    ops = buckling_operators(pts, tri, u, scene.nu, Tp, (-0.5 * scene.L, 0.5 * scene.L),
                             bending_at_reference=bending_at_reference)
    t_ops = time.perf_counter() - t0
    info: dict[str, Any] = {
        "planar_converged": bool(psol.meta.converged), "planar_message": psol.meta.message,
        "prestress_T": Tp, "n_free": int(ops.free.size),
    }
    if shift_guess is None and ops.free.size > DENSE_MAX and n_triangles // 16 >= 8:
        # NOTE: the shift comes from the same problem on a 4× coarser mesh (recursively, down to a dense
        # solve); it only places the shift — the result is certified by inertia on this mesh.
        t0 = time.perf_counter()
        _, coarse, _ = buckling_spectrum(scene, n_triangles // 16, prestress_T=prestress_T,
                                         bending_at_reference=bending_at_reference)
        if coarse.values.size and coarse.values[0] > 0:
            shift_guess = float(coarse.values[0])
        info["shift_source"] = f"coarse mesh ({n_triangles // 16} triangles): {shift_guess}"
        info["t_coarse"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    eig = top_eigenpairs(ops.G, ops.A, int(scene.n_modes), shift_guess=shift_guess)
    info.update({"t_planar": t_planar, "t_operators": t_ops, "t_eigen": time.perf_counter() - t0})
    return ops, eig, info


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """Buckling state: certified ε-spectrum of the planar state (Eq. K2) on the full-sheet dmesh."""
    t_start = time.perf_counter()
    if scene.state != "buckling":
        raise ValueError(f"solvers.dmesh.buckling solves state 'buckling', got {scene.state!r}")
    n_budget = resolution.n_triangles(scene.L)
    ops, eig, info = buckling_spectrum(scene, n_budget)
    n = ops.points.shape[0]
    Z = np.zeros((n, eig.values.size))
    Z[ops.free] = eig.vectors
    imax = np.argmax(np.abs(Z), axis=0)
    Z = Z / Z[imax, np.arange(Z.shape[1])][None, :]  # max |ζ| = 1, positive at the peak
    loc = TriangleLocator.build(ops.points, ops.triangles)
    obs = [mode_observables(ops.points, ops.triangles, Z[:, k], scene.L) for k in range(Z.shape[1])]
    kinds = ["corner" if o["corner_fraction"] > 0.5 else "bulk" for o in obs]

    def sample_mode(k: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return loc.interpolate(Z[:, int(k)], np.asarray(x, float).ravel(), np.asarray(y, float).ravel())[0]

    cert = dict(eig.certificate)
    cert["mode_observables"] = obs
    converged = bool(eig.certified and info["planar_converged"])
    msg = eig.message if eig.certified else f"eigen solve not certified: {eig.message}"
    if not info["planar_converged"]:
        msg = f"planar prestress not converged: {info['planar_message']}; " + msg
    scalars: dict[str, float] = {}
    if eig.values.size:
        scalars["eps_c"] = float(eig.values[0])
        scalars.update({f"mode0_{k}": v for k, v in obs[0].items()})
        if eig.values.size > 1:
            scalars["gap_ratio_1"] = float((eig.values[0] - eig.values[1]) / eig.values[0])
    meta = SolveMeta(
        solver="dmesh", converged=converged, iterations=0,
        residual=float(np.max(cert["residuals"][: eig.values.size])) if eig.values.size else np.inf,
        n_dofs=int(ops.free.size), wall_time=time.perf_counter() - t_start, message=msg,
        extra={**info, "n_triangles_mesh": int(ops.triangles.shape[0]),
               "prestress": "second Piola-Kirchhoff S/T of the dmesh planar state"},
    )
    return Solution(
        scene=scene, resolution=resolution, meta=meta, points=ops.points.copy(),
        triangles=ops.triangles.copy(),
        spectrum=Spectrum(values=eig.values.copy(), sample_mode=sample_mode, certificate=cert, kinds=kinds),
        diagnostics=scalars,
    )
