"""Issue 19 pieces of the fem wrinkled solve: λ-sized ladders, coarse → fine interpolation, the counted
numeric factorizations, the negative-curvature step, and the nested solve."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from solvers.api import Resolution, Scene
from solvers.fem import newton
from solvers.fem import wrinkled as wr
from solvers.fem.fvk import FvKProblem, state_parities
from solvers.fem.linalg import SPDSolver
from solvers.fem.newton import lowest_eigenpair, minimize, negative_curvature_step
from solvers.fem.plate import graded_nodes
from solvers.fem.wrinkled.class_solve import in_plane_relaxation
from solvers.fem.wrinkled.field import WrinkledField, prolong
from solvers.fem.wrinkled.ladder import expected_wavelength, ladder_levels, plate_lines, rows_per_period
from solvers.fem.wrinkled.nested import solve_nested
from solvers.fem.wrinkled.starts import planar_state

BENCH = Scene.from_thickness(4e-5, T=0.01, nu=0.4, state="wrinkled", L=8.0)


# ------------------------------------------------------------------------------------------- ladders
def test_ladder_levels_have_the_rows_per_period_asked_and_no_more() -> None:
    lam = expected_wavelength(BENCH)
    levels = ladder_levels(BENCH, (4.7, 6.0, 10.8), x_cells_per_y=(0.25, 0.25, 0.125))
    for lev, rows, ratio in zip(levels, (4.7, 6.0, 10.8), (0.25, 0.25, 0.125)):
        assert lev.ny % 2 == 0 and lev.rows_per_period >= rows
        assert lev.rows_per_period == pytest.approx(rows_per_period(lam, lev.y))
        fewer = plate_lines(BENCH.L, 4, lev.ny - 2)[1]  # the next coarser even count falls short
        assert rows_per_period(lam, fewer) < rows
        assert lev.nx == 2 * int(np.ceil(lev.ny * ratio))  # anisotropic: coarser along x
    assert [lev.ny for lev in levels] == sorted(lev.ny for lev in levels)


def test_expected_wavelength_follows_the_cerda_mahadevan_scaling() -> None:
    """λ_exp ∝ (ε L̃²)^{1/4}: 16 ε doubles it, 4 L̃² … ×√2 (Part II, Eq. 1a)."""
    base = Scene(state="wrinkled", eps=1e-8, T=0.01, L=8.0)
    assert expected_wavelength(Scene(state="wrinkled", eps=16e-8, T=0.01, L=8.0)) == pytest.approx(
        2 * expected_wavelength(base), rel=1e-12)
    assert expected_wavelength(Scene(state="wrinkled", eps=1e-8, T=0.01, L=16.0)) == pytest.approx(
        np.sqrt(2) * expected_wavelength(base), rel=1e-12)
    # the benchmark scene's measured λ (0.0517, RESULTS_wrinkled_fem §10) within 5 %
    assert expected_wavelength(BENCH) == pytest.approx(0.0517, rel=0.05)


def test_ladder_rejects_bad_rows() -> None:
    with pytest.raises(ValueError, match="rows"):
        ladder_levels(BENCH, (0.0, 10.8))
    with pytest.raises(ValueError, match="x_cells_per_y"):
        ladder_levels(BENCH, (6.0, 10.8), x_cells_per_y=(0.25,))
    with pytest.raises(ValueError, match="ny"):
        plate_lines(8.0, 4, 7)


def test_plate_lines_reproduce_the_tier_meshes() -> None:
    for lev in (-2, 0):
        x, y = wr.wrinkle_nodes(8.0, Resolution("ci", lev))
        x2, y2 = plate_lines(8.0, (x.size - 1) // 2, y.size - 1)
        assert np.array_equal(x, x2) and np.array_equal(y, y2)


# -------------------------------------------------------------------------------- interpolation
def _values(raw: dict, mesh: tuple, pts: tuple) -> np.ndarray:
    f = WrinkledField(mesh[0], mesh[1], raw, 0.4)
    return np.concatenate([f.derivative(k, *pts, dx, dy) for k in raw for dx in (0, 1) for dy in (0, 1)])


def test_prolong_is_exact_for_fields_of_the_coarse_space() -> None:
    """On a nested fine mesh (every coarse line kept, midpoints added) the prolonged Hermite field is the
    coarse field itself (values and first derivatives everywhere); on a non-nested mesh a bicubic
    polynomial, which both spaces contain, is reproduced exactly."""
    rng = np.random.default_rng(0)
    coarse = plate_lines(8.0, 4, 6)
    mid = lambda v: np.sort(np.concatenate([v, 0.5 * (v[1:] + v[:-1])]))  # noqa: E731
    fine = (mid(coarse[0]), mid(coarse[1]))
    shape = (2 * coarse[0].size, 2 * coarse[1].size)
    raw = {f: rng.standard_normal(shape) for f in ("ux", "uy", "zeta")}
    pts = (rng.uniform(-4, 4, 200), rng.uniform(-0.5, 0.5, 200))
    a, b = _values(raw, coarse, pts), _values(prolong(raw, coarse, fine), fine, pts)
    assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()
    # bicubic p(x) r(y) on a non-nested mesh
    other = plate_lines(8.0, 5, 10)
    px, py = np.poly1d([0.01, -0.1, 0.3, 1.0]), np.poly1d([2.0, 0.5, -1.0, 0.2])

    def hermite(mesh: tuple) -> np.ndarray:
        X, Y = mesh
        C = np.zeros((2 * X.size, 2 * Y.size))
        for a_, dpx in ((0, px), (1, px.deriv())):
            for b_, dpy in ((0, py), (1, py.deriv())):
                C[a_::2, b_::2] = np.outer(dpx(X), dpy(Y))
        return C

    raw = {"zeta": hermite(coarse)}
    out = prolong(raw, coarse, other)["zeta"]
    assert np.abs(out - hermite(other)).max() <= 1e-12 * np.abs(out).max()


# ------------------------------------------------------------------------------ factorizations
MESH = (graded_nodes(-4.0, 4.0, 12, grading=1.5), graded_nodes(-0.5, 0.5, 24))


class CountingSolver(SPDSolver):
    """An independent count of the factorizations (successful, failed)."""

    def __init__(self) -> None:
        super().__init__()
        self.ok = self.bad = 0

    def factor(self, K):  # type: ignore[override]
        f = super().factor(K)
        self.ok += f is not None
        self.bad += f is None
        return f


def _problem(eps: float) -> FvKProblem:
    scene = Scene(state="wrinkled", eps=eps)
    return FvKProblem(*MESH, nu=0.4, T=0.01, B=scene.bending_modulus, parities=state_parities(1, 1))


def test_one_successful_factorization_per_step_and_the_failed_ones_counted() -> None:
    # above threshold (convex near the planar state): exactly one factorization per Newton step + the last
    p = _problem(1e-4)
    solver = CountingSolver()
    q0 = planar_state(p, SPDSolver())
    q0[p.slices["zeta"]] = 1e-3
    r = minimize(p, q0, 1.0 / np.sqrt(p.reference_diagonal()), energy_scale=1e-3, solver=solver)
    assert r.converged and r.iterations >= 2
    assert r.factorizations == solver.ok + solver.bad == r.iterations + 1 and r.failed_factorizations == 0
    # below threshold from near the planar saddle: the shifted phase fails factorizations, all counted
    p = _problem(6e-8)
    solver = CountingSolver()
    q0 = planar_state(p, SPDSolver())
    q0[p.slices["zeta"]] = 1e-4 * np.random.default_rng(1).standard_normal(q0[p.slices["zeta"]].size)
    r = minimize(p, q0, 1.0 / np.sqrt(p.reference_diagonal()), energy_scale=1e-5 * 8, solver=solver)
    assert r.converged
    assert r.failed_factorizations == solver.bad > 0
    assert r.factorizations == solver.ok + solver.bad
    assert solver.ok == r.iterations + 1  # one successful numeric factorization per step
    assert solver.analyses == 1  # one symbolic analysis for the mesh


# ---------------------------------------------------------------------------- negative curvature
def test_negative_curvature_step_leaves_a_constructed_saddle() -> None:
    """The planar state below threshold is a saddle (g = 0, Ĥ indefinite): the eigenpair from the shifted
    factor is the lowest (Ĥ − θ' I is positive definite just below θ, and θ ≤ the negative eigenvalue
    near 0 of ``wrinkled.unstable_direction``), the step along it lowers U, and shifted Newton alone does
    not move (d = −(Ĥ + μI)⁻¹ĝ = 0)."""
    p = FvKProblem(*MESH, nu=0.4, T=0.01, B=Scene(state="wrinkled", eps=6e-8).bending_modulus,
                   parities=state_parities(1, None))
    q = planar_state(p, SPDSolver())
    s = 1.0 / np.sqrt(p.reference_diagonal())
    Hs = (p.hessian(q).multiply(np.outer(s, s))).tocsc()
    solver = SPDSolver()
    eye = sp.identity(p.n, format="csc")
    mu, factor = 1e-8, None
    while factor is None:
        mu *= 10.0
        factor = solver.factor(Hs + mu * eye)
    theta, v = lowest_eigenpair(Hs, mu, factor)
    ref = wr.unstable_direction(p, q, s)
    assert ref is not None and theta < 0.0 and theta <= ref[1]
    assert np.linalg.norm(Hs @ v - theta * v) <= 1e-2 * abs(theta)
    assert solver.factor(Hs - (theta - 1e-3 * abs(theta)) * eye) is not None  # nothing below θ
    assert solver.factor(Hs - (theta + 1e-3 * abs(theta)) * eye) is None
    U0 = p.enthalpy(q)
    q1, U1, t = negative_curvature_step(p, lambda w: w, q, U0, s * v, np.abs(q / s).max())
    assert t != 0.0 and U1 < U0 and p.enthalpy(q1) == U1
    es = 1e-3
    plain = minimize(p, q, s, energy_scale=es, max_iterations=3, negative_curvature=False)
    with_nc = minimize(p, q, s, energy_scale=es, max_iterations=3, negative_curvature=True)
    assert abs(plain.energy - U0) <= 1e-14 * abs(U0)
    assert U0 - with_nc.energy > 1e3 * abs(U0 - plain.energy) + 1e-16
    assert any(h.get("nc", 0.0) != 0.0 for h in with_nc.history)
    assert newton.NEGATIVE_CURVATURE is False  # the default path is unchanged


# --------------------------------------------------------------------------------- nested solve
def test_nested_solve_records_each_level_and_polishes_on_the_finest() -> None:
    scene = Scene.from_thickness(1e-4, T=0.01, nu=0.4, state="wrinkled", L=8.0)
    sol = solve_nested(scene, Resolution("ci", 0), rows=(4.0, 6.0))
    ladder = sol.meta.extra["ladder"]
    assert len(ladder) == 2
    assert all(lv["rows_per_period"] >= r for lv, r in zip(ladder, (4.0, 6.0)))
    assert sol.meta.converged and sol.certificate.certified
    assert ladder[1]["steps"] < ladder[0]["steps"]  # the finest level polishes
    assert sol.diagnostics["ladder_1_steps"] == ladder[1]["steps"]
    assert sol.diagnostics["ny"] == ladder[1]["ny"]
    assert abs(ladder[0]["wavelength"] / expected_wavelength(scene) - 1) < 0.3
    assert ladder[1]["wavelength"] == pytest.approx(sol.branches[0].wavelength, rel=1e-12)


def test_in_plane_relaxation_of_a_prolonged_state_is_exact() -> None:
    """The prolonged state's u is replaced by the exact minimizer at its ζ (U is quadratic in u there):
    ∇_u U = 0 after, and U does not rise."""
    coarse, fine = plate_lines(8.0, 4, 8), plate_lines(8.0, 6, 14)
    kw = dict(nu=0.4, T=0.01, B=1e-8, parities=state_parities(1, 1))
    pc, pf = FvKProblem(*coarse, **kw), FvKProblem(*fine, **kw)
    q = planar_state(pc, SPDSolver())
    q[pc.slices["zeta"]] = 1e-3 * np.random.default_rng(3).standard_normal(q[pc.slices["zeta"]].size)
    q0 = pf.from_raw(prolong(pc.raw(q), coarse, fine))
    q1 = in_plane_relaxation(pf, SPDSolver())(q0)
    su = slice(0, pf.slices["zeta"].start)
    g0, g1 = pf.gradient(q0)[su], pf.gradient(q1)[su]
    assert np.linalg.norm(g1) <= 1e-9 * np.linalg.norm(g0)
    assert pf.enthalpy(q1) < pf.enthalpy(q0)
    assert np.array_equal(q1[pf.slices["zeta"]], q0[pf.slices["zeta"]])


def test_a_coarse_wavelength_far_from_expected_reseeds_with_it(monkeypatch) -> None:
    """With the tolerance at 0 every coarse λ is 'far': the coarse level is solved again from sine<k>,
    k = round(W/(2 λ_exp)) periods, and both starts' branches compete (the lowest certified one goes on)."""
    import solvers.fem.wrinkled.nested as wn

    monkeypatch.setattr(wn, "RESEED_TOLERANCE", 0.0)
    scene = Scene.from_thickness(1e-4, T=0.01, nu=0.4, state="wrinkled", L=8.0)
    sol = solve_nested(scene, Resolution("ci", 0), rows=(4.0, 6.0))
    k = round(1.0 / (2.0 * expected_wavelength(scene)))
    assert sol.diagnostics["ladder_reseeded_k"] == k
    labels = sol.meta.extra["ladder"][0]["classes"]
    assert any(lb.startswith("threshold") for lb in labels), labels
    assert any(lb.startswith(f"sine k={k}") for lb in labels), labels
