r"""Mirror symmetry of the clamped ribbon on the dmesh: the symmetric subspace S1 and its sectors.

The reference mesh is the mirror image of a quarter mesh (:func:`solvers.dmesh.mesh.mirror_quarter`), so
the mesh, clamps and load are invariant under x → −x and y → −y, and so are the discrete stretching and
bending energies.  The mirrors act on displacement fields as (Xin & Davidovitch, Part II, Sec. II: the
ribbon's set-up is mirror symmetric; the pattern's parity is a property of the solution)

    (u_x, u_y, ζ)(x, y) → (−u_x, u_y, p_x ζ)(−x, y),   (u_x, u_y, ζ)(x, y) → (u_x, −u_y, p_y ζ)(x, −y),   (S1)

A critical point of U restricted to the fixed-point set S1(p_x, p_y) is a critical point of the full U
(principle of symmetric criticality, Palais, Commun. Math. Phys. 69, 1979).  Stability is not inherited:
at a symmetric state the Hessian commutes with the mirrors and is block-diagonal in the four sectors of
:func:`sector_bases`, so its inertia (or λ_min) over the full space is the sum (the minimum) over four
quarter-size blocks.

Used by the tension-field (:mod:`solvers.dmesh.tension_field`) and wrinkled
(:mod:`solvers.dmesh.wrinkled`) states.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

__all__ = ["expand_quarter", "expansion_matrix", "sector_bases", "x_mirror_basis"]


def expand_quarter(u_quarter: np.ndarray, source: np.ndarray, flip_x: np.ndarray, flip_y: np.ndarray,
                   zeta_parity: tuple[int, int] = (1, 1)) -> np.ndarray:
    """Full-sheet vertex displacements (n_full, 3) from the quarter's, by the mirrors of S1."""
    u = np.asarray(u_quarter, float)[source].copy()
    u[flip_x, 0] *= -1.0
    u[flip_y, 1] *= -1.0
    u[flip_x, 2] *= zeta_parity[0]
    u[flip_y, 2] *= zeta_parity[1]
    return u


def expansion_matrix(source: np.ndarray, flip_x: np.ndarray, flip_y: np.ndarray,
                     zeta_parity: tuple[int, int] = (1, 1)) -> sp.csr_matrix:
    """D (3 n_full, 3 n_quarter): the linear map of :func:`expand_quarter` on flat dofs (3·vertex + comp).

    Each full dof is ± one quarter dof, so D has exactly one nonzero per row.
    """
    n_full = source.size
    n_src = int(source.max()) + 1
    sig = np.ones((n_full, 3))
    sig[flip_x, 0] *= -1.0
    sig[flip_y, 1] *= -1.0
    sig[flip_x, 2] *= zeta_parity[0]
    sig[flip_y, 2] *= zeta_parity[1]
    rows = np.arange(3 * n_full)
    cols = (3 * source[:, None] + np.arange(3)[None, :]).ravel()
    return sp.csr_matrix((sig.ravel(), (rows, cols)), shape=(3 * n_full, 3 * n_src))


def sector_bases(problem: Any, source: np.ndarray, flip_x: np.ndarray, flip_y: np.ndarray,
                 zeta_parity: tuple[int, int] = (1, 1)) -> dict[str, sp.csr_matrix]:
    """Orthonormal bases R_s (n_q, n_s) of the four mirror-symmetry sectors of the full unknown space.

    The mirrors act on a perturbation δ of a symmetric state as signed permutations, δ(k, i) →
    σ_i δ(mirror(k), i) with σ^x = (−1, +1, p_x), σ^y = (+1, −1, p_y) for (u_x, u_y, ζ).  Sector (c_x, c_y)
    ∈ {±1}² holds the δ with M_x δ = c_x δ, M_y δ = c_y δ; "++" is the symmetric subspace S1 itself.  The
    Hessian at a symmetric state commutes with the mirrors, so K = ⊕_s R_sᵀ K R_s and λ_min(K, M) is the
    smallest of the four sector eigenvalues — the full-space check at quarter-size cost.

    ``problem`` is a full-sheet problem with ``ref``, ``free``, ``n_unknowns`` and ``loading``
    (:class:`solvers.dmesh.tension_field.TensionFieldProblem`).
    """
    n_full = problem.ref.n_vertices
    nq_full = problem.n_unknowns
    red = np.full(3 * n_full, -1, dtype=np.int64)
    red[problem.free] = np.arange(problem.free.size)
    n_src = int(source.max()) + 1
    n_img = np.bincount(source, minlength=n_src).astype(float)
    sig_x = np.array([-1.0, 1.0, float(zeta_parity[0])])
    sig_y = np.array([1.0, -1.0, float(zeta_parity[1])])
    out = {}
    for cx in (1.0, -1.0):
        for cy in (1.0, -1.0):
            ex, ey = cx * sig_x, cy * sig_y  # effective parity of each component in this sector
            rows, cols, vals = [], [], []
            for i in range(3):
                val = np.where(flip_x, ex[i], 1.0) * np.where(flip_y, ey[i], 1.0) / np.sqrt(n_img[source])
                r = red[3 * np.arange(n_full) + i]
                keep = r >= 0
                # a quarter dof whose own image has the opposite sign is zero (odd on that mirror line)
                onx = np.bincount(source, weights=flip_x.astype(float), minlength=n_src) == 0
                ony = np.bincount(source, weights=flip_y.astype(float), minlength=n_src) == 0
                bad = (onx & (ex[i] < 0)) | (ony & (ey[i] < 0))
                keep &= ~bad[source]
                rows.append(r[keep])
                cols.append(3 * source[keep] + i)
                vals.append(val[keep])
            rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
            if problem.loading == "load" and ex[0] < 0 < ey[0]:  # the grip is a symmetric (u_x odd) mode
                rows = np.append(rows, nq_full - 1)
                cols = np.append(cols, 3 * n_src)
                vals = np.append(vals, 1.0)
            used, cols = np.unique(cols, return_inverse=True)
            R = sp.csr_matrix((vals, (rows, cols)), shape=(nq_full, used.size))
            out[("+" if cx > 0 else "-") + ("+" if cy > 0 else "-")] = R
    return out


def x_mirror_basis(problem: Any, source: np.ndarray, flip_x: np.ndarray, flip_y: np.ndarray,
                   sector: int = 1) -> sp.csr_matrix:
    """Orthonormal basis H (n_q, n_h) of the x-mirror sector ``sector`` of the full unknown space.

    ``sector = +1``: fields mapped to themselves by x → −x (u_x odd, u_y and ζ even in x: the threshold
    mode's class), with no condition in y — the half sheet x ≥ 0; ``sector = −1``: the complement (u_x even,
    u_y and ζ odd).  Columns: one per dof of a vertex with x ≥ 0 that the constraints leave free (u_x on
    x = 0 excluded in sector +1, u_y and ζ there in sector −1), weight ±1/√2 on the vertex and its mirror
    image (1 on x = 0); for load control the grip is the last column of sector +1.  Each full unknown
    lies in one column, so H composed with a constraint prolongation keeps one nonzero per full dof.
    """
    n_full = problem.ref.n_vertices
    nq_full = problem.n_unknowns
    red = np.full(3 * n_full, -1, dtype=np.int64)
    red[problem.free] = np.arange(problem.free.size)
    # the x ≥ 0 representative of each full vertex: same source and y-flip, no x-flip
    key = 2 * source + flip_y.astype(np.int64)
    rep_of_key = np.full(2 * (int(source.max()) + 1), -1, dtype=np.int64)
    own = ~flip_x
    rep_of_key[key[own]] = np.flatnonzero(own)
    rep = rep_of_key[key]
    on_axis = np.bincount(key, weights=flip_x.astype(float), minlength=rep_of_key.size)[key] == 0
    sig = np.array([-1.0, 1.0, 1.0]) * sector  # x-parity of (u_x, u_y, ζ) in this sector
    rows, cols, vals = [], [], []
    for c in range(3):
        r = red[3 * np.arange(n_full) + c]
        keep = r >= 0
        if sig[c] < 0:
            keep &= ~on_axis  # odd on x = 0: zero there
        w = np.where(flip_x, sig[c], 1.0) / np.sqrt(np.where(on_axis, 1.0, 2.0))
        rows.append(r[keep])
        cols.append(3 * rep[keep] + c)
        vals.append(w[keep])
    rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    used, cols = np.unique(cols, return_inverse=True)
    n_h = used.size
    if problem.loading == "load" and sector > 0:
        rows = np.append(rows, nq_full - 1)
        cols = np.append(cols, n_h)
        vals = np.append(vals, 1.0)
        n_h += 1
    return sp.csr_matrix((vals, (rows, cols)), shape=(nq_full, n_h))
