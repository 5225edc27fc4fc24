"""The wrinkled cross-check of the two solvers (``studies.wrinkled_cross_check``) on synthetic rows with
known answers: the GCI error per solver, the under-resolved rule, the agreement verdict."""

from __future__ import annotations

import pandas as pd
import pytest

from repro.fit import richardson
from repro.studies import FVK_T_POWER, as_small_strain_twin, with_energy_over_tft, wrinkled_cross_check


def _rows(solver: str, levels: list[int], lams: list[float], status: list[str]) -> list[dict]:
    return [{"solver": solver, "state": "wrinkled", "L": 4.0, "T": 0.01, "eps": 2e-7, "start": "default",
             "level": lv, "status": st, "converged": True, "wrinkle_wavelength": lam}
            for lv, lam, st in zip(levels, lams, status)]


def _lambda_row(obs: pd.DataFrame) -> pd.Series:
    t = wrinkled_cross_check(obs)
    return t[t.observable.str.startswith("λ")].iloc[0]


def test_both_resolved_agree_within_their_errors():
    fem = _rows("fem", [-1, 0, 1], [0.170, 0.162, 0.160], ["ok"] * 3)
    dm = _rows("dmesh", [0, 1, 2], [0.150, 0.158, 0.1605], ["ok"] * 3)
    r = _lambda_row(pd.DataFrame(fem + dm))
    err, _, _ = richardson([0.170, 0.162, 0.160])
    assert r["fem"] == f"0.16 ± {err:.2g} (levels -1/0/1)"
    assert r["agreement"].startswith("agree")


def test_a_coarse_unresolved_level_gives_the_two_level_error_and_a_disagreement_is_said():
    fem = _rows("fem", [-1, 0, 1], [0.170, 0.162, 0.1610], ["ok"] * 3)
    dm = _rows("dmesh", [0, 1, 2], [0.100, 0.1400, 0.1402], ["under-resolved", "ok", "ok"])
    r = _lambda_row(pd.DataFrame(fem + dm))
    err, order, _ = richardson([0.1400, 0.1402])  # the finest two, no order
    assert err == pytest.approx(1.25 * 2e-4) and order != order
    assert r["dmesh"] == f"0.1402 ± {err:.2g} (levels 0/1/2)"
    assert r["agreement"].startswith("DISAGREE")


def test_an_unresolved_finest_level_is_judged_as_indicative_an_unconverged_one_not_at_all():
    fem = _rows("fem", [-1, 0, 1], [0.170, 0.162, 0.160], ["ok"] * 3)
    dm = _rows("dmesh", [0, 1], [0.15, 0.158], ["under-resolved", "under-resolved"])
    for r_ in dm:
        r_["rows_per_wavelength"] = 18.0
    r = _lambda_row(pd.DataFrame(fem + dm))
    assert r["dmesh"] == f"0.158 ± {1.25 * 0.008:.2g} (levels 0/1), under-resolved: 2λ/h = 18"
    assert r["agreement"].startswith("agree") and "indicative: dmesh under-resolved" in r["agreement"]
    dm[-1]["converged"] = False
    r = _lambda_row(pd.DataFrame(fem + dm))
    assert "not converged on its finest level" in r["dmesh"]
    assert r["agreement"] == "not judged: dmesh not converged on its finest level"


def test_resolution_study_shows_unresolved_wrinkled_levels_with_the_two_level_error():
    from repro.studies import DEFAULT_SCENE, resolution_study

    sc = DEFAULT_SCENE.replace(state="wrinkled", eps=2e-7)
    rows = [{"solver": "fem", "state": "wrinkled", "L": sc.L, "nu": sc.nu, "T": sc.T, "eps": sc.eps,
             "loading": sc.loading, "clamp": sc.clamp, "start": "default", "level": lv, "status": st,
             "wrinkle_wavelength": lam, "n_triangles": 100 * 4 ** (lv + 2), "wall_time": 1.0}
            for lv, st, lam in [(-2, "under-resolved", 0.07), (-1, "ok", 0.0804), (0, "ok", 0.0806)]]
    r = resolution_study(pd.DataFrame(rows), "wrinkled", ("wrinkle_wavelength",), scene=sc).iloc[0]
    assert r["values"] == "0.07 → 0.0804 → 0.0806"
    assert r["observed order"] == "none (a coarse level under-resolved)"
    assert float(r["est. error of finest"]) == pytest.approx(1.25 * 2e-4, rel=1e-2)


def test_u_minus_tft_pairs_each_wrinkled_level_with_the_tension_field_row_of_its_solver_and_level():
    from repro.studies import with_energy_over_tft

    def state_rows(solver: str, state: str, levels: list[int], Us: list[float]) -> list[dict]:
        return [{"solver": solver, "state": state, "L": 4.0, "nu": 0.4, "T": 0.01, "eps": 2e-7 if
                 state == "wrinkled" else 0.0, "loading": "load", "clamp": "clamped", "start": "default",
                 "level": lv, "status": "ok", "converged": True, "U": U, "wrinkle_wavelength": 0.1}
                for lv, U in zip(levels, Us)]

    rows = (state_rows("fem", "wrinkled", [-1, 0, 1], [-1.0, -1.1, -1.12])
            + state_rows("fem", "tension_field", [-1, 0, 1], [-1.5, -1.4, -1.38])
            + state_rows("dmesh", "wrinkled", [0, 1, 2], [-2.0, -2.1, -2.12])
            + state_rows("dmesh", "tension_field", [1, 2], [-2.4, -2.38]))
    w = with_energy_over_tft(pd.DataFrame(rows))
    fem = w[w.solver == "fem"].sort_values("level").U_minus_tft.tolist()
    assert fem == pytest.approx([0.5, 0.3, 0.26])
    dm = w[w.solver == "dmesh"].sort_values("level").U_minus_tft.tolist()
    assert dm[0] != dm[0] and dm[1:] == pytest.approx([0.3, 0.26])  # no TFT row at level 0: NaN
    t = wrinkled_cross_check(pd.DataFrame(rows))
    r = t[t.observable.str.startswith("U − U_TFT")].iloc[0]
    err_fem, _, _ = richardson([-1.0 + 1.5, -1.1 + 1.4, -1.12 + 1.38])  # as computed
    err_dm, _, _ = richardson([-2.1 + 2.4, -2.12 + 2.38])
    assert r["fem"] == f"0.26 ± {err_fem:.2g} (levels -1/0/1)"
    assert r["dmesh"] == f"0.26 ± {err_dm:.2g} (levels 1/2)"  # the level without a TFT row left out
    # without any tension-field row the observable is not shown
    t = wrinkled_cross_check(pd.DataFrame([r_ for r_ in rows if r_["state"] == "wrinkled"]))
    assert not t.observable.str.startswith("U − U_TFT").any()


def _fem_rows(T: float) -> pd.DataFrame:
    """fem's wrinkled and tension-field rows (the harness's observables) at T̃ on a tiny mesh."""
    from repro.states import observe
    from solvers import get_solver
    from solvers.api import Resolution, Scene

    rows = []
    for state, extra in (("wrinkled", {"eps": 4e-7}), ("tension_field", {})):
        scene = Scene(state=state, T=T, L=4.0, **extra)
        sol = get_solver("fem").solve(scene, Resolution("ci", -2))
        scalars, _ = observe(sol)
        rows.append({"solver": "fem", "state": state, "L": 4.0, "nu": 0.4, "T": T, "eps": scene.eps,
                     "loading": "load", "clamp": "clamped", "level": -2, "status": "ok", "start": "default",
                     "converged": sol.meta.converged, **scalars})
    return pd.DataFrame(rows)


def test_small_strain_twin_restates_an_fvk_solution_exactly():
    """FvK is homogeneous in T̃ at fixed ε, so fem (exactly FvK) solved at T̃·1e-4 and restated at T̃ by
    ``as_small_strain_twin`` gives fem's own values at T̃: the powers of FVK_T_POWER are the right ones."""
    at_T, at_fT = _fem_rows(0.01), _fem_rows(1e-6)
    twin = as_small_strain_twin(at_fT, 0.01, 1e-4)
    assert len(twin) == 2 and (twin["T"] == 0.01).all() and (twin["T_solved"] == 1e-6).all()
    a, b = with_energy_over_tft(at_T), with_energy_over_tft(twin)
    for name in [*FVK_T_POWER, "U_minus_tft"]:
        if name in a:
            assert float(b[name].iloc[0]) == pytest.approx(float(a[name].iloc[0]), rel=1e-9, abs=1e-18), name
    assert as_small_strain_twin(at_T, 0.01, 1e-4).empty  # rows at T̃ itself are not twins
