"""Discrete triangulated-mesh energy minimizer (Surface Evolver style).  States: ``STATE_MODULES``."""

STATE_MODULES: dict[str, str] = {"planar": "planar"}
