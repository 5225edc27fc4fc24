"""Smoke test of ``paper_figures``: every figure's ``main`` on a small fixture store (no solves).

The fixture (``build_fixture_store``) writes, through ``Store.put``, one synthetic observation per job
that the claims plan (``repro.plan.jobs_for``) on the ``ci`` tier: analytic, plausible values with the
paper's scaling laws (λ ∝ ε^(1/4), U − U_TFT ∝ ε^(1/3), …) and a second-order discretization error
over the ladder, and the profiles each state stores (σ_yy, Δ̃, ζ(0, y), the ζ grid, the zones, the
mode).  Its ``claims.csv`` is evaluated from those rows by ``repro.evaluate`` and ``repro.agreement``, so
figures and the report see the tables a real run writes.
"""

from __future__ import annotations

import functools
import math
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import paper_figures
from repro.agreement import with_agreement
from repro.claims import CLAIMS
from repro.evaluate import evaluate
from repro.execute import SCENE_COLUMNS
from repro.observables.registry import OBSERVABLE_NAMES
from repro.plan import Job, jobs_for
from repro.results import Store
from repro.scenes import EPS_C_PAPER
from repro.states import STATES
from solvers.api import Resolution, Scene

pytest.importorskip("matplotlib")

VERSION = "fixture"
TIER = "ci"


def _err(level: int, solver: str) -> float:
    """A second-order discretization error: 1 % (fem) or 2 % (dmesh) on level 0, ×4 per coarser level."""
    return (0.01 if solver == "fem" else 0.02) * 4.0 ** (-level)


def _planar(sc: Scene) -> dict[str, float]:
    nuT = sc.nu * sc.T
    return {
        "peak_compression_mid": 0.0076,
        "peak_compression_avg": 0.0042,
        "x_star_mid": 0.45,
        "x_max_mid": 0.2,
        "d_mid": 0.25,
        "x_star_avg": 0.5,
        "x_max_avg": 0.22,
        "d_avg": 0.28,
        "delta_center": nuT,
        "U": -0.5 * sc.T**2 * sc.L,
        "min_principal_over_T": -0.0076,
        "taut_fraction": 0.8,
        "wrinkled_fraction": 0.2,
        "slack_fraction": 0.0,
        "realized_tension_over_T": 1.0,
    }


def _tft(sc: Scene) -> dict[str, float]:
    p = _planar(sc)
    nuT = sc.nu * sc.T
    delta = 1.3 * nuT
    phi2 = delta - nuT
    p.update(
        x_star_mid=0.35,
        x_max_mid=0.35,
        d_mid=0.0,
        peak_compression_mid=0.0,
        peak_compression_avg=0.0,
        delta_center=delta,
        U_plane=p["U"],
        U=p["U"] * 1.02,
        energy_gain=-0.02 * p["U"],
        energy_gain_fraction=0.02,
        phi2_direct_center=phi2 * 1.01,
        phi2_center=phi2 * 1.01,
        phi_center=math.sqrt(phi2 * 1.01),
        slaving_mismatch=0.01,
        strain_gap_over_nuT=0.99,
        phi2_foot_exponent=1.02,
        phiprime2_exponent=-0.97,
        min_principal_over_T=0.0,
    )
    return p


def _wrinkled(sc: Scene) -> dict[str, float]:
    e = sc.eps / EPS_C_PAPER
    t = _tft(sc.replace(state="tension_field", eps=0.0))
    lam = 0.15 * e**0.25 * (sc.L / 8.0) ** 0.3
    ratio = 0.6 * math.sqrt(t["phi2_center"]) * (sc.T / 0.01) ** 0.06
    p = dict(t)
    p.update(
        peak_compression_mid=0.0076 * e**0.25,
        peak_compression_avg=0.0042 * e**0.25,
        d_mid=0.25 * e ** (1 / 9),
        d_avg=0.28 * e ** (1 / 9),
        x_star_mid=t["x_star_mid"] + 0.1 * e ** (1 / 3),
        U=t["U"] + 0.001 * abs(t["U_plane"]) * e ** (1 / 3),
        phi2_center=t["phi2_center"] * (1 + 0.1 * e**0.5),
        wrinkle_wavelength=lam,
        wrinkle_wavelength_spectral=lam * 1.01,
        amplitude_ratio=ratio,
        wrinkle_amplitude=ratio * lam,
        wrinkle_count=float(round(2.0 / lam)),
        wrinkle_half_width_fraction=0.5,
        wrinkle_length_fraction=0.9,
        residual_stress_center_over_T=-1e-4,
        residual_stress_times_lambda2_over_B=3.0,
        rows_per_wavelength=12.0,
    )
    p["energy_gain"] = p["U_plane"] - p["U"]
    return p


def _buckling(sc: Scene) -> dict[str, float]:
    eps_c = 1e-6 * (1 + 0.12 * math.exp(-(sc.L - 4.0)))
    return {
        "eps_c": eps_c,
        "eps_c2": 0.9 * eps_c,
        "mode_gap": 0.1,
        "t_over_W_c": math.sqrt(12 * (1 - sc.nu**2) * eps_c * sc.T),
        "mode_peak_distance": 0.4,
        "mode_wavelength": 0.15,
        "mode_half_wavelength": 0.075,
        "mode_wavelength_spectral": 0.15,
        "mode_in_compressed_fraction": 0.83,
    }


_VALUES = {"planar": _planar, "tension_field": _tft, "wrinkled": _wrinkled, "buckling": _buckling}


def _profiles(sc: Scene, v: dict[str, float]) -> dict[str, np.ndarray]:
    s = np.linspace(0.0, sc.L / 2, 201)
    if sc.state == "buckling":
        x, y = np.linspace(-sc.L / 2, sc.L / 2, 401), np.linspace(-0.5, 0.5, 201)
        return {
            "mode_x": x,
            "mode_centerline": np.exp(-((np.abs(x) - sc.L / 2 + 0.5) ** 2) * 8),
            "mode_y": y,
            "mode_transverse": np.cos(2 * np.pi * y / 0.15) * np.exp(-((y / 0.3) ** 2)),
        }
    comp = v["peak_compression_mid"]
    syy = 0.05 * np.exp(-6 * s) - comp * np.exp(-(((s - 0.45) / 0.3) ** 2)) * (s > 0.2)
    delta = v["delta_center"] * (1 - np.exp(-3 * s))
    prof = {
        "s": s,
        "sigma_yy_mid": syy,
        "sigma_yy_avg": 0.6 * syy,
        "delta": delta,
        "phi2_slaving": delta - sc.nu * sc.T,
    }
    if sc.state == "tension_field":
        X, Y = np.meshgrid(np.linspace(-sc.L / 2, sc.L / 2, 161), np.linspace(-0.5, 0.5, 21))
        prof["zone_grid"] = np.where(np.abs(X) > sc.L / 2 - 0.35, 2, 1).astype(np.int8)
        prof["zone_grid_extent"] = np.array([-sc.L / 2, sc.L / 2, -0.5, 0.5])
        prof["solver_phi2_direct_x"] = np.linspace(0, sc.L / 2, 20)
        prof["solver_phi2_direct"] = np.interp(
            sc.L / 2 - prof["solver_phi2_direct_x"], s, prof["phi2_slaving"]
        )
    if sc.state == "wrinkled":
        lam, amp = v["wrinkle_wavelength"], v["wrinkle_amplitude"]
        y = np.linspace(-0.5, 0.5, 401)
        g = np.exp(-((y / 0.3) ** 4))
        xs, ys = np.linspace(-sc.L / 2, sc.L / 2, 161), np.linspace(-0.5, 0.5, 41)
        b = np.clip((sc.L / 2 - np.abs(xs)) / 0.6, 0, 1)
        X, Yg = np.meshgrid(b, ys, indexing="ij")
        _, Y2 = np.meshgrid(xs, ys, indexing="ij")
        grid = amp * X * np.cos(np.pi * Y2 / lam) * np.exp(-((Y2 / 0.3) ** 4))
        prof.update(
            zeta_center_y=y,
            zeta_center=amp * np.cos(np.pi * y / lam) * g,
            envelope_x=xs,
            envelope=np.abs(grid).max(axis=1),
            zeta_grid=grid.astype(np.float32),
            zeta_grid_extent=np.array([-sc.L / 2, sc.L / 2, -0.5, 0.5]),
        )
        e = sc.eps / EPS_C_PAPER
        prof["sigma_yy_mid"] = syy * (0.3 + e**0.25)
        prof["delta"] = delta + 1e-4 * e**0.5 * np.exp(-s)
    return prof


def _row(job: Job) -> tuple[dict, dict]:
    sc, lv = job.scene, job.resolution.level
    v = _VALUES[sc.state](sc)
    ge = 1.0 + 6.0 * sc.T if job.solver == "dmesh" else 1.0  # an O(T̃) Green–Lagrange departure
    f = (1.0 + _err(lv, job.solver)) * ge
    prof = _profiles(sc, v)
    row = {name: math.nan for name in OBSERVABLE_NAMES}
    row.update({k: (val * f if k not in ("wrinkle_count",) else val) for k, val in v.items()})
    row["delta_center_over_T"] = row["delta_center"] / sc.T
    row["delta_center_over_nuT"] = row["delta_center"] / (sc.nu * sc.T)
    row["phi2_slaving_center"] = row["delta_center"] - sc.nu * sc.T
    row["U_over_T2"] = row["U"] / sc.T**2
    row.update({k: getattr(sc, k) for k in SCENE_COLUMNS})
    row.update(
        solver=job.solver,
        tier=TIER,
        level=lv,
        n_triangles=job.resolution.n_triangles(sc.L),
        status="ok",
        converged=True,
        iterations=3,
        residual=1e-12,
        n_dofs=100,
        wall_time=0.5 * 4.0**lv,
        message="fixture",
        key=job.key(VERSION),
        code_version=VERSION,
    )
    return row, prof


def build_fixture_store(
    root: Path,
    states: tuple[str, ...] = tuple(STATES),
    with_claims: bool = True,
) -> Store:
    """A ``ci`` store under ``root/ci`` holding synthetic rows for every planned job of ``states``
    (both solvers), and (``with_claims``) the claims evaluated from them, with agreement."""
    store = Store(Path(root) / TIER)
    for job in jobs_for(CLAIMS, ("fem", "dmesh"), TIER):
        if job.scene.state in states:
            store.put(*_row(job))
    if with_claims:
        recs = []
        for c in CLAIMS:
            res = [evaluate(c, s, store, TIER, version=VERSION) for s in c.solvers]
            res = with_agreement(res, per_solver_fit=c.fit == "mesh_variation")
            recs += [r.record() for r in res]
        store.write_claims(pd.DataFrame(recs))
        store.write_table(
            "work_precision",
            pd.DataFrame([
                {
                    "solver": s,
                    "state": "planar",
                    "observable": "x_star_mid",
                    "level": lv,
                    "wall_time": 0.1 * 4.0**lv,
                    "n_triangles": 10_000 * 4**lv,
                    "n_dofs": 20_000 * 4**lv,
                    "value": 0.45,
                    "reference": 0.45,
                    "observed_order": 2.0,
                    "rel_error": 0.01 * 4.0 ** (-lv),
                    "converged": True,
                    "code_version": VERSION,
                }
                for s in ("fem", "dmesh")
                for lv in (-2, -1, 0)
            ] + _wrinkled_work_precision()),
        )
    return store


def _wrinkled_work_precision() -> list[dict]:
    """Wrinkled work–precision rows as ``repro.workprecision`` writes them on ci: fem's coarse levels
    under-resolved (errors against its finest level), dmesh's finest too (no error measurable)."""
    out = []
    for s, kind in (("fem", "finest"), ("dmesh", "none")):
        for lv in (-2, -1, 0):
            out.append({"solver": s, "state": "wrinkled", "observable": "wrinkle_wavelength", "level": lv,
                        "wall_time": 2.0 * 4.0**lv, "n_triangles": 10_000 * 4**lv, "n_dofs": 60_000 * 4**lv,
                        "value": 0.1 * (1 + 0.02 * 4.0 ** (-lv)), "observed_order": math.nan,
                        "reference": 0.102 if kind == "finest" else math.nan,
                        "rel_error": 0.02 * (4.0 ** (-lv) - 1) if kind == "finest" else math.nan,
                        "converged": True, "reference_kind": kind,
                        "status": "ok" if kind == "finest" and lv == 0 else "under-resolved",
                        "code_version": VERSION})
    return out


@functools.lru_cache(maxsize=1)
def shared_fixture_store() -> Store:
    """One full fixture store per test session (read only: the figure and report tests share it)."""
    return build_fixture_store(Path(tempfile.mkdtemp(prefix="ribbon-fixture-")))


@pytest.fixture(scope="module")
def full_store() -> Store:
    return shared_fixture_store()


def test_the_fixture_has_values_for_every_state() -> None:
    assert set(_VALUES) == set(STATES)


def test_figures_listed_explicitly() -> None:
    names = [m.__name__.rsplit(".", 1)[-1] for m in paper_figures.FIGURES]
    assert len(names) == len(set(names)) and "fig_planar_profiles" in names and "fig_wrinkled_sheet" in names
    known = {c.id for c in CLAIMS}
    for m in paper_figures.FIGURES:
        assert callable(m.main) and isinstance(m.CAPTION, str) and m.CAPTION
        assert set(m.CLAIMS) <= known, f"{m.__name__}: unknown claim ids {set(m.CLAIMS) - known}"


@pytest.mark.parametrize("mod", paper_figures.FIGURES, ids=lambda m: m.__name__.rsplit(".", 1)[-1])
def test_every_figure_is_drawn_from_a_full_store(mod, full_store: Store, tmp_path: Path) -> None:
    path = mod.main(full_store, tmp_path)
    assert path is not None and path.exists() and path.stat().st_size > 5000


@pytest.mark.parametrize("mod", paper_figures.FIGURES, ids=lambda m: m.__name__.rsplit(".", 1)[-1])
def test_every_figure_skips_an_empty_store(mod, tmp_path: Path) -> None:
    assert mod.main(Store(tmp_path / TIER), tmp_path / "out") is None


def test_wrinkled_figures_skip_without_wrinkled_rows(tmp_path: Path) -> None:
    store = build_fixture_store(tmp_path, states=("planar",), with_claims=False)
    for mod in paper_figures.FIGURES:
        path = mod.main(store, tmp_path / "out")
        name = mod.__name__.rsplit(".", 1)[-1]
        if name == "fig_planar_profiles":
            assert path is not None and path.exists()
        else:
            assert path is None, f"{name} drew a figure without its data"


def test_fit_plots(full_store: Store, tmp_path: Path) -> None:
    from paper_figures import fits

    claims = full_store.claims()
    made = {cid: fits.fit_plot(full_store, cid, tmp_path) for cid in claims.claim.unique()}
    for cid in (
        "wrinkle_wavelength_eps",
        "wrinkle_subdominant_energy",
        "wrinkle_amplitude_ratio_eps_independent",
        "threshold_tension_scaling",
        "wrinkle_stress_to_tft",
        "wrinkle_whole_length",
    ):
        assert made[cid] is not None and made[cid].exists(), cid
    assert fits.fit_plot(Store(tmp_path / "empty" / TIER), "wrinkle_wavelength_eps", tmp_path) is None


def test_unconverged_rows_are_not_drawn() -> None:
    from paper_figures._common import scene_rows

    sc = Scene(state="planar")
    rows = pd.DataFrame([
        {
            **{k: getattr(sc, k) for k in SCENE_COLUMNS},
            "solver": "fem",
            "level": lv,
            "status": st,
            "converged": conv,
        }
        for lv, st, conv in ((-1, "ok", True), (0, "ok", False), (1, "error", False))
    ])
    assert list(scene_rows(rows, sc).level) == [-1]


def _analytic_solution(sc: Scene):
    """A Solution with analytic fields: a planar-like stress with a compressed zone near each clamp and,
    for the wrinkled state, ζ = A·b(x)·cos(πy/λ) with a transverse envelope (for the real observables)."""
    from solvers.api import Solution, SolveMeta

    T, L, lam, amp = sc.T, sc.L, 0.08, 2e-3

    def stress(x, y):
        s = L / 2 - np.abs(np.asarray(x, float))
        syy = T * (0.05 * np.exp(-6 * s) - 0.0076 * np.exp(-(((s - 0.45) / 0.3) ** 2)))
        return np.vstack([np.full_like(s, T), syy, np.zeros_like(s)])

    def disp(x, y):
        x, y = np.asarray(x, float), np.asarray(y, float)
        b = np.clip((L / 2 - np.abs(x)) / 0.6, 0, 1)
        z = amp * b * np.cos(np.pi * y / lam) * np.exp(-((y / 0.3) ** 4)) if sc.state == "wrinkled" else 0 * x
        return np.vstack([T * x, -sc.nu * T * y * 1.2, z])

    meta = SolveMeta("fake", converged=True, iterations=1, residual=0.0, n_dofs=10, wall_time=0.01)
    return Solution(sc, Resolution(TIER, 0), meta, sample_stress=stress, sample_displacement=disp,
                    energy=-0.5 * T**2 * L, realized_tension=T, reference_planar_energy=-0.51 * T**2 * L,
                    confinement=(lambda x: np.full_like(np.asarray(x, float), 0.2 * sc.nu * T))
                    if sc.state == "tension_field" else None,
                    h_across=0.005 if sc.state == "wrinkled" else None,
                    rows_needed=8.0 if sc.state == "wrinkled" else None,
                    profiles={"phi2_direct": (np.linspace(0, L / 2, 9), np.full(9, 0.2 * sc.nu * T))}
                    if sc.state == "tension_field" else {})


@pytest.mark.parametrize("state", ["planar", "tension_field", "wrinkled"])
def test_fixture_profiles_are_those_the_observables_store(state: str, tmp_path: Path) -> None:
    """The fixture writes the profile names the real observables write (so the figures read real rows),
    and the figures of a state draw from a row made by the real observables."""
    from repro.states import observe
    from repro.scenes import SCENE_SETS

    sc = SCENE_SETS["wrinkle_T_sweep"].base_for(TIER) if state == "wrinkled" else Scene(state=state)
    obs, prof = observe(_analytic_solution(sc))
    fake = _profiles(sc, _VALUES[state](sc))
    assert set(fake) <= set(prof), f"fixture profiles the observables do not store: {set(fake) - set(prof)}"
    if state != "wrinkled":
        return
    store = Store(tmp_path / TIER)
    job = Job("dmesh", sc, Resolution(TIER, 0))
    row = {**obs, **{k: getattr(sc, k) for k in SCENE_COLUMNS}}
    row.update(solver="dmesh", level=0, n_triangles=1000, status="ok", converged=True, wall_time=1.0,
               key=job.key(VERSION))
    store.put(row, prof)
    import paper_figures.fig_wrinkled_profiles as fp
    import paper_figures.fig_wrinkled_sheet as fs

    assert fs.main(store, tmp_path / "out") is not None
    assert fp.main(store, tmp_path / "out") is not None  # on ci the default ε is a point of the ε sweep


def test_error_bars_follow_the_claims_ladder_rule() -> None:
    """A figure's error bar is the claims' ``repro.fit.ladder_error``: the GCI of three resolved levels,
    only the finest two (no order) when a coarser one is stored as under-resolved."""
    import pandas as pd

    from paper_figures._common import finest_level_error
    from repro.fit import richardson

    vals = [1.30, 1.10, 1.05]
    rows = pd.DataFrame({"level": [-1, 0, 1], "lam": vals, "status": ["ok", "ok", "ok"]})
    assert finest_level_error(rows, "lam") == pytest.approx(richardson(vals)[0])
    rows["status"] = ["under-resolved", "ok", "ok"]
    assert finest_level_error(rows, "lam") == pytest.approx(richardson(vals[1:])[0])
    assert richardson(vals)[0] != pytest.approx(richardson(vals[1:])[0])
    assert math.isnan(finest_level_error(rows.tail(1), "lam"))
