"""Structured triangle meshes of the ribbon, graded towards the clamps (one mesher, two grading laws).

The sheet is x ∈ [-L̃/2, L̃/2], y ∈ [-1/2, 1/2] (W = 1; Xin & Davidovitch, Part II, Sec. II).  Where a
clamped short edge meets a free long edge, plane elasticity has a corner singularity, σ ~ r^(λ−1) with
0 < λ < 1 (Williams' clamped–free wedge), and next to the clamp the planar field has its boundary layer
(the sign change of σ_yy at x* and the compression peak at x_max, Part I).  Away from the clamps the
field relaxes exponentially (Saint-Venant) to the uniform uniaxial state, which P2 elements represent
exactly, so the cells grow there.

``ribbon_mesh`` is the one mesher of the ribbon states: a tensor product of two graded node sequences
on the quarter [0, L̃/2] × [0, 1/2], each quadrilateral split into two triangles; the *full* mesh is the
exact mirror image of the quarter mesh in both axes (diagonals mirrored too: SW–NE in the quadrants with
x y > 0, NW–SE elsewhere), so a full-domain solve on it is the mirror-symmetric extension of the quarter
solve up to round-off (tested).  Being structured, a point is located by two binary searches
(``sampling.StructuredLocator``), which keeps sampling the solution at many points cheap.

The grading law is a parameter; each law sets the cell counts from the triangle budget of the full
sheet (``Resolution.n_triangles(L̃)``) and the node sequences on the quarter:

* ``Grading`` (planar state, ``DEFAULT_GRADING`` chosen by measurement): spacing h(s) ∝ (s + c)^q exp(g s)
  along a coordinate s measured from the refined edge: q = 1, g = 0 is geometric growth (spacing
  proportional to the distance from the edge, plus c), q = g = 0 uniform.
* ``DensityGrading`` (tension-field state, ``TENSION_FIELD_GRADING``): node density
  ρ(d) = 1 + (ratio − 1) exp(−d/width) at the distance d from the clamps *and* from the free edges, with
  even full-sheet cell counts, n_x ≈ sqrt(N L̃ / 2).

NOTE: the triangle numbering is an option too (``blocked``, see ``tensor_triangles``).  The
tension-field state keeps the blocked numbering it was measured with: the numbering fixes skfem's DOF
numbering and so the bits of every tension-field number.

``plate_nodes`` gives the node lines of the BFS plate (buckling and wrinkled states).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from skfem import MeshTri

from solvers.api import Resolution
from solvers.fem.plate import graded_nodes as power_graded_nodes

__all__ = [
    "graded_lines",
    "Grading",
    "DEFAULT_GRADING",
    "UNIFORM",
    "DensityGrading",
    "TENSION_FIELD_GRADING",
    "GradedRectangle",
    "graded_nodes",
    "density_graded_nodes",
    "ribbon_mesh",
    "tensor_triangles",
    "full_sheet_arrays",
    "plate_nodes",
]


@dataclass(frozen=True)
class Grading:
    """Node spacing h(s) ∝ (s + c)^q along x (s = distance from the clamp) and y (from the free edge).

    Attributes
    ----------
    c_x, q_x : float
        Offset (units of W) and exponent of the spacing law along x.
    c_y, q_y : float
        Same along y.
    growth_x : float
        Extra exponential growth of the x spacing, h ∝ (s + c_x)^q_x · exp(growth_x · s) (units 1/W): the
        planar field relaxes like exp(−4.2 s/W) away from the clamp (Papkovich–Fadle decay of a free
        strip), so far cells can grow.
    cells_ratio : float
        n_x / n_y, number of cells along x per cell along y on the quarter domain.
    """

    c_x: float = 0.2
    q_x: float = 0.5
    c_y: float = 0.05
    q_y: float = 0.0
    growth_x: float = 0.7
    cells_ratio: float = 4.0

    def quarter_nodes(self, L: float, n_triangles: int) -> tuple[np.ndarray, np.ndarray]:
        """Increasing node coordinates (xs, ys) on the quarter, for ``n_triangles`` on the full sheet.

        The quarter gets n_triangles / 8 quadrilaterals, n_x / n_y = ``cells_ratio`` (0: L̃).
        """
        ratio = self.cells_ratio if self.cells_ratio > 0 else L
        cells_q = max(1.0, n_triangles / 8.0)  # quadrilaterals on the quarter
        ny = max(1, int(round(math.sqrt(cells_q / ratio))))
        nx = max(1, int(round(cells_q / ny)))
        # Distances from the clamp (x) and from the free edge (y), turned into coordinates.
        dx = graded_nodes(L / 2.0, nx, self.c_x, self.q_x, self.growth_x)
        dy = graded_nodes(0.5, ny, self.c_y, self.q_y)
        xs_q = (L / 2.0 - dx)[::-1]
        ys_q = (0.5 - dy)[::-1]
        xs_q[0], ys_q[0] = 0.0, 0.0
        return xs_q, ys_q


#: Chosen by measurement (benchmarks/RESULTS_planar_fem.md): of 60 gradings scanned at a fixed budget,
#: this one gave the smallest worst relative error of the planar observables (x*, x_max, peak
#: compression on the midline and width-averaged, U).  NOTE: it is uniform across the width (q_y = 0):
#: refining towards the free edges y = ±1/2 lowered the error of U (which the corner singularity
#: dominates) but raised that of the midline profile, which sets the budget needed for 1e-3.
DEFAULT_GRADING = Grading()

#: Uniform (ungraded) mesh, for the manufactured-solution convergence test and comparisons.
UNIFORM = Grading(c_x=1.0, q_x=0.0, c_y=1.0, q_y=0.0, cells_ratio=0.0)


def graded_nodes(length: float, n_cells: int, c: float, q: float, growth: float = 0.0) -> np.ndarray:
    """Nodes 0 = s_0 < … < s_n = length with spacing h(s) ∝ (s + c)^q · exp(growth · s).

    The nodes are equidistant in the stretched coordinate ξ(s) = ∫₀ˢ dt / h(t), which is inverted in
    closed form for growth = 0 and by monotone interpolation of a fine quadrature otherwise.

    Parameters
    ----------
    length : float
        Length of the interval (units of W).
    n_cells : int
        Number of cells, ≥ 1.
    c, q : float
        Offset (> 0) and exponent (≥ 0) of the spacing law.
    growth : float
        Exponential growth rate of the spacing (≥ 0, units of 1/length).

    Returns
    -------
    numpy.ndarray, shape (n_cells + 1,)
        Increasing node coordinates, measured from the refined end.
    """
    if n_cells < 1:
        raise ValueError(f"n_cells must be ≥ 1, got {n_cells}")
    if growth != 0.0:
        # Fine grid clustered at s = 0 (where h is smallest), trapezoidal ξ(s), inverted by interpolation.
        sf = length * np.linspace(0.0, 1.0, 20_001) ** 3
        rho = (sf + c) ** (-q) * np.exp(-growth * sf)
        xi = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(sf))])
        s = np.interp(np.linspace(0.0, xi[-1], n_cells + 1), xi, sf)
    elif q == 0.0:
        return np.linspace(0.0, length, n_cells + 1)
    elif q == 1.0:
        xi_end = math.log((length + c) / c)
        xi = np.linspace(0.0, xi_end, n_cells + 1)
        s = c * np.expm1(xi)
    else:
        a = 1.0 - q
        xi_end = ((length + c) ** a - c**a) / a
        xi = np.linspace(0.0, xi_end, n_cells + 1)
        s = (c**a + a * xi) ** (1.0 / a) - c
    s[0], s[-1] = 0.0, length
    return s


@dataclass(frozen=True)
class DensityGrading:
    """Node density ρ(d) = 1 + (ratio − 1) exp(−d / width), d the distance from the refined edge.

    The spacing ∝ 1/ρ is ``ratio`` times finer at the clamps (x) and at the free edges (y) than in the
    bulk, within about ``width`` of them.  Cell counts on the full sheet (both even, so that the quarter
    is a quarter of it): n_x = 2 round(sqrt(N L̃ / 2) / 2), n_y = 2 round(N / (2 n_x) / 2), at least 2.

    Attributes
    ----------
    ratio_x, width_x : float
        Refinement ratio and width (units of W) towards the clamps.
    ratio_y, width_y : float
        Same towards the free edges.
    """

    ratio_x: float = 4.0
    width_x: float = 0.4
    ratio_y: float = 2.0
    width_y: float = 0.15

    def quarter_nodes(self, L: float, n_triangles: int) -> tuple[np.ndarray, np.ndarray]:
        """Increasing node coordinates (xs, ys) on the quarter, for ``n_triangles`` on the full sheet."""
        nx = max(2, 2 * round(math.sqrt(n_triangles * L / 2.0) / 2.0))
        ny = max(2, 2 * round(n_triangles / (2.0 * nx) / 2.0))
        return (density_graded_nodes(nx // 2, L / 2.0, self.ratio_x, self.width_x),
                density_graded_nodes(ny // 2, 0.5, self.ratio_y, self.width_y))


#: The tension-field state's grading (benchmarks/RESULTS_tension_field_fem.md was measured on it).
TENSION_FIELD_GRADING = DensityGrading()


def density_graded_nodes(n_cells: int, half: float, ratio: float, width: float) -> np.ndarray:
    """``n_cells`` + 1 nodes 0 = s_0 < … < s_n = ``half``, denser by ``ratio`` within ~``width`` of s = half.

    Node spacing ∝ 1/ρ(s), ρ(s) = 1 + (ratio − 1) exp(−(half − s)/width) (inverse CDF of ρ, trapezoidal
    on 4001 points).
    """
    s = np.linspace(0.0, half, 4001)
    rho = 1.0 + (ratio - 1.0) * np.exp(-(half - s) / width)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(s))])
    levels = np.linspace(0.0, cdf[-1], n_cells + 1)
    nodes = np.interp(levels, cdf, s)
    nodes[0], nodes[-1] = 0.0, half
    return nodes


@dataclass(frozen=True)
class GradedRectangle:
    """A tensor-product triangle mesh of the ribbon (quarter or full sheet), from ``ribbon_mesh``.

    Attributes
    ----------
    L : float
        Aspect ratio L̃ (sheet length in units of W).
    quarter : bool
        True: the mesh covers [0, L̃/2] × [0, 1/2]; False: the full sheet (mirror image of the quarter).
    xs, ys : numpy.ndarray, shapes (n_x + 1,), (n_y + 1,)
        Increasing node coordinates of the tensor grid.
    diag_up : numpy.ndarray of bool, shape (n_x, n_y)
        Diagonal of each cell: True for SW–NE, False for NW–SE.
    mesh : skfem.MeshTri
        The mesh; its triangles are numbered as ``triangle_index`` says.
    blocked : bool
        Triangle numbering (``tensor_triangles``): False, cell (i, j) = k = i n_y + j holds triangles
        2k (below its diagonal) and 2k + 1; True, triangles k and n_x n_y + k.
    """

    L: float
    quarter: bool
    xs: np.ndarray
    ys: np.ndarray
    diag_up: np.ndarray
    mesh: MeshTri
    blocked: bool = False

    @property
    def n_triangles(self) -> int:
        return int(self.mesh.t.shape[1])

    def triangle_index(self, i: np.ndarray, j: np.ndarray, upper: np.ndarray) -> np.ndarray:
        """Index of the triangle of cell (i, j) below (``upper`` False) or above its diagonal."""
        ny = self.ys.size - 1
        k = i * ny + j
        if self.blocked:
            return np.where(upper, k + (self.xs.size - 1) * ny, k)
        return 2 * k + upper.astype(np.int64)


def _mirrored(s_q: np.ndarray) -> np.ndarray:
    """Full-sheet node sequence −s_n, …, −s_1, s_0 = 0, s_1, …, s_n from the quarter's s_0 = 0 < … < s_n."""
    return np.concatenate([-s_q[:0:-1], s_q])


def _diagonals(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """SW–NE diagonals in the quadrants with x y > 0, NW–SE elsewhere (mirror image of the quarter's)."""
    cx = 0.5 * (xs[:-1] + xs[1:])
    cy = 0.5 * (ys[:-1] + ys[1:])
    return np.outer(cx, cy) > 0.0


def tensor_triangles(
    xs: np.ndarray, ys: np.ndarray, diag_up: np.ndarray, *, blocked: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (2, (n_x+1)(n_y+1)) and triangles (3, 2 n_x n_y) of the split tensor grid.

    Node (i, j) is i (n_y + 1) + j; cell (i, j) = k = i n_y + j holds triangle 2k below its diagonal and
    2k + 1 above it; ``blocked=True``: triangle k below and n_x n_y + k above it instead
    (``GradedRectangle.triangle_index``).
    """
    nx, ny = xs.size - 1, ys.size - 1
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    p = np.vstack([X.ravel(), Y.ravel()])
    node = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    sw, se = node[:-1, :-1].ravel(), node[1:, :-1].ravel()
    nw, ne = node[:-1, 1:].ravel(), node[1:, 1:].ravel()
    up = diag_up.ravel()
    lower = np.where(up, np.array([sw, se, ne]), np.array([sw, se, nw]))
    upper = np.where(up, np.array([sw, ne, nw]), np.array([se, ne, nw]))
    t = np.empty((3, 2 * sw.size), dtype=np.int64)
    if blocked:
        t[:, :sw.size], t[:, sw.size:] = lower, upper
    else:
        t[:, 0::2], t[:, 1::2] = lower, upper
    return p, t


def full_sheet_arrays(grid: GradedRectangle) -> tuple[np.ndarray, np.ndarray]:
    """Points (n, 2) and triangles (m, 3) of the full sheet (the mirror image of a quarter mesh).

    For figures; builds no skfem mesh.  For a full-sheet ``grid`` it returns its own arrays.
    """
    if grid.quarter:
        xs, ys = _mirrored(grid.xs), _mirrored(grid.ys)
        up = _diagonals(xs, ys)
    else:
        xs, ys, up = grid.xs, grid.ys, grid.diag_up
    p, t = tensor_triangles(xs, ys, up, blocked=grid.blocked)
    return p.T.copy(), t.T.copy()


def ribbon_mesh(
    L: float,
    n_triangles: int,
    *,
    quarter: bool = True,
    grading: Grading | DensityGrading = DEFAULT_GRADING,
    blocked: bool = False,
) -> GradedRectangle:
    """Graded mesh of the ribbon with about ``n_triangles`` triangles on the *full* sheet.

    The quarter mesh gets n_triangles / 4 triangles (same density); the full mesh is its mirror image.

    Parameters
    ----------
    L : float
        Aspect ratio L̃ ≥ 1.
    n_triangles : int
        Triangle budget of the full L̃ × 1 sheet (``Resolution.n_triangles(L)``).
    quarter : bool
        Mesh the quarter [0, L̃/2] × [0, 1/2] (True) or the full sheet (False).
    grading : Grading or DensityGrading
        Grading law: cell counts and node sequences (see the module docstring).
    blocked : bool
        Triangle numbering (``tensor_triangles``).

    Returns
    -------
    GradedRectangle
    """
    xs, ys = grading.quarter_nodes(L, n_triangles)
    if not quarter:
        xs, ys = _mirrored(xs), _mirrored(ys)
    diag_up = _diagonals(xs, ys)  # all SW–NE on the quarter
    p, t = tensor_triangles(xs, ys, diag_up, blocked=blocked)
    # NOTE: MeshTri sorts the vertex indices inside each column (sort_t) but keeps the column order,
    # which is all ``triangle_index`` relies on.
    return GradedRectangle(L=float(L), quarter=quarter, xs=xs, ys=ys, diag_up=diag_up, mesh=MeshTri(p, t),
                           blocked=blocked)


# ------------------------------------------------------------------------------------------------
# Tensor-product plate meshes (BFS): node lines only (buckling and wrinkled states)
# ------------------------------------------------------------------------------------------------

#: Width (units of W) of the refined band at each clamp (the transversely compressed zone, Part I).
CLAMP_BAND = 1.5
#: Share of the x-intervals placed in the clamp bands; power grading exponents towards the edges.
BAND_SHARE = 0.75
GRADING_X = 1.5
#: NOTE: uniform across the width.  The threshold mode is a bulk mode with ~12 nodal lines across the
#: width (corner share ≈ 0); grading towards the free edges starved the mid-width of cells and cost
#: 0.5 % in ε_c at equal budget (benchmarks/RESULTS_buckling_fem.md).
GRADING_Y = 1.0
#: ny² ≈ Y_SHARE · N_rect: the mode varies faster across the width (λ ≈ 0.17 W) than along x.
Y_SHARE = 0.8


def plate_nodes(
    L: float, resolution: Resolution, mesh: str = "graded", *, y_share: float = Y_SHARE
) -> tuple[np.ndarray, np.ndarray]:
    """Tensor-mesh lines for the plate: the triangle budget ``resolution.n_triangles(L)`` / 2 rectangles.

    ``mesh="uniform"``: square cells of side h = sqrt(L̃/N_rect).  ``mesh="graded"``: ny ≈ sqrt(y_share·N)
    intervals across the width (power-graded with ``GRADING_Y`` towards the free edges; ``y_share``
    defaults to the buckling state's ``Y_SHARE``); in x, a share
    ``BAND_SHARE`` of the intervals fills the bands of width ``CLAMP_BAND`` at the clamps, graded
    (``GRADING_X``) towards the clamp, the rest is uniform in the middle.  Both are mirror-symmetric.
    """
    n_rect = max(8, resolution.n_triangles(L) // 2)
    if mesh == "uniform":
        h = math.sqrt(L / n_rect)
        nx = max(4, 2 * round(L / h / 2))
        ny = max(2, 2 * round(1.0 / h / 2))
        return np.linspace(-L / 2, L / 2, nx + 1), np.linspace(-0.5, 0.5, ny + 1)
    if mesh != "graded":
        raise ValueError(f"mesh must be 'graded' or 'uniform', got {mesh!r}")
    ny = max(2, 2 * round(math.sqrt(y_share * n_rect) / 2))
    return graded_lines(L, max(2, round(n_rect / ny / 2)), ny)


def graded_lines(L: float, nx_half: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """The graded tensor-mesh lines of ``plate_nodes`` with ``ny`` intervals across (power-graded,
    ``GRADING_Y``) and ``nx_half`` per half length: a share ``BAND_SHARE`` of them in the bands of width
    ``CLAMP_BAND`` at the clamps (graded, ``GRADING_X``), the rest uniform; mirror-symmetric."""
    y = power_graded_nodes(-0.5, 0.5, ny, grading=GRADING_Y)
    band = min(CLAMP_BAND, L / 2)
    n_band = max(1, round(BAND_SHARE * nx_half)) if band < L / 2 else nx_half
    d_band = band * np.linspace(0.0, 1.0, n_band + 1) ** GRADING_X  # distance from the clamp
    d_mid = np.linspace(band, L / 2, nx_half - n_band + 1)[1:] if nx_half > n_band else np.empty(0)
    d = np.concatenate([d_band, d_mid])
    left = -L / 2 + d
    x = np.concatenate([left, -left[-2::-1]])
    x[len(d) - 1] = 0.0
    return x, y
