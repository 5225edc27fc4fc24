"""Föppl–von Kármán (FvK) plate energy on a tensor-product Bogner–Fox–Schmit (BFS) space.

Model (Xin & Davidovitch, Part II, Sec. II, Eqs. 1–2; units Y W², W = 1, Y = 1): in-plane displacements
u = (u_x, u_y) and deflection ζ, small-strain FvK kinematics

    ε_xx = ∂ₓu_x + ½(∂ₓζ)²,   ε_yy = ∂_y u_y + ½(∂_yζ)²,   γ_xy = 2ε_xy = ∂_y u_x + ∂ₓu_y + ∂ₓζ ∂_yζ,

plane-stress Hooke membrane stress (thickness-integrated, units of Y)

    N_xx = (ε_xx + ν ε_yy)/(1 − ν²),   N_yy = (ε_yy + ν ε_xx)/(1 − ν²),   N_xy = γ_xy / (2(1 + ν)),

and the enthalpy (load control: rigid grips u_x(±L̃/2, y) = ±a pulled by T per unit width)

    U[u, ζ] = ½ ∫ N : ε  +  ½ B a(ζ, ζ)  −  2 T a,        B = ε T̃   (``Scene.bending_modulus``),

a(ζ, ζ) the Kirchhoff bending form with the Poisson term (``solvers.fem.plate.TensorPlate``).  For
displacement control a = T̃ L̃/2 is fixed and the work term is absent.  Clamps: u_y = 0, ζ = ∂ₓζ = 0 at
x = ±L̃/2; long edges free.

Discretization: all three fields in the C¹ bicubic Hermite (BFS) space on one tensor mesh x_nodes ×
y_nodes: each field f = Σ c_ij φ_i(x) ψ_j(y) with coefficient vector in the Kronecker basis
(Qx_f ⊗ Qy_f) of 1D subspaces (``HermiteSpace1D.subspace``: end conditions and mirror parities).  BFS
for u is H¹-conforming with continuous stresses; the grip is one extra ux basis function g(x)·1 with g
the end-value Hermite functions (+1 at x = L̃/2, −1 at x = −L̃/2).  The integrals use a tensor Gauss
rule with ``n_gauss`` points per interval (4: exact for the quadratic membrane energy; the quartic ζ
terms are integrated approximately, consistently in energy, gradient and Hessian).  Derivatives at the
quadrature points are sparse Kronecker products of 1D evaluation matrices, so energy, gradient and
Hessian are assembled by sparse matrix products (vectorized):

    ∇U = Σ_a J_aᵀ W N_a + (geometric ζ part) + B A c_ζ − f,
    ∇²U = Jᵀ (W ⊗ C) J + [Dζᵀ W N Dζ] + B A,      J = ∂ε/∂q  (3 n_q × n).

Symmetry classes: with ``parities`` every field gets a mirror parity (s_x, s_y) and the integrals run
over the quadrant x, y > 0 (×4), which is exact for fields of definite parity (the energy density is
even); ``parities=None`` is the full space on the full sheet.  The ribbon's state with ζ of parity
(p_x, p_y) has u_x (−1, +1), u_y (+1, −1) (``state_parities``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
import scipy.sparse as sp

from solvers.fem.plate import HermiteSpace1D, TensorPlate

__all__ = ["FIELDS", "Parities", "state_parities", "FvKProblem", "QuadratureState", "ElementAssembler"]

FIELDS = ("ux", "uy", "zeta")
#: Mirror parity (s_x, s_y) of each field, s = +1 even, −1 odd.
Parities = Mapping[str, tuple[int, int]]


def state_parities(px: int, py: int | None) -> dict[str, tuple[int, int | None]]:
    """Parities of the ribbon's fields when ζ has parity (px, py): u_x odd in x, u_y odd in y.
    ``py=None``: no symmetry in y (the half space x ≥ 0 with ζ of parity px in x)."""
    if py is None:
        return {"ux": (-1, None), "uy": (1, None), "zeta": (px, None)}
    return {"ux": (-1, 1), "uy": (1, -1), "zeta": (px, py)}


@dataclass
class QuadratureState:
    """Strain, stress and ∂ζ at the quadrature points (arrays of shape (n_q,))."""

    e: np.ndarray  # (3, n_q): ε_xx, ε_yy, γ_xy
    N: np.ndarray  # (3, n_q): N_xx, N_yy, N_xy
    zx: np.ndarray
    zy: np.ndarray


@dataclass
class FvKProblem:
    """FvK enthalpy of the clamped ribbon on a BFS tensor space (see module docstring).

    Parameters
    ----------
    x_nodes, y_nodes : ndarray
        Mesh lines on [−L̃/2, L̃/2] and [−½, ½], mirror-symmetric with 0 a node when ``parities`` is set.
    nu, T, B : float
        Poisson ratio, load T̃ (units of Y) and bending modulus B/(Y W²).
    loading : {"load", "displacement"}
    parities : mapping field → (s_x, s_y), or None for the full space.
    n_gauss : int
        Gauss points per interval and direction.

    The unknown vector is q = [c_ux, (a), c_uy, c_ζ] with ``slices[f]`` its parts; ``grip_index`` the
    index of a (None without a grip unknown).
    """

    x_nodes: np.ndarray
    y_nodes: np.ndarray
    nu: float
    T: float
    B: float
    loading: str = "load"
    parities: Parities | None = None
    n_gauss: int = 4
    slices: dict[str, slice] = field(init=False)
    grip_index: int | None = field(init=False)

    def __post_init__(self) -> None:
        if self.loading not in ("load", "displacement"):
            raise ValueError(f"loading must be 'load' or 'displacement', got {self.loading!r}")
        self.x_nodes = np.asarray(self.x_nodes, float)
        self.y_nodes = np.asarray(self.y_nodes, float)
        self.L = float(self.x_nodes[-1] - self.x_nodes[0])
        sx, sy = HermiteSpace1D(self.x_nodes, self.n_gauss), HermiteSpace1D(self.y_nodes, self.n_gauss)
        self.space_x, self.space_y = sx, sy
        qx, wx = sx.quadrature()
        qy, wy = sy.quadrature()
        # half domains: where every field has a definite parity in x (in y) the energy density is even
        # in x (in y), and the integrals run over x > 0 (y > 0), doubled
        par_all = self.parities or {}
        self._half_x = bool(par_all) and all(par_all.get(f, (None, None))[0] is not None for f in FIELDS)
        self._half_y = bool(par_all) and all(par_all.get(f, (None, None))[1] is not None for f in FIELDS)
        if self._half_x:
            kx = qx > 0.0
            qx, wx = qx[kx], 2.0 * wx[kx]
        if self._half_y:
            ky = qy > 0.0
            qy, wy = qy[ky], 2.0 * wy[ky]
        self.qx, self.qy = qx, qy
        self.w = np.outer(wx, wy).ravel()
        Ex = {d: sx.evaluate(qx, d) for d in (0, 1)}
        Ey = {d: sy.evaluate(qy, d) for d in (0, 1)}
        self.bases: dict[str, tuple[sp.csr_matrix, sp.csr_matrix]] = {}
        par = self.parities or {}
        for f in FIELDS:
            px, py = par.get(f, (None, None))
            Qx = sx.subspace(clamp_ends=(f == "zeta"), pin_ends=(f != "zeta"), parity=px)
            Qy = sy.subspace(parity=py)
            self.bases[f] = (Qx, Qy)
        # grip function g(x)·1(y): end-value Hermite functions, +1 at x = L/2 and −1 at x = −L/2
        n1x, n1y = sx.n_dofs, sy.n_dofs
        gx = np.zeros(n1x)
        gx[-2], gx[0] = 1.0, -1.0
        one_y = np.zeros(n1y)
        one_y[0::2] = 1.0
        self._grip_raw = (gx, one_y)
        ux_par = par.get("ux", (-1, 1))
        has_grip_mode = ux_par[0] in (-1, None) and ux_par[1] in (1, None)
        self.has_grip = has_grip_mode and self.loading == "load"
        displaced = self.loading == "displacement" and has_grip_mode
        self.grip_offset = 0.5 * self.T * self.L if displaced else 0.0
        grip_d = {(dx, dy): np.kron(Ex[dx] @ gx, Ey[dy] @ one_y) for dx, dy in ((1, 0), (0, 1))}
        self._grip_d = grip_d

        def op(f: str, dx: int, dy: int) -> sp.csr_matrix:
            Qx, Qy = self.bases[f]
            return sp.kron(Ex[dx] @ Qx, Ey[dy] @ Qy, format="csr")

        ux_x, ux_y = op("ux", 1, 0), op("ux", 0, 1)
        if self.has_grip:
            ux_x = sp.hstack([ux_x, sp.csr_matrix(grip_d[1, 0][:, None])], format="csr")
            ux_y = sp.hstack([ux_y, sp.csr_matrix(grip_d[0, 1][:, None])], format="csr")
        n_ux = ux_x.shape[1]
        uy_x, uy_y = op("uy", 1, 0), op("uy", 0, 1)
        z_x, z_y = op("zeta", 1, 0), op("zeta", 0, 1)
        n_uy, n_z = uy_x.shape[1], z_x.shape[1]
        self.slices = {"ux": slice(0, n_ux), "uy": slice(n_ux, n_ux + n_uy),
                       "zeta": slice(n_ux + n_uy, n_ux + n_uy + n_z)}
        self.grip_index = n_ux - 1 if self.has_grip else None
        self.n = n_ux + n_uy + n_z
        nq = self.w.size
        Z = lambda m: sp.csr_matrix((nq, m))  # noqa: E731
        # linear parts of the strain, ε_lin = E_a q  (a = xx, yy, xy)
        self.E_lin = (
            sp.hstack([ux_x, Z(n_uy), Z(n_z)], format="csr"),
            sp.hstack([Z(n_ux), uy_y, Z(n_z)], format="csr"),
            sp.hstack([ux_y, uy_x, Z(n_z)], format="csr"),
        )
        self.Dz = (z_x, z_y)
        self.offset = (self.grip_offset * grip_d[1, 0], np.zeros(nq), self.grip_offset * grip_d[0, 1])
        plate = TensorPlate(self.x_nodes, self.y_nodes)
        Qx, Qy = self.bases["zeta"]
        self.A = plate.bending_matrix(self.nu, Qx, Qy, "full")
        self.f = np.zeros(self.n)
        if self.has_grip:
            self.f[self.grip_index] = 2.0 * self.T  # Work = 2 T W a (Eq. 2, W = 1)
        k = 1.0 / (1.0 - self.nu**2)
        self._C = (k, k * self.nu, 0.5 * k * (1.0 - self.nu))
        nz0 = self.slices["zeta"].start
        self._BA = sp.block_diag([sp.csr_matrix((nz0, nz0)), self.B * self.A], format="csr")
        self._assembler: ElementAssembler | None = None

    # ------------------------------------------------------------------------------------ fields
    def split(self, q: np.ndarray) -> dict[str, np.ndarray]:
        return {f: q[s] for f, s in self.slices.items()}

    def at_quadrature(self, q: np.ndarray) -> QuadratureState:
        cz = q[self.slices["zeta"]]
        zx, zy = self.Dz[0] @ cz, self.Dz[1] @ cz
        e = np.stack([
            self.E_lin[0] @ q + self.offset[0] + 0.5 * zx * zx,
            self.E_lin[1] @ q + self.offset[1] + 0.5 * zy * zy,
            self.E_lin[2] @ q + self.offset[2] + zx * zy,
        ])
        c11, c12, c33 = self._C
        N = np.stack([c11 * e[0] + c12 * e[1], c12 * e[0] + c11 * e[1], c33 * e[2]])
        return QuadratureState(e, N, zx, zy)

    # ---------------------------------------------------------------------- energy and derivatives
    def membrane_energy(self, q: np.ndarray) -> float:
        s = self.at_quadrature(q)
        return 0.5 * float(self.w @ np.einsum("aq,aq->q", s.N, s.e))

    def bending_energy(self, q: np.ndarray) -> float:
        cz = q[self.slices["zeta"]]
        return 0.5 * self.B * float(cz @ (self.A @ cz))

    def work(self, q: np.ndarray) -> float:
        return float(self.f @ q)

    def enthalpy(self, q: np.ndarray) -> float:
        """U = E_membrane + E_bending − Work (units Y W²)."""
        return self.membrane_energy(q) + self.bending_energy(q) - self.work(q)

    def gradient(self, q: np.ndarray) -> np.ndarray:
        s = self.at_quadrature(q)
        wN = self.w * s.N
        g = self.E_lin[0].T @ wN[0] + self.E_lin[1].T @ wN[1] + self.E_lin[2].T @ wN[2]
        sz = self.slices["zeta"]
        g[sz] += self.Dz[0].T @ (wN[0] * s.zx + wN[2] * s.zy) + self.Dz[1].T @ (wN[1] * s.zy + wN[2] * s.zx)
        g[sz] += self.B * (self.A @ q[sz])
        return g - self.f

    def strain_jacobian(self, s: QuadratureState) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """J_a = ∂ε_a/∂q at the state (a = xx, yy, xy), each (n_q, n)."""
        nq = self.w.size
        nz0 = self.slices["zeta"].start

        def pad(M: sp.spmatrix) -> sp.csr_matrix:
            return sp.hstack([sp.csr_matrix((nq, nz0)), M], format="csr")

        zx, zy = sp.diags(s.zx), sp.diags(s.zy)
        Dx, Dy = self.Dz
        return (
            self.E_lin[0] + pad(zx @ Dx),
            self.E_lin[1] + pad(zy @ Dy),
            self.E_lin[2] + pad(zy @ Dx + zx @ Dy),
        )

    def hessian_reference(self, q: np.ndarray) -> sp.csr_matrix:
        """∇²U (n, n) by global sparse products Jᵀ (W ⊗ C) J (slow; the test reference of ``hessian``)."""
        s = self.at_quadrature(q)
        J0, J1, J2 = self.strain_jacobian(s)
        c11, c12, c33 = self._C
        W = sp.diags(self.w)
        H = (J0.T @ W) @ (c11 * J0 + c12 * J1) + (J1.T @ W) @ (c11 * J1 + c12 * J0) + c33 * ((J2.T @ W) @ J2)
        Dx, Dy = self.Dz
        wN = self.w * s.N
        Gz = (Dx.T @ sp.diags(wN[0]) @ Dx + Dy.T @ sp.diags(wN[1]) @ Dy
              + Dx.T @ sp.diags(wN[2]) @ Dy + Dy.T @ sp.diags(wN[2]) @ Dx) + self.B * self.A
        nz0 = self.slices["zeta"].start
        H = H + sp.block_diag([sp.csr_matrix((nz0, nz0)), Gz], format="csr")
        H = sp.csr_matrix(0.5 * (H + H.T))
        H.sort_indices()
        return H

    def hessian(self, q: np.ndarray) -> sp.csr_matrix:
        """∇²U (n, n), symmetric: element-by-element tensor contractions (``ElementAssembler``)."""
        return self.hessian_at(self.at_quadrature(q))

    def hessian_at(self, state: QuadratureState) -> sp.csr_matrix:
        """∇²U in this space's unknowns at a state given by its quadrature values (∂ζ, N).

        The state need not lie in this space: at a mirror-symmetric state the Hessian restricted to
        another parity sector on the same quadrature points is ``sector.hessian_at(cls.at_quadrature(q))``
        (the integrand of the second variation is even for every sector; ``wrinkled.certify_full_space``).
        """
        if self._assembler is None:
            self._assembler = ElementAssembler.cached(self)
        if state.zx.shape != self.w.shape:
            raise ValueError(f"state has {state.zx.size} quadrature points, this space {self.w.size}")
        return self._assembler.hessian(self, state) + self._BA

    def reference_diagonal(self) -> np.ndarray:
        """Diagonal of a positive reference Hessian, for the Jacobi scaling of the unknowns.

        In-plane: the linear elastic stiffness; ζ: B·A_ii + T̃·(Dζᵀ W Dζ)_ii, the bending and the
        tension-scale geometric stiffness (the two terms that set the ζ curvature for any ε).
        """
        c11, _, c33 = self._C
        d = np.zeros(self.n)
        for a, c in ((0, c11), (1, c11), (2, c33)):
            Ea = self.E_lin[a]
            d += c * np.asarray(Ea.multiply(Ea).T @ self.w).ravel()
        sz = self.slices["zeta"]
        Dx, Dy = self.Dz
        dz = np.asarray((Dx.multiply(Dx) + Dy.multiply(Dy)).T @ self.w).ravel()
        d[sz] = self.B * self.A.diagonal() + self.T * dz
        return d

    # ------------------------------------------------------------------------------ raw coefficients
    def raw(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Coefficients of each field in the full 1D⊗1D Hermite dof space (the full sheet)."""
        out: dict[str, np.ndarray] = {}
        for f in FIELDS:
            Qx, Qy = self.bases[f]
            c = q[self.slices[f]]
            if f == "ux" and self.has_grip:
                a, c = c[-1], c[:-1]
            elif f == "ux":
                a = self.grip_offset
            else:
                a = 0.0
            C = Qx @ (c.reshape(Qx.shape[1], Qy.shape[1]) @ Qy.T)
            C = C.toarray() if sp.issparse(C) else np.asarray(C)
            if f == "ux" and a != 0.0:
                C = C + a * np.outer(*self._grip_raw)
            out[f] = np.asarray(C)
        return out

    def from_raw(self, raw: Mapping[str, np.ndarray]) -> np.ndarray:
        """Unknown vector of this space holding the given raw fields (exact when they lie in it)."""
        q = np.zeros(self.n)
        for f in FIELDS:
            Qx, Qy = self.bases[f]
            C = np.asarray(raw[f], float)
            s = self.slices[f]
            if f == "ux":
                gx, oy = self._grip_raw
                a = float(C[-2, 0])  # value at (x = L/2, first y node)
                C = C - a * np.outer(gx, oy)
                if self.has_grip:
                    q[self.grip_index] = a
            # least squares in the ±-paired parity bases (orthogonal columns)
            Px = (Qx.T @ Qx).diagonal()
            Py = (Qy.T @ Qy).diagonal()
            c = (Qx.T @ C @ Qy) / np.outer(Px, Py)
            q[s.start: s.start + c.size] = np.asarray(c).ravel()
        return q


# ---------------------------------------------------------------------------------- fast assembly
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
