"""The report's figures, made from stored results (``repro.results.Store``); they never re-solve.

``FIGURES`` lists them in the order the report shows them.  Each module has ``main(results, out)``
(writes one PNG into ``out`` and returns its path, or None when the rows it needs are not stored),
``CAPTION`` and ``CLAIMS`` (the ids of the claims it illustrates, which the report links to it).
``fits.fit_plot`` draws the fit behind one claim.  matplotlib (extra ``figures``) is imported only when a
figure is drawn.  Run one by hand: ``python -m paper_figures results/ci out/``.  The report finds this
package as a plugin (pyproject.toml's entry point ``ribbon_repro.figures``), never by an import.
"""

from __future__ import annotations

from types import ModuleType

from . import (
    fig_planar_profiles,
    fig_tension_field,
    fig_threshold,
    fig_work_precision,
    fig_wrinkled_confinement,
    fig_wrinkled_energy,
    fig_wrinkled_profiles,
    fig_wrinkled_sheet,
    fig_wrinkled_stress,
    fig_wrinkled_wavelength,
    fig_wrinkled_xstar,
)

from .fits import fit_plot

__all__ = ["FIGURES", "by_claim", "fit_plot"]

FIGURES: tuple[ModuleType, ...] = (
    fig_planar_profiles,  # Part I; Fig. 2A's planar curve
    fig_threshold,  # Part I; Fig. 9
    fig_tension_field,  # Fig. 6A–B (ε = 0)
    fig_wrinkled_stress,  # Fig. 3
    fig_wrinkled_xstar,  # Fig. 4
    fig_wrinkled_energy,  # Fig. 5
    fig_wrinkled_confinement,  # Fig. 6
    fig_wrinkled_profiles,  # Fig. 7
    fig_wrinkled_wavelength,  # Fig. 8
    fig_wrinkled_sheet,  # ζ over the sheet
    fig_work_precision,  # cost
)


def by_claim(claim_id: str) -> tuple[ModuleType, ...]:
    """The figures that illustrate claim ``claim_id``."""
    return tuple(m for m in FIGURES if claim_id in m.CLAIMS)
