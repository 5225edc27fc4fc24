"""Structured triangle meshes of the ribbon, graded towards the clamps.

The sheet is x ∈ [-L̃/2, L̃/2], y ∈ [-1/2, 1/2] (W = 1; Xin & Davidovitch, Part II, Sec. II).  Where a
clamped short edge meets a free long edge, plane elasticity has a corner singularity, σ ~ r^(λ−1) with
0 < λ < 1 (Williams' clamped–free wedge), and next to the clamp the planar field has its boundary layer
(the sign change of σ_yy at x* and the compression peak at x_max, Part I).  Away from the clamps the
field relaxes exponentially (Saint-Venant) to the uniform uniaxial state, which P2 elements represent
exactly, so the cells grow there.  The mesh can be refined towards x = ±L̃/2 and towards y = ±1/2;
the default (``DEFAULT_GRADING``, chosen by measurement) refines along x only.

The mesh is a tensor product of two graded node sequences, each quadrilateral split into two triangles.
Being structured, a point is located by two binary searches (``GradedRectangle.locate``), which keeps
sampling the solution at many points cheap.

Node spacing along a coordinate s measured from the refined edge is h(s) ∝ (s + c)^q exp(g s)
(``Grading``): q = 1, g = 0 is geometric growth (spacing proportional to the distance from the edge,
plus c), q = g = 0 uniform.
The number of cells in each direction is set from the triangle budget ``Resolution.n_triangles(L̃)``.

The *quarter* domain [0, L̃/2] × [0, 1/2] is used with symmetry conditions; the *full* mesh is the exact
mirror image of the quarter mesh in both axes (diagonals mirrored too), so a full-domain solve on it is
the mirror-symmetric extension of the quarter solve up to round-off (tested).

Three meshers share ``tensor_triangles``: ``ribbon_mesh`` (planar state, power-law ``Grading``),
``tension_field_mesh`` (tension-field state: a density-ratio grading towards the clamps *and* the free
edges, and its own cell counts and triangle order) and ``plate_nodes`` (node lines of the BFS plate,
buckling and wrinkled states).
NOTE: ``tension_field_mesh`` is not a ``Grading`` of ``ribbon_mesh``: its spacing law, cell counts and
triangle numbering (all triangles below the diagonals first) differ, and the numbering fixes skfem's
DOF numbering and so the bits of every tension-field number; it is kept as it was measured
(benchmarks/RESULTS_tension_field_fem.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from skfem import MeshTri

from solvers.api import Resolution
from solvers.fem.plate import graded_nodes as power_graded_nodes

__all__ = [
    "Grading",
    "DEFAULT_GRADING",
    "UNIFORM",
    "GradedRectangle",
    "graded_nodes",
    "ribbon_mesh",
    "density_graded_nodes",
    "tension_field_mesh",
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
class GradedRectangle:
    """A tensor-product triangle mesh of the ribbon with a structured point locator.

    Attributes
    ----------
    L : float
        Aspect ratio L̃ (sheet length in units of W).
    quarter : bool
        True: the mesh covers [0, L̃/2] × [0, 1/2]; False: the full sheet.
    xs, ys : numpy.ndarray, shapes (n_x + 1,), (n_y + 1,)
        Increasing node coordinates of the tensor grid.
    diag_up : numpy.ndarray of bool, shape (n_x, n_y)
        Diagonal of each cell: True for SW–NE, False for NW–SE.
    mesh : skfem.MeshTri
        The mesh; cell (i, j) holds triangles 2 (i n_y + j) (below the diagonal) and 2 (i n_y + j) + 1.
    """

    L: float
    quarter: bool
    xs: np.ndarray
    ys: np.ndarray
    diag_up: np.ndarray
    mesh: MeshTri

    @property
    def n_triangles(self) -> int:
        return int(self.mesh.t.shape[1])

    def locate(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Index of a triangle containing each point (x, y) (vectorized; two binary searches).

        Points on a shared edge get one of the adjacent triangles.  Points outside the mesh by more
        than 1e-9 W raise ``ValueError``.

        Parameters
        ----------
        x, y : numpy.ndarray, shape (n,)
            Coordinates in units of W, inside the meshed rectangle.

        Returns
        -------
        numpy.ndarray of int, shape (n,)
        """
        x = np.asarray(x, dtype=float).ravel()
        y = np.asarray(y, dtype=float).ravel()
        tol = 1e-9
        xs, ys = self.xs, self.ys
        if x.size and (
            x.min() < xs[0] - tol or x.max() > xs[-1] + tol or y.min() < ys[0] - tol or y.max() > ys[-1] + tol
        ):
            raise ValueError(f"points outside the mesh [{xs[0]}, {xs[-1]}] × [{ys[0]}, {ys[-1]}]")
        if self.quarter:
            return self._locate_quadrant(x, y)
        # Full sheet: locate the mirror image (|x|, |y|) in the positive quadrant and map the triangle
        # back, so that points on mesh lines (where the element-wise stress is one-sided) get the mirror
        # image of the triangle a quarter mesh would give them: samplers of the two then agree exactly.
        nxq, nyq = (xs.size - 1) // 2, (ys.size - 1) // 2
        quadrant = GradedRectangle(self.L, True, xs[nxq:], ys[nyq:], self.diag_up[nxq:, nyq:], self.mesh)
        i_q, j_q, upper_q = quadrant._cell_and_side(np.abs(x), np.abs(y))
        neg_x, neg_y = x < 0.0, y < 0.0
        i = np.where(neg_x, nxq - 1 - i_q, nxq + i_q)
        j = np.where(neg_y, nyq - 1 - j_q, nyq + j_q)
        # Mirroring in y swaps the triangles below/above the diagonal; mirroring in x does not.
        upper = np.where(neg_y, ~upper_q, upper_q)
        return 2 * (i * (ys.size - 1) + j) + upper.astype(np.int64)

    def _cell_and_side(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cell (i, j) holding each point and whether it lies above the cell's diagonal."""
        xs, ys = self.xs, self.ys
        nx, ny = xs.size - 1, ys.size - 1
        i = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, nx - 1)
        j = np.clip(np.searchsorted(ys, y, side="right") - 1, 0, ny - 1)
        xi = (x - xs[i]) / (xs[i + 1] - xs[i])
        eta = (y - ys[j]) / (ys[j + 1] - ys[j])
        up = self.diag_up[i, j]
        return i, j, np.where(up, eta > xi, xi + eta > 1.0)

    def _locate_quadrant(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        i, j, upper = self._cell_and_side(x, y)
        return 2 * (i * (self.ys.size - 1) + j) + upper.astype(np.int64)


def _mirrored_grid(xs_q: np.ndarray, ys_q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Full-sheet grid mirrored from the quarter grid, with the quarter's SW–NE diagonals mirrored."""
    xs = np.concatenate([-xs_q[::-1], xs_q[1:]])
    ys = np.concatenate([-ys_q[::-1], ys_q[1:]])
    cx = 0.5 * (xs[1:] + xs[:-1])
    cy = 0.5 * (ys[1:] + ys[:-1])
    # In the quadrants with x y < 0 the mirror image of a SW–NE diagonal is NW–SE.
    return xs, ys, np.outer(cx, cy) > 0.0


def tensor_triangles(
    xs: np.ndarray, ys: np.ndarray, diag_up: np.ndarray, *, blocked: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (2, (n_x+1)(n_y+1)) and triangles (3, 2 n_x n_y) of the split tensor grid.

    Node (i, j) is i (n_y + 1) + j; cell (i, j) = k = i n_y + j holds triangle 2k below its diagonal and
    2k + 1 above it (the convention of ``GradedRectangle.locate``); ``blocked=True``: triangle k below
    and n_x n_y + k above it instead (the convention of ``tension_field_mesh`` and
    ``sampling.StructuredFinder``).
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
        xs, ys, up = _mirrored_grid(grid.xs, grid.ys)
    else:
        xs, ys, up = grid.xs, grid.ys, grid.diag_up
    p, t = tensor_triangles(xs, ys, up)
    return p.T.copy(), t.T.copy()


def ribbon_mesh(
    L: float, n_triangles: int, *, quarter: bool = True, grading: Grading = DEFAULT_GRADING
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
    grading : Grading
        Spacing law; ``cells_ratio = 0`` means n_x / n_y = L̃ (square cells when uniform).

    Returns
    -------
    GradedRectangle
    """
    ratio = grading.cells_ratio if grading.cells_ratio > 0 else L
    cells_q = max(1.0, n_triangles / 8.0)  # quadrilaterals on the quarter
    ny = max(1, int(round(math.sqrt(cells_q / ratio))))
    nx = max(1, int(round(cells_q / ny)))
    # Distances from the clamp (x) and from the free edge (y), turned into coordinates.
    dx = graded_nodes(L / 2.0, nx, grading.c_x, grading.q_x, grading.growth_x)
    dy = graded_nodes(0.5, ny, grading.c_y, grading.q_y)
    xs_q = (L / 2.0 - dx)[::-1]
    ys_q = (0.5 - dy)[::-1]
    xs_q[0], ys_q[0] = 0.0, 0.0
    if quarter:
        xs, ys = xs_q, ys_q
        diag_up = np.ones((nx, ny), dtype=bool)
    else:
        xs, ys, diag_up = _mirrored_grid(xs_q, ys_q)
    p, t = tensor_triangles(xs, ys, diag_up)
    # NOTE: MeshTri sorts the vertex indices inside each column (sort_t) but keeps the column order,
    # which is all ``locate`` relies on.
    return GradedRectangle(L=float(L), quarter=quarter, xs=xs, ys=ys, diag_up=diag_up, mesh=MeshTri(p, t))


# ------------------------------------------------------------------------------------------------
# Tension-field mesh: graded by a density ratio towards the clamps and the free edges
# ------------------------------------------------------------------------------------------------
def density_graded_nodes(n: int, half: float, ratio: float, width: float) -> np.ndarray:
    """n + 1 nodes on [−half, half], symmetric, denser by ``ratio`` within ~``width`` of both ends.

    Node spacing ∝ 1/ρ(s), ρ(s) = 1 + (ratio − 1) exp(−(half − |s|)/width) (inverse CDF of ρ).
    ``n`` must be even so that s = 0 is a node.
    """
    s = np.linspace(0.0, half, 4001)
    rho = 1.0 + (ratio - 1.0) * np.exp(-(half - s) / width)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(s))])
    levels = np.linspace(0.0, cdf[-1], n // 2 + 1)
    right = np.interp(levels, cdf, s)
    right[0], right[-1] = 0.0, half
    return np.concatenate([-right[:0:-1], right])


def tension_field_mesh(L: float, resolution: Resolution, *, grading: tuple[float, float] = (4.0, 2.0),
                       quarter: bool = False) -> MeshTri:
    """Structured triangulation of [−L̃/2, L̃/2] × [−½, ½] with ≈ ``resolution.n_triangles(L)`` triangles.

    Graded towards the clamps (x-spacing ``grading[0]`` times finer within ≈ 0.4 W of them) and the
    free edges (y-spacing ``grading[1]`` times finer within ≈ 0.15 W); diagonals are flipped by
    quadrant so that the mesh is invariant under x → −x and y → −y.  ``quarter=True``: only the
    quadrant [0, L̃/2] × [0, ½] of that same mesh (node for node, a quarter of the triangles).
    Triangles are numbered ``blocked`` (``tensor_triangles``).
    """
    N = resolution.n_triangles(L)
    nx = max(2, 2 * round(math.sqrt(N * L / 2.0) / 2.0))
    ny = max(2, 2 * round(N / (2.0 * nx) / 2.0))
    xs = density_graded_nodes(nx, L / 2.0, grading[0], 0.4)
    ys = density_graded_nodes(ny, 0.5, grading[1], 0.15)
    if quarter:
        xs, ys = xs[nx // 2:], ys[ny // 2:]
    cx = 0.5 * (xs[:-1] + xs[1:])
    cy = 0.5 * (ys[:-1] + ys[1:])
    # SW–NE diagonals in quadrants I and III, NW–SE in II and IV
    p, t = tensor_triangles(xs, ys, np.outer(cx, cy) > 0.0, blocked=True)
    return MeshTri(p, t)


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
    nx_half = max(2, round(n_rect / ny / 2))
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
