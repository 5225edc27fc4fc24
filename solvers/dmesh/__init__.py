"""Discrete triangulated-mesh energy minimizer (Surface Evolver style).  States: ``STATE_MODULES``."""

STATE_MODULES: dict[str, str] = {"planar": "planar", "buckling": "buckling", "tension_field": "tension_field",
                                 "wrinkled": "wrinkled"}

#: The discrete energy integrates the Green–Lagrange strain (geometrically nonlinear, like Surface
#: Evolver's ``linear_elastic``): it departs from small-strain elasticity at O(T̃).
SMALL_STRAIN = False

#: Refinement levels this solver needs above a tier's ladder to be in the asymptotic range: the
#: buckling mode's half-wave (≈ 0.075 W) spans only ~3 mesh points at ci level 0
#: (benchmarks/RESULTS_buckling_dmesh.md), so dmesh buckling runs one level finer.  The zero-bending
#: sheet cannot fold at all on ci −2 (h ≈ 0.17: the planar state is a stable discrete minimum there) and
#: folds only partly on ci −1 (energy gain 7× smaller than on ci 0, Φ²(0) 4× smaller), so its ladder is
#: ci 0, +1, +2 (benchmarks/RESULTS_tension_field_dmesh.md §1, §4: ≈ 2, 15, 100 s per solve).
#: Wrinkled: λ must be resolved by ROWS_NEEDED = 20 rows (solvers/dmesh/wrinkled/: U and A need ≈ 18–20
#: rows for 1 %, λ ≈ 9).  Measured (T̃ = 0.01, L̃ = 8): at ε/ε_c = 0.2 λ ≈ 0.16 W, i.e. 3.9, 9.0, 18.1 rows
#: on ci 0, +1, +2 (h_across = 0.0357, 0.0179, 0.0089); at ε/ε_c = 0.06 λ ≈ 0.13–0.14 W (3.6, 7.7 rows on
#: ci 0, +1).  So the ladder is ci 0, +1, +2, and even its top is flagged under-resolved below
#: ε/ε_c ≈ 0.25 (λ ∝ ε^¼).  NOTE: cost per solve (both parities, certified, continued level by level):
#: ≈ 35–60 s on ci 0, 190–380 s on ci +1, ≈ 590 s on ci +2 (benchmarks/RESULTS_wrinkled_dmesh.md §2, §5,
#: a loaded 2-core machine): the shift the resolution would need (+2) is not what a tier's time budget
#: affords, and even +2 leaves the ci sweeps (ε/ε_c ≤ 0.4) at or below ≈ 20 rows — so the wrinkled state
#: runs the tier's own ladder (no shift) and its claims are reported under-resolved (INCONCLUSIVE, never
#: PASS) wherever the finest level has fewer than ROWS_NEEDED rows; on ``standard``/``paper`` level 0 is
#: ≈ ci +1.5 / ci +3.
LADDER_SHIFT = {"buckling": 1, "tension_field": 2}
