"""Finite-element solver built on scikit-fem.  States are modules named in ``STATE_MODULES``."""

STATE_MODULES: dict[str, str] = {"planar": "planar", "buckling": "buckling", "tension_field": "tension_field",
                                 "wrinkled": "wrinkled"}

#: NOTE: no ladder shift for ``wrinkled`` (measured, benchmarks/RESULTS_wrinkled_fem.md): the state
#: needs ``wrinkled.ROWS_NEEDED`` = 10.8 rows per period (5.4 per λ = |y⁺ − y⁻|), which ci 0 (104 rows)
#: gives for λ ≳ 0.052 (the t/W = 4e-5 scene) and ci −1 only for λ ≳ 0.10; the shift that would resolve
#: the whole ci ladder (+2) costs ≳ 20 min per scene on this machine.  Under-resolved levels are reported
#: through ``Solution.rows_needed``/``h_across`` instead (the harness's under-resolved ⇒ INCONCLUSIVE rule).

#: Small-strain (linear kinematics) plane-stress and plate models throughout.
SMALL_STRAIN = True

#: Environment variable through which the harness names a folder where this solver keeps, across
#: processes, what a later solve of the same code may reuse: the ε chain's minima on the archived tiers
#: (``wrinkled.eps_chain``; ``repro.solver_keep`` sets ``RIBBON_REPRO_KEEP_<SOLVER>``, one folder per
#: code version).
KEEP_VARIABLE = "RIBBON_REPRO_KEEP_FEM"


def release_caches() -> None:
    """Drop the FvK Hessian structures kept for reuse across solves on one mesh
    (``fvk_assembly.ElementAssembler``; up to ``CACHE_BYTES``) and the ε chain's kept minima
    (``wrinkled.eps_chain``).  NOTE: measured (issue 22): 525 MB stay resident after a wrinkled ci 0
    solve at L̃ = 8 until the next fem wrinkled mesh replaces them."""
    from solvers.fem.fvk_assembly import ElementAssembler
    from solvers.fem.wrinkled.eps_chain import clear_memo

    ElementAssembler.clear_cache()
    clear_memo()
