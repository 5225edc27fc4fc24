"""Finite-element solver built on scikit-fem.  States are modules named in ``STATE_MODULES``."""

STATE_MODULES: dict[str, str] = {"planar": "planar", "buckling": "buckling", "tension_field": "tension_field",
                                 "wrinkled": "wrinkled"}

#: Small-strain (linear kinematics) plane-stress and plate models throughout.
SMALL_STRAIN = True
