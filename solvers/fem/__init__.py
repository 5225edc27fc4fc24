"""Finite-element solver built on scikit-fem.  States are modules named in ``STATE_MODULES``."""

STATE_MODULES: dict[str, str] = {"planar": "planar"}
