"""Surface Evolver (Brakke; the paper's own tool) as a third, external solver.  States: ``STATE_MODULES``.

The harness writes each scene as an SE datafile (:mod:`solvers.se.datafile`), drives the ``evolver``
binary (Debian ``evolver-nox``, SE 2.70) with a command script (:mod:`solvers.se.scripts`,
:mod:`solvers.se.runner`) and reads the vertices back into a ``Solution`` (:mod:`solvers.se.fields`).
Without the binary on PATH every state raises ``api.NotSupported("evolver not on PATH")``.

SE 2.70 pitfalls, checked (tests/solvers/se/test_pitfalls.py):
  * ``hessian_normal`` is ON by default: Hessian moves only along the surface normal, so a flat sheet cannot
    move in-plane (ci −2 planar: U = −9.7e-6 instead of −3.93e-4, and SE's projected forces read 0).
    Every script turns it off.
  * every facet carries surface tension 1 (an area energy) unless ``tension 0``: a strained 2 × 1 sheet
    reads E = 2.440 instead of 0.331 (= its deformed area 2.110 + the elastic energy).  Every facet is
    written with ``tension 0``.
  * ``linear_elastic`` is the Green–Lagrange (Saint-Venant–Kirchhoff) energy with modulus 1 integrated over
    the reference (form-factor) area: it equals Eq. S1 to 1e-15 relative on a random 3D deformation, so it
    is compared with dmesh (same kinematics), not with small-strain fem.
"""

STATE_MODULES: dict[str, str] = {"planar": "planar"}

#: SE's ``linear_elastic`` integrates the Green–Lagrange strain: it departs from linear elasticity at O(T̃).
SMALL_STRAIN = False

LADDER_SHIFT: dict[str, int] = {}
