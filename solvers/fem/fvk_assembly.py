"""Fast assembly of the FvK Hessian on the tensor BFS space (:class:`ElementAssembler`).

The Hessian ∇²U of :class:`solvers.fem.fvk.FvKProblem` (Eq. of its module docstring, without B·A) is
assembled element by element with the tensor structure of the bicubic Hermite basis and scattered
straight into the problem's unknowns; the structures are cached per process (``CACHE_BYTES``).
``FIELDS`` names the three fields and ``CHANNELS`` the derivative channels of the Hessian.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

if TYPE_CHECKING:
    from solvers.fem.fvk import FvKProblem, QuadratureState

__all__ = ["FIELDS", "CHANNELS", "ElementAssembler"]

FIELDS = ("ux", "uy", "zeta")
#: Derivative channels (field, ∂ₓ order, ∂_y order) of the Hessian: ∂ₓu_x, ∂_y u_x, ∂ₓu_y, ∂_y u_y, ∂ₓζ, ∂_yζ.
CHANNELS = (("ux", 1, 0), ("ux", 0, 1), ("uy", 1, 0), ("uy", 0, 1), ("zeta", 1, 0), ("zeta", 0, 1))


def _local_hermite(nodes: np.ndarray, intervals: np.ndarray, r: np.ndarray, d: int) -> np.ndarray:
    """d-th derivative of the 4 cubic Hermite functions of each interval at reference points r ∈ [0, 1]:
    shape (n_intervals, n_points, 4), local dofs (value, slope) of the left then the right node."""
    h = (nodes[intervals + 1] - nodes[intervals])[:, None]
    r = r[None, :]
    if d == 0:
        v = [1 - 3 * r**2 + 2 * r**3, h * (r - 2 * r**2 + r**3), 3 * r**2 - 2 * r**3, h * (-(r**2) + r**3)]
    else:
        v = [(-6 * r + 6 * r**2) / h, 1 - 4 * r + 3 * r**2, (6 * r - 6 * r**2) / h, -2 * r + 3 * r**2]
    return np.stack([np.broadcast_to(a, (h.shape[0], r.shape[1])) for a in v], axis=-1)


class ElementAssembler:
    """Assemble ∇²U (without B·A) element by element, with the tensor structure of BFS.

    On element (i, j) a channel's basis value at Gauss point (r, s) is e_x[i, r, a] e_y[j, s, b], so
    each block Σ_q c(q) ∂φ_I ∂φ_J is the two-stage contraction Σ_s (Σ_r c e_x e_x′) e_y e_y′ (≈ 1300
    flops per element and channel pair, against a global sparse triple product).  The local 48 × 48
    matrices are scattered straight into the problem's unknowns: every raw (full-sheet) dof touched by
    an integrated element maps to at most one unknown (a parity pair, a free dof or the grip), with
    coefficient ±1, by construction of the bases (checked).  The CSR pattern is fixed and precomputed.
    """

    #: Structures kept per process, keyed by ``structure_key`` (least recently used first): the solves of
    #: a sweep over ε or T̃ on one mesh, and the mirror sectors of every full-space certificate
    #: (``wrinkled.mirror_sectors``: 8 quadrant structures for the two y-classes, 2 more for the half
    #: space), reuse them.  Bounded by the bytes of their index arrays (a ci 0 quadrant entry ≈ 66 MB).
    #: NOTE: measured (issue 22): one wrinkled solve builds 8 structures and looks each up once (ci −1,
    #: ε = 2e-7: 8 × 16 MB), so the cache pays only across solves on one mesh; 0.6 GB keeps one ci 0 L̃ = 8
    #: set (8 × 66 MB: the ε and T̃ sweeps' reuse), where 1.5 GB let a run's resident size grow to the
    #: bound plus as much again (1.54 GB resident at 0.70 GB of index arrays, `run -k "fem and wrinkle"`).
    CACHE_BYTES = 0.6e9
    #: Structures one wrinkled solve looks up, each once (two y-classes × four mirror sectors; measured).
    SET_SIZE = 8
    _cache: dict[tuple, "ElementAssembler"] = {}

    @staticmethod
    def structure_key(p: FvKProblem) -> tuple:
        """What the index structure depends on: mesh, parities, grip, Gauss rule (not ν, T̃, B)."""
        par = tuple(sorted((p.parities or {}).items()))
        return (p.x_nodes.tobytes(), p.y_nodes.tobytes(), par, p.has_grip, p.n_gauss)

    @classmethod
    def cached(cls, p: FvKProblem) -> "ElementAssembler":
        """The assembler of p's structure, built once per process.  The cache holds one mesh's structures,
        the latest mesh's (a new mesh drops the others), and only while that mesh's set of ``SET_SIZE``
        fits in ``CACHE_BYTES``, else only the newest; the least recently used go first beyond the bound.

        NOTE: a solve looks each of its ``SET_SIZE`` structures up once, in the same order every solve, so
        an LRU cache with fewer places hits nothing and only holds memory (issue 22, measured on ci 0,
        L̃ = 16: peak resident 2.22 GB with a 0.6 GB cache against 1.80 GB without, same time)."""
        key = cls.structure_key(p)
        asm = cls._cache.pop(key, None)
        if asm is None:
            asm = cls(p)
        mesh = key[:2]
        keep_set = asm.nbytes * cls.SET_SIZE <= cls.CACHE_BYTES
        for k in [k for k in cls._cache if k[:2] != mesh or not keep_set]:
            del cls._cache[k]
        cls._cache[key] = asm
        while len(cls._cache) > 1 and sum(a.nbytes for a in cls._cache.values()) > cls.CACHE_BYTES:
            cls._cache.pop(next(iter(cls._cache)))
        return asm

    @classmethod
    def clear_cache(cls) -> None:
        """Forget every cached structure (``solvers.fem.release_caches``)."""
        cls._cache.clear()

    @property
    def nbytes(self) -> int:
        """Bytes of the index arrays."""
        return int(sum(a.nbytes for a in (self.gather, self.sign_sorted, self.starts, *self.pattern,
                                          self.col, self.coef)))

    def __init__(self, problem: FvKProblem) -> None:
        p = problem
        sx, sy = p.space_x, p.space_y
        nx, ny = sx.nodes.size - 1, sy.nodes.size - 1
        ix = np.arange(nx // 2 if p._half_x else 0, nx)
        jy = np.arange(ny // 2 if p._half_y else 0, ny)
        from numpy.polynomial.legendre import leggauss

        g, _ = leggauss(p.n_gauss)
        r = 0.5 * (g + 1.0)
        self.ng = p.n_gauss
        self.ex = {d: _local_hermite(sx.nodes, ix, r, d) for d in (0, 1)}
        self.ey = {d: _local_hermite(sy.nodes, jy, r, d) for d in (0, 1)}
        self.nix, self.njy = ix.size, jy.size
        if self.nix * self.ng * self.njy * self.ng != p.w.size:
            raise ValueError("quadrature points and elements disagree")
        n1y = sy.n_dofs
        # raw dofs of each element: (2i + a) n1y + (2j + b), a, b = 0..3 -> (n_el, 16), index a*4 + b
        A, B = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
        raw_e = ((2 * ix[:, None, None, None] + A[None, None]) * n1y
                 + (2 * jy[None, :, None, None] + B[None, None])).reshape(-1, 16)
        cols, coefs = [], []
        for f in FIELDS:
            Qx, Qy = p.bases[f]
            P = sp.csr_matrix(sp.kron(Qx, Qy, format="csr"))
            if np.any(np.diff(P.indptr) > 1):
                raise ValueError(f"basis of {f} maps a raw dof to several unknowns")
            col = np.full(P.shape[0], -1)
            coef = np.zeros(P.shape[0])
            rows = np.repeat(np.arange(P.shape[0]), np.diff(P.indptr))
            col[rows] = P.indices + p.slices[f].start
            coef[rows] = P.data
            if f == "ux" and p.has_grip:
                gx, oy = p._grip_raw
                G = np.outer(gx, oy).ravel()
                nzg = np.flatnonzero(G)
                if np.any(col[nzg] >= 0):
                    raise ValueError("grip dofs are not pinned")
                col[nzg] = p.grip_index
                coef[nzg] = G[nzg]
            cols.append(col[raw_e])
            coefs.append(coef[raw_e])
        self.col = np.concatenate(cols, axis=1)  # (n_el, 48)
        self.coef = np.concatenate(coefs, axis=1)
        keep = (self.col[:, :, None] >= 0) & (self.col[:, None, :] >= 0)
        keep &= (self.coef[:, :, None] != 0) & (self.coef[:, None, :] != 0)
        self.keep = keep
        rr = np.broadcast_to(self.col[:, :, None], keep.shape)[keep]
        cc = np.broadcast_to(self.col[:, None, :], keep.shape)[keep]
        self.sign = (self.coef[:, :, None] * self.coef[:, None, :])[keep]
        key = rr.astype(np.int64) * p.n + cc
        order = np.argsort(key, kind="stable")
        ks = key[order]
        starts = np.concatenate([[0], np.flatnonzero(np.diff(ks)) + 1])
        uk = ks[starts]
        self.order, self.starts = order, starts
        urow, ucol = uk // p.n, uk % p.n
        indptr = np.concatenate([[0], np.cumsum(np.bincount(urow, minlength=p.n))])
        self.pattern = (ucol.astype(np.int32), indptr.astype(np.int64))
        # flat positions of the kept entries in the block layout (3, 3, n_el, 16, 16) of ``hessian``
        e, i_row, j_col = np.nonzero(keep)
        n_el = keep.shape[0]
        flat = (((i_row // 16) * 3 + j_col // 16) * n_el + e) * 256 + (i_row % 16) * 16 + (j_col % 16)
        self.gather = flat[order]
        self.sign_sorted = self.sign[order]
        self.n = p.n
        del self.keep, self.sign, self.order  # only the gather/reduce structure is needed from here on

    def hessian(self, p: FvKProblem, s: QuadratureState) -> sp.csr_matrix:
        """∇²U − B·A of problem p (whose structure this is) at the quadrature state s."""
        if p.n != self.n:
            raise ValueError(f"assembler built for {self.n} unknowns, problem has {p.n}")
        c11, c12, c33 = p._C
        w = p.w
        one = np.ones_like(w)
        zero = np.zeros_like(w)
        # coefficient of each channel in ε_xx, ε_yy, γ_xy
        cx = [one, zero, zero, zero, s.zx, zero]
        cy = [zero, zero, zero, one, zero, s.zy]
        cg = [zero, one, one, zero, s.zy, s.zx]
        K = np.empty((6, 6, w.size))
        for k in range(6):
            for m in range(k, 6):
                v = (c11 * (cx[k] * cx[m] + cy[k] * cy[m]) + c12 * (cx[k] * cy[m] + cy[k] * cx[m])
                     + c33 * cg[k] * cg[m])
                K[k, m] = K[m, k] = v
        K[4, 4] += s.N[0]
        K[5, 5] += s.N[1]
        K[4, 5] += s.N[2]
        K[5, 4] += s.N[2]
        K *= w[None, None, :]
        K = K.reshape(6, 6, self.nix, self.ng, self.njy, self.ng)
        n_el = self.nix * self.njy
        H = np.zeros((3, 3, self.nix, self.njy, 4, 4, 4, 4))
        fidx = {"ux": 0, "uy": 1, "zeta": 2}
        for k, (fk, dxk, dyk) in enumerate(CHANNELS):
            for m, (fm, dxm, dym) in enumerate(CHANNELS):
                if m < k:
                    continue
                c = K[k, m]  # (i, r, j, s)
                # stage 1: T[i, j, s, a, a'] = Σ_r c[i, r, j, s] ex_k[i, r, a] ex_m[i, r, a']
                T = np.einsum("irjs,ira,irb->ijsab", c, self.ex[dxk], self.ex[dxm], optimize=True)
                # stage 2: H[i, j, a, b, a', b'] = Σ_s T[i, j, s, a, a'] ey_k[j, s, b] ey_m[j, s, b']
                blk = np.einsum("ijsac,jsb,jsd->ijabcd", T, self.ey[dyk], self.ey[dym], optimize=True)
                H[fidx[fk], fidx[fm]] += blk
                if m != k:
                    H[fidx[fm], fidx[fk]] += blk.transpose(0, 1, 4, 5, 2, 3)
        del n_el
        data = np.add.reduceat(H.ravel().take(self.gather) * self.sign_sorted, self.starts)
        indices, indptr = self.pattern
        M = sp.csr_matrix((data, indices, indptr), shape=(p.n, p.n))
        return M
