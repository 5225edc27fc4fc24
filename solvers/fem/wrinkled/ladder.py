"""Wavelength-sized mesh ladders of the fem wrinkled state (nested iteration, issue 19).

A fixed ladder (``Resolution`` levels) puts the coarse levels below the rows per period the wrinkles
need, so a coarse solve finds another pattern (grid-scale buckling, or twice the wrinkles) and the fine
level has to reorganize it (benchmarks/RESULTS_wrinkled_fem.md, §1, §4).  Here every level is sized from
the expected wavelength instead:

* λ_exp: the Cerda–Mahadevan balance of bending and the tension-induced substrate (Xin & Davidovitch,
  Part II, Eq. 1a / Eq. 28: λ ~ (B/K_tens)^{1/4}, K_tens ~ T/L²), so in units of W with B = ε T̃ Y W²
  and T = T̃ Y W: λ_exp = C_1 (ε L̃²)^{1/4}.  The prefactor ``CM_PREFACTOR`` is this solver's measured one
  (λ = 0.0518 at ε = 1.587e-8, L̃ = 8, T̃ = 0.01; the paper's C_1 is not given); λ is the paper's half
  period |y⁺ − y⁻|.
* rows per period 2λ/h_y (the harness's convention, ``wrinkled.driver.ROWS_NEEDED``): each level is given its
  rows per period; the node count across the width follows, ny = 2 ⌈rows / (4 λ_exp)⌉ (even).
* anisotropic: along x (slow variation, but the clamp boundary layer) the cell count per half length is
  ``nx_half = ⌈ny · X_CELLS_PER_Y⌉`` with the graded clamp bands of ``mesh.plate_nodes``.

``ladder_levels`` builds the levels; the nested solve (``nested.solve_nested``) solves
the symmetry classes on the coarsest, then carries the lowest branch level by level (``prolong``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solvers.api import Scene
from solvers.fem.mesh import graded_lines

__all__ = ["CM_PREFACTOR", "X_CELLS_PER_Y", "LadderLevel", "expected_wavelength", "plate_lines",
           "ladder_levels", "rows_per_period"]

#: C_1 of λ = C_1 (ε L̃²)^{1/4} (half period, units of W), measured on fem (see module docstring).
CM_PREFACTOR = 1.63
#: x-intervals per half length per y-interval across the whole width (the tier meshes have 0.25).
X_CELLS_PER_Y = 0.25


@dataclass(frozen=True)
class LadderLevel:
    """One level: its mesh lines and the rows per period 2λ_exp/h_y it was sized for."""

    x: np.ndarray
    y: np.ndarray
    rows_per_period: float

    @property
    def ny(self) -> int:
        return self.y.size - 1

    @property
    def nx(self) -> int:
        return self.x.size - 1


def expected_wavelength(scene: Scene) -> float:
    """λ_exp = C_1 (ε L̃²)^{1/4}: the Cerda–Mahadevan half period (units of W; Part II, Eq. 1a)."""
    if not scene.eps > 0.0:
        raise ValueError(f"eps must be > 0 for a wrinkled wavelength, got {scene.eps!r}")
    return CM_PREFACTOR * (scene.eps * scene.L**2) ** 0.25


def rows_per_period(wavelength: float, y: np.ndarray) -> float:
    """2λ/h at y = 0: rows per full period of a half period λ (the harness's convention)."""
    return 2.0 * wavelength / float(np.diff(y)[y.size // 2])


def plate_lines(L: float, nx_half: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """Mesh lines with ``ny`` (even) intervals across and ``nx_half`` per half length, graded as
    ``mesh.plate_nodes`` (the clamp bands of width ``CLAMP_BAND`` with ``BAND_SHARE`` of the intervals)."""
    if ny < 2 or ny % 2:
        raise ValueError(f"ny must be an even integer ≥ 2, got {ny!r}")
    if nx_half < 2:
        raise ValueError(f"nx_half must be ≥ 2, got {nx_half!r}")
    return graded_lines(L, nx_half, ny)


def ladder_levels(scene: Scene, rows: tuple[float, ...], *, wavelength: float | None = None,
                  x_cells_per_y: float | tuple[float, ...] = X_CELLS_PER_Y) -> list[LadderLevel]:
    """Levels (coarse to fine) with at least ``rows[k]`` rows per period of λ (``wavelength``, default
    ``expected_wavelength(scene)``): ny = 2⌈rows/(4λ)⌉, nx_half = max(2, ⌈ny · x_cells_per_y⌉)."""
    if not rows or any(not r > 0 for r in rows):
        raise ValueError(f"rows must be positive rows per period, got {rows!r}")
    lam = expected_wavelength(scene) if wavelength is None else float(wavelength)
    if not lam > 0.0:
        raise ValueError(f"wavelength must be > 0, got {wavelength!r}")
    ratios = x_cells_per_y if isinstance(x_cells_per_y, tuple) else (x_cells_per_y,) * len(rows)
    if len(ratios) != len(rows) or any(not r > 0 for r in ratios):
        raise ValueError(f"x_cells_per_y must be positive, one per level, got {x_cells_per_y!r}")
    out = []
    for r, ratio in zip(rows, ratios):
        ny = 2 * max(1, math.ceil(r / (4.0 * lam) - 1e-9))
        x, y = plate_lines(scene.L, max(2, math.ceil(ny * ratio - 1e-9)), ny)
        out.append(LadderLevel(x, y, rows_per_period(lam, y)))
    return out
