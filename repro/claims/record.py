"""The claim record, its vocabulary (fits, combines, points) and its validation.

What each field means: the package docstring (``repro.claims``).
"""

from __future__ import annotations

from dataclasses import dataclass

from repro.fit import COMBINES as COMBINE_FUNCTIONS
from repro.fit import FITS as FIT_FUNCTIONS
from repro.observables.registry import OBSERVABLE_NAMES, PROFILES
from repro.scenes import SCENE_SETS
from solvers import SOLVER_NAMES
from solvers.api import STATES, TIERS

__all__ = ["Claim", "FITS", "COMBINES", "POINTS", "OBSERVABLES", "validate", "scenes_of"]

#: The fits and combines a claim may name: the implementations' (``repro.fit``), declared once there,
#: plus the two that ``repro.evaluate`` computes itself (over the ladder; over stored profiles).
FITS = (*FIT_FUNCTIONS, "mesh_variation")
COMBINES = ("", *COMBINE_FUNCTIONS, "profile_deviation")
POINTS = ("", "smallest", "largest")

#: Names a claim may use: the observable registry (``repro.observables.registry``), generated there.
OBSERVABLES = OBSERVABLE_NAMES


@dataclass(frozen=True)
class Claim:
    """One claim of the paper (or of Part I, or of the CM model it revisits)."""

    id: str
    source: str
    statement: str
    scenes: str
    observable: str
    fit: str
    paper_value: float
    tolerance: float
    tolerance_why: str
    needs: tuple[str, ...]
    solvers: tuple[str, ...] = SOLVER_NAMES
    x: str = ""
    subset: tuple[float, ...] = ()
    point: str = ""
    reference: str = ""
    reference_observable: str = ""
    combine: str = ""
    companions: tuple[str, ...] = ()
    observables: tuple[str, ...] = ()
    refuted: str = ""
    refuted_by: tuple[str, ...] = ()
    note: str = ""


_W = ("wrinkled",)
_TFT = ("tension_field",)

def validate(claims: tuple[Claim, ...]) -> None:
    """Unique ids (no solver name inside), known scene sets, observables, fits, states; ≥ 3 sweep
    points for fitted claims on every tier."""
    seen: set[str] = set()
    for c in claims:
        where = f"claim {c.id!r}"
        if c.id in seen:
            raise ValueError(f"{where}: duplicate id")
        seen.add(c.id)
        if any(s in c.id for s in SOLVER_NAMES):
            raise ValueError(f"{where}: an id must not contain a solver's name "
                             "(pytest -k matches substrings)")
        if c.scenes not in SCENE_SETS:
            raise ValueError(f"{where}: unknown scene set {c.scenes!r}")
        if c.reference and c.reference not in STATES:
            raise ValueError(f"{where}: reference must be a state {STATES}, got {c.reference!r}")
        if c.reference and c.reference not in c.needs:
            raise ValueError(f"{where}: its reference state {c.reference!r} must be among its needs")
        if c.fit not in FITS:
            raise ValueError(f"{where}: fit must be one of {FITS}, got {c.fit!r}")
        if c.combine not in COMBINES or bool(c.combine) != bool(c.reference):
            raise ValueError(f"{where}: combine {c.combine!r} needs a reference state and vice versa")
        if c.point not in POINTS:
            raise ValueError(f"{where}: point must be one of {POINTS}, got {c.point!r}")
        params = SCENE_SETS[c.scenes].base.__dataclass_fields__
        names = (c.x, *c.companions, *c.observables, c.reference_observable)
        if c.combine == "profile_deviation":
            if c.observable not in PROFILES:
                raise ValueError(f"{where}: profile_deviation needs a stored profile {sorted(PROFILES)}")
        else:
            names = (c.observable, *names)
        for name in names:
            if name and name not in OBSERVABLES and name not in params:
                raise ValueError(f"{where}: unknown observable {name!r} "
                                 "(register it in repro.observables.registry)")
        if c.fit == "mesh_variation" and not c.observables:
            raise ValueError(f"{where}: mesh_variation needs observables")
        if c.fit != "mesh_variation" and not c.observable:
            raise ValueError(f"{where}: needs an observable")
        if not set(c.needs) <= set(STATES) or SCENE_SETS[c.scenes].state not in c.needs:
            raise ValueError(f"{where}: needs {c.needs} must be states and include its scenes' state")
        for tier in TIERS:
            n = len(scenes_of(c, tier))
            if c.fit in ("power_law", "spread") and n < 3:
                raise ValueError(f"{where}: a {c.fit} fit needs ≥ 3 sweep points, "
                                 f"the {tier} scene set has {n}")
            if c.fit in ("value", "mesh_variation") and n != 1:
                raise ValueError(f"{where}: a {c.fit} claim needs a single scene, the {tier} set has {n}")
        if not (c.tolerance >= 0 and c.tolerance_why and c.source and c.statement):
            raise ValueError(f"{where}: tolerance ≥ 0 with a justification, "
                             "source and statement are required")
        if bool(c.refuted) != bool(c.refuted_by) or not set(c.refuted_by) <= set(c.solvers):
            raise ValueError(f"{where}: a refutation needs both the finding and the solvers it holds for")
        if not set(c.solvers) <= set(SOLVER_NAMES):
            raise ValueError(f"{where}: unknown solver in {c.solvers}")


def scenes_of(c: Claim, tier: str = "ci") -> tuple:
    """The scenes of a claim's sweep on ``tier`` (restricted to ``subset`` and ``point``)."""
    ss = SCENE_SETS[c.scenes]
    scenes = ss.scenes(tier)
    if c.subset:
        lo, hi = c.subset
        scenes = tuple(s for s in scenes if lo <= getattr(s, ss.parameter) <= hi)
    if c.point and scenes:
        pick = min if c.point == "smallest" else max
        scenes = (pick(scenes, key=lambda s: getattr(s, ss.parameter)),)
    return scenes
