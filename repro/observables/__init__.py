"""Observables, computed the same way from every solver through ``Solution``'s sampling functions.

One module per state family (``inplane``: planar and tension field; ``buckling``; ``wrinkled``), and
one registry of names, units and sources (``registry``).  ``observe(solution)`` returns
(scalars, profiles): a flat dict of floats, and named arrays for figures and profile comparisons.
"""

from __future__ import annotations

import numpy as np

from repro.observables.buckling import COMPRESSED_ZONE_FRACTION, buckling_observables
from repro.observables.inplane import (N_S, PEAK_WINDOW, TAUT_THRESHOLD, first_crossing, sigma2_mid,
                                       inplane_observables, solver_diagnostics)
from repro.observables.registry import OBSERVABLE_NAMES, OBSERVABLES, PROFILES, Observable
from repro.observables.wrinkled import wrinkled_observables
from solvers.api import Solution

__all__ = ["observe", "inplane_observables", "buckling_observables", "wrinkled_observables",
           "solver_diagnostics", "OBSERVABLES", "OBSERVABLE_NAMES", "PROFILES", "Observable", "N_S",
           "TAUT_THRESHOLD", "PEAK_WINDOW", "COMPRESSED_ZONE_FRACTION", "first_crossing", "sigma2_mid"]


def observe(sol: Solution) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Dispatch on the scene's state."""
    state = sol.scene.state
    if state in ("planar", "tension_field"):
        return inplane_observables(sol)
    if state == "buckling":
        return buckling_observables(sol)
    if state == "wrinkled":
        return wrinkled_observables(sol)
    raise NotImplementedError(f"no observables for state {state!r}")
