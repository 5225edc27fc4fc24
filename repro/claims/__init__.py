"""The claims registry: every scaling law, figure and assertion checked, as frozen records of literals.

One ``Claim`` per row of ``shared/claims-catalogue.md``, one module per family (``planar``,
``threshold``, ``tension_field``, ``wrinkled``, ``cerda_mahadevan``); the record and its validation in
``record``.  A claim names the scene set it needs
(``repro.scenes``), the observable (a column of the observation table, ``repro.observables``), how the
observable becomes one number (``fit``), the paper's value and our tolerance with a one-line reason.
Fits:
  * ``value``      — the observable at the single scene of the set, compared with ``paper_value``;
  * ``power_law``  — exponent p of observable ∝ x^p over the sweep (x: the sweep parameter, or ``x``);
  * ``spread``     — relative spread (max − min)/|mean| of the observable over the sweep (paper: 0);
  * ``greater`` / ``less`` — the observable (or the ``combine`` of it with the ``reference`` set)
    against the bound ``paper_value``; over a sweep, its least favourable point (min / max);
  * ``mesh_variation`` — the largest relative change of ``observables`` between the three meshes of
    the resolution ladder (ρ₀, 4ρ₀, 16ρ₀; App. A).
``reference`` names a state: the claim's scenes are solved in that state too (ε = 0 for planar and
tension field), on the same meshes, and ``combine`` relates the observable on the scenes (a) to
``reference_observable`` (default: the same) on the reference (b): ``ratio`` a/b, ``gain_fraction``
(b − a)/|b|, ``difference`` a − b, ``abs_difference`` |a − b|, ``profile_deviation`` max_s |a(s) − b(s)|
of a stored profile (``repro.observables.PROFILES``).  ``subset`` restricts the sweep to a parameter
range, ``point`` to its ``smallest`` or ``largest`` value.  ``refuted`` records a finding of ours that
contradicts the claim, for the solvers in ``refuted_by``: their tests are then strict xfails whose
reason is that finding (and turn red the day the finding no longer holds).  The registry validates
itself on import (``validate``).
"""

from __future__ import annotations

from typing import Iterable

from repro.claims import cerda_mahadevan, planar, tension_field, threshold, wrinkled
from repro.claims.record import COMBINES, FITS, OBSERVABLES, POINTS, Claim, scenes_of, validate
from repro.kexpr import matches
from solvers import SOLVER_NAMES

__all__ = ["Claim", "CLAIMS", "FITS", "COMBINES", "POINTS", "OBSERVABLES", "validate", "by_id", "scenes_of",
           "select"]

#: Every claim, in the paper's order: Part I's baselines, the tension field, the wrinkled state, CM.
CLAIMS: tuple[Claim, ...] = (planar.CLAIMS + threshold.CLAIMS + tension_field.CLAIMS + wrinkled.CLAIMS
                             + cerda_mahadevan.CLAIMS)


def by_id(claim_id: str) -> Claim:
    for c in CLAIMS:
        if c.id == claim_id:
            return c
    raise KeyError(f"no claim {claim_id!r}; see `python -m repro list`")


def select(expr: str | None, claims: Iterable[Claim] = CLAIMS, solvers: Iterable[str] = SOLVER_NAMES
           ) -> list[tuple[Claim, str]]:
    """(claim, solver) pairs whose name ``<solver>-<claim id>`` matches a pytest-style -k expression."""
    return [(c, s) for c in claims for s in solvers if not expr or matches(expr, f"{s}-{c.id}")]


validate(CLAIMS)
