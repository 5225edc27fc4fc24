"""Surface Evolver (Brakke; the paper's own tool) as a third, external solver.  States: ``STATE_MODULES``.

The harness writes each scene as an SE datafile (:mod:`solvers.evolver.datafile`), drives the ``evolver``
binary (Debian ``evolver-nox``, SE 2.70) with a command script (:mod:`solvers.evolver.scripts`,
:mod:`solvers.evolver.runner`) and reads the vertices back into a ``Solution``
(:mod:`solvers.evolver.fields`).  Without the binary on PATH every state raises
``api.NotSupported("evolver not on PATH")``.

SE 2.70 pitfalls, checked (tests/solvers/evolver/test_pitfalls.py):
  * ``hessian_normal`` is ON by default: Hessian moves only along the surface normal, so a flat sheet cannot
    move in-plane (ci −2 planar: U = −9.7e-6 instead of −3.93e-4, and SE's projected forces read 0).
    Every script turns it off.
  * every facet carries surface tension 1 (an area energy) unless ``tension 0``: a strained 2 × 1 sheet
    reads E = 2.440 instead of 0.331 (= its deformed area 2.110 + the elastic energy).  Every facet is
    written with ``tension 0``.
  * ``linear_elastic`` is the Green–Lagrange (Saint-Venant–Kirchhoff) energy with modulus 1 integrated over
    the reference (form-factor) area: it equals Eq. S1 to 1e-15 relative on a random 3D deformation, so it
    is compared with dmesh (same kinematics), not with small-strain fem.
  * ``linear_metric`` (eigenvalues in the lumped-area metric) is refused with an optimizing parameter
    ("ERROR 2444"): the tension-field stability threshold is converted to the Euclidean metric.
  * SE differentiates the energy with respect to an ``optimizing_parameter`` (the load-control grip) by
    central differences (error erratic in the step): the double build leaves ≈ 4e-10 … 1.6e-9 of the clamp
    force; the long-double build (``evolver-nox-ld``, same package, used for planar) ≤ 3.5e-10 on ci −2…+1
    down to T̃ = 1e-6, but 1.4e-9 at ci +2, T̃ = 1e-6 (reported not converged; solvers/evolver/runner.py).
  * stopping Newton on ΔU alone leaves the grip unconverged (U is flat in it): the loop also tests Δgrip.
  * SE reads the datafile's numbers as doubles: form factors written there prestrain each facet by
    ≈ 1e-16 (1.25e-9 of the clamp force at T̃ = 1e-6); every script recomputes them in SE from xref, yref.
  * SE's state is the vertex position and ``v_force`` lags one step: convergence is confirmed by the
    gradient recomputed from the returned displacements (solvers/evolver/fields.py, Eq. R1).
  * the flat sheet under tension is a saddle; ``hessian``/``hessian_seek`` stall near it, ``saddle``
    leaves it.

``wrinkled`` (ε > 0, :mod:`solvers.evolver.wrinkled`): the paper's SE bending model, Eq. D2 of
:mod:`solvers.evolver.datafile` (``star_perp_sq_mean_curvature`` modulus 2B, ``star_gauss_curvature``
modulus −(1−ν)B on interior vertices; normalization from SE's manual, checked on a cylinder and a sphere
cap, tests/solvers/evolver/test_bending.py), full sheet, certified by SE's eigenprobe.  Pitfalls found:
  * a vertex on a constraint is a mirror-plane vertex for SE's curvature methods (F, N projected on the
    constraint): on z = 0 at the clamp-row corners that is 0/0 (a sheet with a 1e-2 seed read
    E_b = 0.0227, not 1.9e-9); with bending every constraint is declared ``nonwall``.
  * the manual lists no Hessian for ``star_gauss_curvature``; SE 2.70 forms one, and its inertia equals that
    of a finite-difference Hessian of the angle-deficit energy (test_bending.py).
Measured on ci −1 and −2 (tests/solvers/evolver/test_wrinkled.py: λ and the energy gain within 5 % of
dmesh's on the same mesh).  NOT registered in ``STATE_MODULES``: on ci 0, the bottom of the harness's
ladder (ci 0 … +2), a solve from the sine seed (then with ``hessian_seek`` in every round) ran out of a
420 s limit after 181 rounds (killed, nothing returned; dmesh certifies ci 0 with λ = 0.139 W); continued
from the ci −1 minimum (``start_from``) with plain Newton steps where the Hessian is positive definite it
converged and was certified in 48 rounds: gain U_plane − U = 3.71e-9 (dmesh 3.83e-9), a 6-half-wave
pattern, λ = 0.1368 W (dmesh's lowest: 7 half-waves, λ = 0.139 W).  ``wrinkled.solve`` now continues each
level above ci −1 from the level below (``CONTINUATION_BASE``), but ci +1 and +2 are not measured and the
ci main job runs every registered solver on the whole ladder, so the harness is not given this state yet;
call :func:`solvers.evolver.wrinkled.solve` (or ``solve_wrinkled``) directly.
"""

#: ``wrinkled`` exists (solvers/evolver/wrinkled.py) but is not registered: see the module docstring.
STATE_MODULES: dict[str, str] = {"planar": "planar", "tension_field": "tension_field"}

#: SE's ``linear_elastic`` integrates the Green–Lagrange strain: it departs from linear elasticity at O(T̃).
SMALL_STRAIN = False

#: Same mesh as dmesh, so the same folding limit: the zero-bending sheet cannot fold on ci −2 and folds only
#: partly on ci −1 (measured for se: benchmarks/RESULTS_se.md), so the tension field runs on ci 0, +1, +2.
LADDER_SHIFT: dict[str, int] = {"tension_field": 2}


#: Opt-in switch: a tension-field solve on ci +2 runs past 15 min (benchmarks/RESULTS_se.md), so the
#: paper's own tool is used only when asked for, beside an ``evolver`` binary on the PATH.
OPT_IN = "RIBBON_REPRO_EVOLVER"


def unavailable() -> str:
    """Why this solver cannot run here ("" if it can): the binary, and the opt-in
    ``RIBBON_REPRO_EVOLVER=1``."""
    import os

    from solvers.evolver.runner import evolver_path

    if evolver_path("long") is None or evolver_path("double") is None:
        return "Surface Evolver not on PATH (apt-get install evolver-nox)"
    if os.environ.get(OPT_IN) != "1":
        return f"Surface Evolver is opt-in (set {OPT_IN}=1): its tension field costs ≳ 15 min per ci +2 solve"
    return ""
