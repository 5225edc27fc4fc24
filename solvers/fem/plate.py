"""Kirchhoff plate forms for the linear stability of the planar ribbon (Part I's threshold).

Model (Xin & Davidovitch Part II, Sec. II, Eqs. 1–3 and Eq. 4; Part I's linear stability analysis):
about the planar state with thickness-integrated stress σ_ij, a deflection ζ costs (units Y W², W = 1)

    ΔU[ζ] = ½ T [ ε a(ζ, ζ) + g(ζ, ζ) ],      ε = B/(T W²),   s_ij = σ_ij / T,

    a(ζ, v) = ∫ Δζ Δv − (1 − ν) [ζ_xx v_yy + ζ_yy v_xx − 2 ζ_xy v_xy]                      (full form)
            = ∫ ζ_xx v_xx + ζ_yy v_yy + ν (ζ_xx v_yy + ζ_yy v_xx) + 2 (1 − ν) ζ_xy v_xy,
    g(ζ, v) = ∫ s_ij ∂_i ζ ∂_j v.

The Gaussian-curvature (Poisson) term integrates to a boundary term, which does not vanish on the free
long edges; ``form="laplacian"`` drops it (a(ζ,v) = ∫ Δζ Δv, the paper's Eq. 2 energy density) so that
the two can be compared.  The planar state is unstable when ε a + g < 0 for some ζ, i.e. for ε < ε_c =
max μ of the pencil −G v = μ A v (``solvers.fem.eigen``).

Discretization: the Bogner–Fox–Schmit (BFS) element (bicubic Hermite, 4 dofs per node: ζ, ζ_x, ζ_y,
ζ_xy) on a tensor-product, graded rectangle mesh.  BFS is H²-conforming on rectangles, so both the
bending form and the tension term g use the exact, continuous gradient of the discrete ζ (a
nonconforming element such as Morley has a discontinuous gradient, and in this problem the strong
longitudinal tension s_xx ≈ 1 multiplies |∂_x ζ|²).  The space is the tensor product V_x ⊗ V_y of 1D
C¹ cubic Hermite spaces, so the bending matrix with its constant coefficients is an exact sum of
Kronecker products of 1D matrices, and the geometric stiffness G is assembled from Kronecker-product
evaluation matrices at a tensor Gauss grid (``TensorPlate``).  This equals scikit-fem's
``ElementQuadBFS`` on the same mesh (tested) at a small fraction of its assembly cost.

The scikit-fem forms ``bending_form`` / ``geometric_form`` serve any scikit-fem H² element (Morley,
Argyris, BFS) and are used to compare elements in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp
from numpy.polynomial.legendre import leggauss

__all__ = [
    "PrestressField",
    "HermiteSpace1D",
    "TensorPlate",
    "bending_form",
    "geometric_form",
    "graded_nodes",
    "FORMS",
]

#: Bending forms: "full" (with the Poisson/Gaussian-curvature term), "laplacian" (∫ (Δζ)² only).
FORMS = ("full", "laplacian")

#: A prestress s_ij(x, y) (units of the load T): callable (x, y) → array (3, n) of s_xx, s_yy, s_xy.
PrestressField = Callable[[np.ndarray, np.ndarray], np.ndarray]


def graded_nodes(a: float, b: float, n: int, *, grading: float = 1.0, ends: str = "both") -> np.ndarray:
    """``n + 1`` nodes on [a, b], power-graded towards one or both ends.

    Parameters
    ----------
    a, b : float
        Interval ends.
    n : int
        Number of intervals (≥ 1; even when ``ends="both"`` so that the mid-point is a node).
    grading : float
        Exponent q ≥ 1 of the map t ↦ t^q applied to a uniform parameter measured from the refined end:
        the first interval is ≈ (1/n)^q of the half-length; q = 1 is uniform.
    ends : {"both", "a", "b"}
        Which ends are refined.

    Returns
    -------
    ndarray, shape (n + 1,)
        Increasing nodes, exactly mirror-symmetric about (a + b)/2 when ``ends="both"``.
    """
    if grading < 1.0:
        raise ValueError(f"grading must be ≥ 1, got {grading!r}")
    if ends == "both":
        if n % 2:
            raise ValueError(f"n must be even for ends='both', got {n}")
        half = (b - a) / 2.0
        t = np.linspace(0.0, 1.0, n // 2 + 1) ** grading  # distance from the end, in half-lengths
        left = a + half * t
        nodes = np.concatenate([left, (a + b - left[::-1])[1:]])
        nodes[n // 2] = 0.5 * (a + b)
        return nodes
    t = np.linspace(0.0, 1.0, n + 1) ** grading
    if ends == "a":
        return a + (b - a) * t
    if ends == "b":
        return (b - (b - a) * t)[::-1]
    raise ValueError(f"ends must be 'both', 'a' or 'b', got {ends!r}")


@dataclass(frozen=True)
class HermiteSpace1D:
    """C¹ cubic Hermite space on a 1D mesh: dofs (ζ(t_i), ζ'(t_i)) at each node, index 2i and 2i+1.

    Parameters
    ----------
    nodes : ndarray, shape (n + 1,)
        Increasing mesh nodes.
    n_gauss : int
        Gauss points per interval of the composite quadrature (4 integrates the bicubic mass exactly).
    """

    nodes: np.ndarray
    n_gauss: int = 4

    @property
    def n_dofs(self) -> int:
        return 2 * len(self.nodes)

    def quadrature(self) -> tuple[np.ndarray, np.ndarray]:
        """Composite Gauss–Legendre points and weights, shape (n·n_gauss,) each, ordered by interval."""
        r, w = leggauss(self.n_gauss)
        h = np.diff(self.nodes)
        pts = self.nodes[:-1, None] + h[:, None] * (0.5 * (r[None, :] + 1.0))
        wts = 0.5 * h[:, None] * w[None, :]
        return pts.ravel(), wts.ravel()

    def evaluate(self, t: np.ndarray, derivative: int = 0) -> sp.csr_matrix:
        """Matrix (len(t), n_dofs) mapping dof vectors to the ``derivative``-th derivative at ``t``.

        Points outside [nodes[0], nodes[-1]] (up to round-off) are clamped onto it.
        """
        t = np.asarray(t, dtype=float).ravel()
        x = self.nodes
        e = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
        h = x[e + 1] - x[e]
        r = np.clip((t - x[e]) / h, 0.0, 1.0)
        if derivative == 0:
            vals = [
                1 - 3 * r**2 + 2 * r**3, h * (r - 2 * r**2 + r**3), 3 * r**2 - 2 * r**3, h * (-(r**2) + r**3)
            ]
        elif derivative == 1:
            vals = [(-6 * r + 6 * r**2) / h, 1 - 4 * r + 3 * r**2, (6 * r - 6 * r**2) / h, -2 * r + 3 * r**2]
        elif derivative == 2:
            vals = [(-6 + 12 * r) / h**2, (-4 + 6 * r) / h, (6 - 12 * r) / h**2, (-2 + 6 * r) / h]
        else:
            raise ValueError(f"derivative must be 0, 1 or 2, got {derivative!r}")
        rows = np.repeat(np.arange(len(t)), 4)
        cols = (2 * e[:, None] + np.arange(4)[None, :]).ravel()
        data = np.stack(vals, axis=1).ravel()
        return sp.csr_matrix((data, (rows, cols)), shape=(len(t), self.n_dofs))

    def matrices(self) -> dict[tuple[int, int], sp.csr_matrix]:
        """1D matrices M[(a, b)]_{ik} = ∫ φ_i^{(a)} φ_k^{(b)} dt for a, b ∈ {0, 1, 2}."""
        q, w = self.quadrature()
        B = {d: self.evaluate(q, d) for d in (0, 1, 2)}
        W = sp.diags(w)
        return {(a, b): (B[a].T @ W @ B[b]).tocsr() for a in (0, 1, 2) for b in (0, 1, 2)}

    def subspace(
        self, *, clamp_ends: bool = False, pin_ends: bool = False, parity: int | None = None
    ) -> sp.csr_matrix:
        """Basis Q (n_dofs, m) of a subspace: clamped (ζ = ζ' = 0) or pinned (ζ = 0) ends, mirror parity.

        Parameters
        ----------
        clamp_ends : bool
            Remove the value and slope dofs of both end nodes.
        pin_ends : bool
            Remove the value dofs of both end nodes (simply supported edge of a tensor-product plate).
        parity : {None, +1, -1}
            +1: ζ(−t) = ζ(t); −1: ζ(−t) = −ζ(t) about the interval mid-point.  Requires mirror-symmetric
            nodes.  Columns are (e_i ± R e_i), R the reflection (value ↦ value, slope ↦ −slope).
        """
        n_nodes = len(self.nodes)
        cols: list[dict[int, float]] = []
        if parity is None:
            for i in range(n_nodes):
                for k in (0, 1):
                    cols.append({2 * i + k: 1.0})
        else:
            if parity not in (1, -1):
                raise ValueError(f"parity must be +1, -1 or None, got {parity!r}")
            mid = 0.5 * (self.nodes[0] + self.nodes[-1])
            if not np.allclose(self.nodes + self.nodes[::-1], 2 * mid, atol=1e-12 * np.ptp(self.nodes)):
                raise ValueError("parity subspaces need mirror-symmetric nodes")
            for i in range((n_nodes + 1) // 2):
                j = n_nodes - 1 - i
                for k in (0, 1):
                    sign = parity * (1.0 if k == 0 else -1.0)  # R e_{2i+k} = (±1)^k e_{2j+k}
                    if i == j:
                        if sign > 0:
                            cols.append({2 * i + k: 1.0})
                    else:
                        cols.append({2 * i + k: 1.0, 2 * j + k: sign})
        if clamp_ends:
            ends = {0, 1, 2 * n_nodes - 2, 2 * n_nodes - 1}
            cols = [c for c in cols if not (set(c) & ends)]
        elif pin_ends:
            ends = {0, 2 * n_nodes - 2}
            cols = [c for c in cols if not (set(c) & ends)]
        rows, cc, data = [], [], []
        for m, c in enumerate(cols):
            for r_, v in c.items():
                rows.append(r_)
                cc.append(m)
                data.append(v)
        return sp.csr_matrix((data, (rows, cc)), shape=(self.n_dofs, len(cols)))


@dataclass(frozen=True)
class TensorPlate:
    """BFS plate discretization on the tensor mesh ``x_nodes × y_nodes``.

    The coefficient vector of a subspace (Qx ⊗ Qy) has index ``ix * my + iy`` (Kronecker order).

    Parameters
    ----------
    x_nodes, y_nodes : ndarray
        Mesh lines (increasing).
    n_gauss : int
        Gauss points per interval and direction for the geometric stiffness G.
    """

    x_nodes: np.ndarray
    y_nodes: np.ndarray
    n_gauss: int = 5

    @property
    def space_x(self) -> HermiteSpace1D:
        return HermiteSpace1D(np.asarray(self.x_nodes, float), self.n_gauss)

    @property
    def space_y(self) -> HermiteSpace1D:
        return HermiteSpace1D(np.asarray(self.y_nodes, float), self.n_gauss)

    @property
    def n_elements(self) -> int:
        return (len(self.x_nodes) - 1) * (len(self.y_nodes) - 1)

    def quadrature_points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tensor Gauss grid: x, y, weights, each shape (nqx·nqy,), point index px·nqy + py."""
        qx, wx = self.space_x.quadrature()
        qy, wy = self.space_y.quadrature()
        X, Y = np.meshgrid(qx, qy, indexing="ij")
        return X.ravel(), Y.ravel(), np.outer(wx, wy).ravel()

    def bending_matrix(
        self, nu: float, Qx: sp.spmatrix, Qy: sp.spmatrix, form: str = "full"
    ) -> sp.csr_matrix:
        """A_{kl} = a(φ_k, φ_l) on the subspace Qx ⊗ Qy (dimensionless, W = 1).

        a = X22⊗Y00 + X00⊗Y22 + ν (X20⊗Y02 + X02⊗Y20) + 2(1 − ν) X11⊗Y11 for ``form="full"``;
        ν → 1 gives ∫ (Δζ)² (``form="laplacian"``).
        """
        if form not in FORMS:
            raise ValueError(f"form must be one of {FORMS}, got {form!r}")
        nu_eff = 1.0 if form == "laplacian" else float(nu)
        Mx = {k: Qx.T @ m @ Qx for k, m in self.space_x.matrices().items()}
        My = {k: Qy.T @ m @ Qy for k, m in self.space_y.matrices().items()}
        # Kronecker term X_ab ⊗ Y_cd: the test function carries the first index of each pair.
        A = (
            sp.kron(Mx[2, 2], My[0, 0])
            + sp.kron(Mx[0, 0], My[2, 2])
            + nu_eff * (sp.kron(Mx[0, 2], My[2, 0]) + sp.kron(Mx[2, 0], My[0, 2]))
            + 2.0 * (1.0 - nu_eff) * sp.kron(Mx[1, 1], My[1, 1])
        )
        return sp.csr_matrix(0.5 * (A + A.T))

    def gradient_operators(self, Qx: sp.spmatrix, Qy: sp.spmatrix) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """(Dx, Dy): ∂_x ζ and ∂_y ζ at ``quadrature_points()``, shape (n_q, dim) each."""
        qx, _ = self.space_x.quadrature()
        qy, _ = self.space_y.quadrature()
        Bx0, Bx1 = (self.space_x.evaluate(qx, d) @ Qx for d in (0, 1))
        By0, By1 = (self.space_y.evaluate(qy, d) @ Qy for d in (0, 1))
        return sp.kron(Bx1, By0, format="csr"), sp.kron(Bx0, By1, format="csr")

    def geometric_matrix(
        self, s: np.ndarray | PrestressField, Qx: sp.spmatrix, Qy: sp.spmatrix
    ) -> sp.csr_matrix:
        """G_{kl} = g(φ_k, φ_l) = ∫ s_ij ∂_i φ_k ∂_j φ_l.

        Parameters
        ----------
        s : ndarray (3, n_q) or PrestressField
            s_xx, s_yy, s_xy (units of T) at ``quadrature_points()``, or a callable evaluated there.
        """
        X, Y, w = self.quadrature_points()
        S = np.asarray(s(X, Y) if callable(s) else s, dtype=float)
        if S.shape != (3, X.size):
            raise ValueError(f"prestress must have shape (3, {X.size}), got {S.shape}")
        Dx, Dy = self.gradient_operators(Qx, Qy)
        G = (
            Dx.T @ sp.diags(w * S[0]) @ Dx
            + Dy.T @ sp.diags(w * S[1]) @ Dy
            + Dx.T @ sp.diags(w * S[2]) @ Dy
            + Dy.T @ sp.diags(w * S[2]) @ Dx
        )
        return sp.csr_matrix(0.5 * (G + G.T))

    def evaluate(
        self,
        coef: np.ndarray,
        Qx: sp.spmatrix,
        Qy: sp.spmatrix,
        x: np.ndarray,
        y: np.ndarray,
        dx: int = 0,
        dy: int = 0,
    ) -> np.ndarray:
        """∂_x^dx ∂_y^dy ζ at scattered points (x, y) for the coefficient vector ``coef`` of Qx ⊗ Qy."""
        x = np.asarray(x, float).ravel()
        y = np.asarray(y, float).ravel()
        C = np.asarray(coef).reshape(Qx.shape[1], Qy.shape[1])
        Bx = self.space_x.evaluate(x, dx) @ Qx
        By = self.space_y.evaluate(y, dy) @ Qy
        return np.asarray((By.multiply(Bx @ C)).sum(axis=1)).ravel()

    def evaluate_grid(
        self, coef: np.ndarray, Qx: sp.spmatrix, Qy: sp.spmatrix, x: np.ndarray, y: np.ndarray
    ) -> np.ndarray:
        """ζ on the tensor grid x × y, shape (len(x), len(y))."""
        C = np.asarray(coef).reshape(Qx.shape[1], Qy.shape[1])
        Bx = self.space_x.evaluate(x, 0) @ Qx
        By = self.space_y.evaluate(y, 0) @ Qy
        return np.asarray(Bx @ C @ By.T.toarray())


# --------------------------------------------------------------------------------------------------
# scikit-fem forms, for any H² (or nonconforming H²) scalar element: used to compare elements.
# --------------------------------------------------------------------------------------------------


def bending_form(nu: float, form: str = "full"):
    """scikit-fem ``BilinearForm`` of a(ζ, v) (see module docstring); ``form="laplacian"`` drops the
    Poisson term.  For a nonconforming element the broken (element-wise) Hessian is used."""
    from skfem import BilinearForm
    from skfem.helpers import dd

    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    n_ = 1.0 if form == "laplacian" else float(nu)

    @BilinearForm
    def a(u, v, w):
        U, V = dd(u), dd(v)
        return (
            U[0, 0] * V[0, 0]
            + U[1, 1] * V[1, 1]
            + n_ * (U[0, 0] * V[1, 1] + U[1, 1] * V[0, 0])
            + 2.0 * (1.0 - n_) * U[0, 1] * V[0, 1]
        )

    return a


def geometric_form():
    """scikit-fem ``BilinearForm`` of g(ζ, v) = ∫ s_ij ∂_iζ ∂_jv; pass ``sxx``, ``syy``, ``sxy`` as
    quadrature arrays (n_elements, n_qp) to ``assemble``."""
    from skfem import BilinearForm
    from skfem.helpers import grad

    @BilinearForm
    def g(u, v, w):
        du, dv = grad(u), grad(v)
        return (
            w["sxx"] * du[0] * dv[0]
            + w["syy"] * du[1] * dv[1]
            + w["sxy"] * (du[0] * dv[1] + du[1] * dv[0])
        )

    return g
