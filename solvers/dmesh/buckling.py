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
Certified shift-invert Lanczos with the shift placed by LDLᵀ inertia counts (:mod:`solvers.dmesh.eigen`,
:func:`~solvers.dmesh.eigen.top_eigenpairs`).

The Solution carries, besides the spectrum, the planar state it was computed on (``sample_stress``,
``sample_displacement``, ``energy``, ``realized_tension``; see :func:`solve`).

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
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from solvers.api import NotSupported, Resolution, Scene, SolveMeta, Solution, Spectrum
from solvers.dmesh.bending import BendingStencil, bending_hessian, bending_stencil
from solvers.dmesh.eigen import DENSE_MAX, EigenResult, inertia, top_eigenpairs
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
    "planar_prestress_state",
    "buckling_spectrum",
    "solve",
]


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


def planar_prestress_state(scene: Scene, n_triangles: int
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, Solution]:
    """Planar state on the full (mirrored quarter) mesh: points, triangles, displacement (n, 3), solution.

    The planar solver works on the quarter mesh of the budget ``n_triangles``
    (``Resolution.budget(n_triangles)``: the same mesh as the planar solve of any Resolution with that
    budget); the full mesh is its exact mirror image, so sampling the quarter solution at the full mesh's
    vertices returns the vertex values exactly.
    """
    sol = solve_planar(scene.replace(state="planar"), Resolution.budget(n_triangles))
    pts, tri = planar_mesh(scene.L, n_triangles, symmetric=False)
    u = sol.sample_displacement(pts[:, 0], pts[:, 1]).T.copy()
    u[:, 2] = 0.0
    if not np.all(np.isfinite(u)):
        raise RuntimeError("planar displacement could not be sampled at every vertex")
    return pts, tri, u, sol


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
    ops, eig, info, _ = _spectrum_and_prestress(scene, n_triangles, prestress_T=prestress_T,
                                                shift_guess=shift_guess,
                                                bending_at_reference=bending_at_reference)
    return ops, eig, info


def _spectrum_and_prestress(scene: Scene, n_triangles: int, *, prestress_T: float | None,
                            shift_guess: float | None, bending_at_reference: bool
                            ) -> tuple[BucklingOperators, EigenResult, dict[str, Any], Solution]:
    """:func:`buckling_spectrum`, and the planar Solution (at ``prestress_T``) whose prestress it used."""
    if scene.clamp != "clamped":
        raise NotSupported("dmesh buckling is implemented for clamped short edges only")
    Tp = float(scene.T if prestress_T is None else prestress_T)
    t0 = time.perf_counter()
    pts, tri, u, psol = planar_prestress_state(scene.replace(T=Tp), n_triangles)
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
    return ops, eig, info, psol


def solve(scene: Scene, resolution: Resolution) -> Solution:
    """Buckling state: certified ε-spectrum of the planar state (Eq. K2) on the full-sheet dmesh.

    The Solution carries the spectrum and the planar state it was computed on (at ``scene.T``, the
    quarter-mesh planar solve of the same triangle budget, i.e. exactly the planar Solution of
    ``scene.replace(state="planar")`` at ``resolution``): ``sample_stress``, ``sample_displacement``,
    ``energy`` (the planar enthalpy U) and ``realized_tension``; ``points``/``triangles`` are the full
    mesh of the modes, the mirror image of the planar quarter mesh.
    """
    t_start = time.perf_counter()
    if scene.state != "buckling":
        raise ValueError(f"solvers.dmesh.buckling solves state 'buckling', got {scene.state!r}")
    n_budget = resolution.n_triangles(scene.L)
    # the prestress is the planar state at scene.T (prestress_T = None), so it is also the one returned
    ops, eig, info, planar = _spectrum_and_prestress(scene, n_budget, prestress_T=None, shift_guess=None,
                                                     bending_at_reference=False)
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
        triangles=ops.triangles.copy(), sample_stress=planar.sample_stress,
        sample_displacement=planar.sample_displacement, energy=planar.energy,
        realized_tension=planar.realized_tension,
        spectrum=Spectrum(values=eig.values.copy(), sample_mode=sample_mode, certificate=cert, kinds=kinds),
        diagnostics=scalars,
    )
