"""Discrete triangulated-mesh energy minimizer (Surface Evolver style).  States: ``STATE_MODULES``."""

STATE_MODULES: dict[str, str] = {"planar": "planar", "buckling": "buckling", "tension_field": "tension_field"}

#: The discrete energy integrates the Green–Lagrange strain (geometrically nonlinear, like Surface
#: Evolver's ``linear_elastic``): it departs from small-strain elasticity at O(T̃).
SMALL_STRAIN = False
