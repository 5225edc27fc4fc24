r"""Continuation ladders sized from the expected wrinkle wavelength (nested iteration, issue 19).

A coarse level is only a useful start if it resolves the wrinkles: a level with too few rows per period
settles on a pattern with the wrong number of wrinkles, and the fine level then reorganizes it at
Newton steps that cost a fine factorization each (benchmarks/RESULTS_wrinkled_dmesh.md §1: ci 0 with
2.1 rows found 17 wrinkles where the finer levels have 11).  So the levels are sized from the expected
wavelength rather than taken from a fixed ladder:

* the Cerda–Mahadevan estimate (Cerda & Mahadevan, PRL 90, 074302 (2003), Eq. 1a of Part II):

      λ_CM / W = (16 π² ε)^{1/4} L̃^{1/2},                                                         (L1)

  (the PRL's λ = (2πLt)^{1/2} (3(1−ν²)γ)^{−1/4} with B = Yt³/12(1−ν²) and strain γ = T/(Yt) gives
  λ⁴ = 16π² L² B/T = 16π² ε W² L²), times the measured λ/λ_CM of this scene (:data:`LAMBDA_OVER_CM`)
  for the expected λ;
* a level of the ladder has ≥ ``rows_start`` rows y = const per expected period; across the width the
  rows are uniform (h_across = ½/n_y on the quarter), along x the spacing may be ``aspect`` times
  larger (the wrinkles vary slowly along x), which makes the coarse levels cheaper at the same rows.

Every level is a quarter mesh [0, L̃/2] × [0, ½] (:func:`solvers.dmesh.mesh.rectangle_mesh`, explicit
counts); the finest one is the caller's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solvers.dmesh.mesh import rectangle_grid_counts, rectangle_mesh

__all__ = ["CM_PREFACTOR", "LAMBDA_OVER_CM", "ROWS_START", "LadderLevel", "cm_wavelength",
           "expected_wavelength", "lambda_ladder", "level_mesh", "rows_per_period", "seed_wavenumber"]

#: (16π²)^{1/4} = 2√π of Eq. (L1).
CM_PREFACTOR = (16.0 * math.pi**2) ** 0.25
#: λ/λ_CM measured on this scene (T̃ = 0.01, L̃ = 8, ν = 0.4), finest certified levels of
#: benchmarks/RESULTS_wrinkled_dmesh.md: 0.1006/0.1126 = 0.89 at ε/ε_c = 0.016 (128k, 9.7 rows),
#: 0.1615/0.2115 = 0.76 at ε/ε_c = 0.2 (ci +2, 18 rows).  The mean 0.83 is the expected λ; the ladder
#: sizes its rows with it and a margin in ``rows_start``.
LAMBDA_OVER_CM = 0.83
#: Rows per expected period of the coarsest level solved (the start of the nested iteration).
#: Measured at t/W = 4e-5 (benchmarks/RESULTS_wrinkled_dmesh.md §6.4, §6.1): a coarse level at 3.9 rows
#: (19 half-waves) cut the 40.5k level to 56 / 63 steps, one at 2.1 rows (ci 0, 17 half-waves) left ci +1
#: at 130 / 91; neither kept the fine pattern (11).  Surface Evolver kept it at 4.7 rows (issue 19), so
#: 5 is the default; that 5 rows make the fine level a polish is NOT yet measured.
ROWS_START = 5.0


def cm_wavelength(eps: float, L: float) -> float:
    """λ_CM/W of Eq. (L1) for ε = B/(TW²) > 0 and L̃ = L/W > 0."""
    if not (eps > 0.0 and math.isfinite(eps)):
        raise ValueError(f"eps must be a finite number > 0, got {eps!r}")
    if not (L > 0.0 and math.isfinite(L)):
        raise ValueError(f"L must be a finite number > 0, got {L!r}")
    return CM_PREFACTOR * eps**0.25 * math.sqrt(L)


def expected_wavelength(eps: float, L: float) -> float:
    """The expected λ/W: :data:`LAMBDA_OVER_CM` × λ_CM (Eq. L1)."""
    return LAMBDA_OVER_CM * cm_wavelength(eps, L)


def rows_per_period(wavelength: float, h_across: float) -> float:
    """Rows y = const per full period: λ / h_across."""
    return float(wavelength) / float(h_across)


def seed_wavenumber(wavelength: float) -> int:
    """k of the ``"sine<k>"`` seed with period nearest ``wavelength`` (k full periods across W = 1)."""
    return max(1, int(round(1.0 / float(wavelength))))


@dataclass(frozen=True)
class LadderLevel:
    """One level: quarter counts (n_x spacings along x, n_y rows across ½), full-sheet triangles
    ``n_triangles`` = 4 n_y (2 n_x + 1), row spacing h_across = ½/n_y, expected rows per period."""

    nx: int
    ny: int
    n_triangles: int
    h_across: float
    rows_expected: float


def _level(nx: int, ny: int, lam: float) -> LadderLevel:
    h = 0.5 / ny
    return LadderLevel(int(nx), int(ny), int(4 * ny * (2 * nx + 1)), h, rows_per_period(lam, h))


def lambda_ladder(eps: float, L: float, n_fine: int, *, rows_start: float = ROWS_START, aspect: float = 1.0,
                  max_ratio: float = 2.5, wavelength: float | None = None) -> list[LadderLevel]:
    """Levels coarse → fine for a fine sheet of ``n_fine`` triangles (near-equilateral quarter mesh).

    The coarsest level has the fewest rows giving ≥ ``rows_start`` rows per expected period (λ from
    ``wavelength``, else :func:`expected_wavelength`), and spacing ``aspect`` × the equilateral one along
    x; between it and the fine level, levels are inserted so that consecutive row counts differ by at
    most ``max_ratio`` (their x spacing aspect interpolated geometrically to 1).  If the fine level itself
    has fewer than ``rows_start`` rows per period, the ladder is the fine level alone.
    """
    if not rows_start > 0.0:
        raise ValueError(f"rows_start must be > 0, got {rows_start!r}")
    if not aspect >= 1.0:
        raise ValueError(f"aspect must be >= 1, got {aspect!r}")
    if not max_ratio > 1.0:
        raise ValueError(f"max_ratio must be > 1, got {max_ratio!r}")
    lam = expected_wavelength(eps, L) if wavelength is None else float(wavelength)
    Lx, Ly = 0.5 * L, 0.5
    nx_f, ny_f = rectangle_grid_counts(Lx, Ly, max(2, int(round(n_fine / 4))))
    fine = _level(nx_f, ny_f, lam)
    ny_c = int(math.ceil(rows_start * 0.5 / lam))
    if ny_c >= ny_f:
        return [fine]
    n_steps = max(1, int(math.ceil(math.log(ny_f / ny_c) / math.log(max_ratio))))
    levels = []
    for i in range(n_steps):
        ny = int(round(ny_c * (ny_f / ny_c) ** (i / n_steps)))
        a = aspect ** (1.0 - i / n_steps)
        # equilateral: dx = h, dy = (√3/2) h  →  n_x = Lx (√3/2) n_y / Ly; spacing a·h along x
        nx = max(2, int(round(Lx * 0.5 * math.sqrt(3.0) * ny / (Ly * a))))
        levels.append(_level(nx, ny, lam))
    return levels + [fine]


def level_mesh(level: LadderLevel, L: float) -> tuple[np.ndarray, np.ndarray]:
    """The quarter mesh [0, L̃/2] × [0, ½] of ``level`` (rows uniform in y, alternate rows offset)."""
    return rectangle_mesh(0.5 * L, 0.5, level.n_triangles // 4, counts=(level.nx, level.ny))
