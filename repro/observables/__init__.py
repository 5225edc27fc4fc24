"""Observables, computed the same way from every solver through ``Solution``'s sampling functions.

One module per state family (``inplane``: planar and tension field; ``buckling``; ``wrinkled``), and
one registry of names, units and sources (``registry``).  Each function returns (scalars, profiles): a
flat dict of floats, and named arrays for figures and profile comparisons.  Which function observes which
state is declared in ``repro.states`` (``StateSpec.observe``), and ``repro.states.observe(solution)``
dispatches on the solution's state.
"""

from __future__ import annotations

from repro.observables.buckling import COMPRESSED_ZONE_FRACTION, buckling_observables
from repro.observables.inplane import (N_S, PEAK_WINDOW, TAUT_THRESHOLD, ZONE_SLACK, ZONE_TAUT, ZONE_WRINKLED,
                                       first_crossing, inplane_observables, sigma2_mid, solver_diagnostics,
                                       zone_codes)
from repro.observables.registry import OBSERVABLE_NAMES, OBSERVABLES, PROFILES, Observable
from repro.observables.wrinkled import wrinkled_observables

__all__ = ["inplane_observables", "buckling_observables", "wrinkled_observables",
           "solver_diagnostics", "OBSERVABLES", "OBSERVABLE_NAMES", "PROFILES", "Observable", "N_S",
           "TAUT_THRESHOLD", "PEAK_WINDOW", "COMPRESSED_ZONE_FRACTION", "first_crossing", "sigma2_mid",
           "zone_codes", "ZONE_SLACK", "ZONE_WRINKLED", "ZONE_TAUT"]

