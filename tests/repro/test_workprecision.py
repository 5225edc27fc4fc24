"""Work–precision rows (``repro.workprecision``) from stored ladders: the Richardson series of a resolved
state, and the wrinkled state's honest cases — a coarse level under-resolved (no order, errors against the
finest level) and a finest level under-resolved (no error at all)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from repro.execute import SCENE_COLUMNS, UNDER_RESOLVED
from repro.plan import Job
from repro.results import Store
from repro.states import STATES, reference_scene
from repro.workprecision import series, time_to, work_precision
from repro.versions import code_versions
from solvers.api import Resolution

TIER = "ci"


def _put(store: Store, version: dict[str, str], solver: str, scene, level: int, status: str = "ok",
         wall: float = 1.0, **values: float) -> None:
    job = Job(solver, scene, Resolution(TIER, level))
    row = {k: getattr(scene, k) for k in SCENE_COLUMNS}
    row.update(key=job.key(version[solver]), code_version=version[solver], solver=solver, tier=TIER,
               level=level, n_triangles=job.resolution.n_triangles(scene.L), n_dofs=10, status=status,
               iterations=1, residual=0.0, wall_time=wall, message="", **{"converged": True, **values})
    store.put(row)


@pytest.fixture()
def store(tmp_path: Path) -> tuple[Store, dict[str, str]]:
    return Store(tmp_path / TIER), code_versions(("fem", "dmesh"))


def test_wrinkled_is_a_series_of_both_solvers() -> None:
    chosen = series(("fem", "dmesh"))
    assert ("fem", "wrinkled") in chosen and ("dmesh", "wrinkled") in chosen


def test_a_resolved_ladder_gets_the_richardson_reference(store) -> None:
    st, ver = store
    sc = STATES["planar"].default_scene(TIER)
    for lv in STATES["planar"].bench_levels:  # x* = 0.6 + 0.01·4^(−lv): second order in h
        _put(st, ver, "fem", sc, lv, x_star_mid=0.6 + 0.01 * 4.0 ** (-lv), x_max_mid=0.8,
             peak_compression_mid=0.007, U=-4e-4)
    df = work_precision(st, TIER, ("fem",), only="fem-planar", quiet=True)
    g = df[df.observable == "x_star_mid"].sort_values("level")
    assert set(g.reference_kind) == {"richardson"}
    assert g.observed_order.iloc[0] == pytest.approx(2.0)
    assert g.reference.iloc[0] == pytest.approx(0.6, rel=1e-12)
    assert g.rel_error.iloc[-1] == pytest.approx(0.01 / 4 / 0.6, rel=1e-9)


def test_wrinkled_ladders_say_what_is_under_resolved(store) -> None:
    st, ver = store
    w = STATES["wrinkled"]
    sc = w.default_scene(TIER)
    tft = reference_scene(sc, "tension_field")
    levels = w.bench_levels
    lam = {-2: 0.16, -1: 0.13, 0: 0.12}
    for lv in levels:
        # fem resolves λ on its finest level only; dmesh on none
        _put(st, ver, "fem", sc, lv, "ok" if lv == levels[-1] else UNDER_RESOLVED, wall=2.0,
             wrinkle_wavelength=lam[lv], wrinkle_amplitude=1e-3, U=-1.0 - 0.01 * lv, rows_per_wavelength=16.0)
        _put(st, ver, "fem", tft, lv, wall=0.5, U=-1.2, converged=lv != levels[-1])
        _put(st, ver, "dmesh", sc, lv, UNDER_RESOLVED, wrinkle_wavelength=lam[lv], wrinkle_amplitude=1e-3,
             U=-1.0, rows_per_wavelength=3.5 * 2.0**lv)
        _put(st, ver, "dmesh", tft, lv, U=-1.1)
    df = work_precision(st, TIER, ("fem", "dmesh"), only="wrinkled", quiet=True)
    assert set(df.observable) == set(w.headline)
    fem = df[(df.solver == "fem") & (df.observable == "wrinkle_wavelength")].sort_values("level")
    assert set(fem.reference_kind) == {"finest"} and fem.observed_order.isna().all()
    assert fem.reference.iloc[-1] == lam[0]
    assert fem.rel_error.iloc[1] == pytest.approx(abs(0.13 - 0.12) / 0.12)
    gap = df[(df.solver == "fem") & (df.observable == "U_minus_tft")].sort_values("level")
    assert list(gap.value) == pytest.approx([-1.0 - 0.01 * lv + 1.2 for lv in levels])
    assert list(gap.wall_time) == pytest.approx([2.5] * 3)  # both solves it needs
    assert list(gap.converged) == [True, True, False]  # its finest tension-field solve did not converge
    dm = df[df.solver == "dmesh"]
    assert set(dm.reference_kind) == {"none"} and dm.rel_error.isna().all()
    tt = time_to(df, 1e-2).set_index(["solver", "observable"])["time to 0.01"]
    why = tt[("dmesh", "wrinkle_wavelength")]
    assert why.startswith("not measurable: its finest level is under-resolved") and "3.5 rows" in why
    assert "against the finest level" in tt[("fem", "wrinkle_wavelength")]
    assert not math.isnan(fem.rel_error.iloc[0])


@pytest.mark.parametrize("solver", ["fem", "dmesh"])
def test_the_wrinkled_series_reuses_the_claims_solves(solver) -> None:
    """The ci main job runs the claims before ``bench``: every wrinkled work–precision job (the default
    scene's ladder and its tension-field pairs) is one of their solves, so the series costs no solve."""
    from repro.claims import CLAIMS
    from repro.plan import jobs_for
    from repro.workprecision import LEVELS, _jobs

    bench = set(_jobs(solver, STATES["wrinkled"], TIER, LEVELS["wrinkled"]))
    assert len(bench) == 6 and bench <= set(jobs_for(CLAIMS, [solver], TIER))
