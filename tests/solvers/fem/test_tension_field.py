"""Tension-field (ε = 0) state of the FEM solver: known answers, theorems, and honest convergence.

* Patch tests: affine boundary data in each regime give the exact uniform relaxed stress.
* Sliding grips under load: the uniform uniaxial state σ = T x̂⊗x̂, U = −½ T̃² L̃ (closed form), and a
  contracted initial guess gives the same stress but a different displacement (non-uniqueness).
* Ribbon (coarse): converged, compression-free, U_TFT ≤ U_plane (theorem: w_relaxed ≤ w_Hooke on the
  same admissible set), enthalpy non-increasing along Newton, degree-1 homogeneity in T̃.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from skfem import Basis, ElementTriP2, ElementVector, FacetBasis, LinearForm, MeshTri, asm

from solvers.api import Resolution, Scene
from solvers.fem import relaxed
from solvers.fem.tension_field import driver as tf
from solvers.fem.mesh import TENSION_FIELD_GRADING
from solvers.fem.semismooth import ETA_SCHEDULE, SEMISMOOTH_RTOL, SemismoothResult, semismooth_newton
from solvers.fem.relaxed_problem import RelaxedProblem, hooke_solution
from solvers.fem.ribbon import relaxed_ribbon_problem
from solvers.fem.sampling import MirroredEvaluator, PointEvaluator, StructuredLocator

COARSE = Resolution("ci", -3)  # ≈ 170 triangles on L̃ = 8
CI_COARSE = Resolution("ci", -2)  # ≈ 680 triangles


def affine_patch_problem(G: np.ndarray, nu: float) -> tuple[RelaxedProblem, np.ndarray]:
    """Unit square, u = G x prescribed on the whole boundary, interior free."""
    mesh = MeshTri.init_tensor(np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    basis = Basis(mesh, ElementVector(ElementTriP2()), intorder=4)
    ix, iy = basis.split_indices()
    X = basis.doflocs
    comp = np.zeros(basis.N, dtype=int)
    comp[iy] = 1
    uex = np.where(comp == 0, G[0, 0] * X[0] + G[0, 1] * X[1], G[1, 0] * X[0] + G[1, 1] * X[1])
    bnd = np.zeros(basis.N, dtype=bool)
    bnd[basis.get_dofs().flatten()] = True
    free = np.flatnonzero(~bnd)
    P = sp.coo_matrix((np.ones(free.size), (free, np.arange(free.size))), shape=(basis.N, free.size)).tocsr()
    u0 = np.where(bnd, uex, 0.0)
    return RelaxedProblem(basis=basis, nu=nu, Y=1.0, P=P, u0=u0, f=np.zeros(free.size)), uex


@pytest.mark.parametrize(
    "G, regime",
    [
        (np.array([[0.01, 0.002], [0.001, 0.004]]), relaxed.TAUT),
        (np.array([[0.01, 0.001], [0.0, -0.01]]), relaxed.WRINKLED),
        (np.array([[-0.01, 0.0], [0.002, -0.02]]), relaxed.SLACK),
    ],
    ids=["taut", "wrinkled", "slack"],
)
def test_affine_patch(G: np.ndarray, regime: int) -> None:
    nu = 0.4
    pb, uex = affine_patch_problem(G, nu)
    gam = np.array([G[0, 0], G[1, 1], G[0, 1] + G[1, 0]])
    assert relaxed.classify(gam, nu) == regime
    # force scale: nodal forces of the affine field in the Hookean material (nonzero in every regime)
    scale = float(np.linalg.norm(pb.with_material("hooke").internal_force(uex)))
    res = semismooth_newton(pb, np.zeros(pb.f.size), force_scale=scale)
    assert res.converged, res.message
    sig = relaxed.stress(pb.strain(pb.full(res.q)), nu)
    expected = np.broadcast_to(relaxed.stress(gam, nu)[:, None, None], sig.shape)
    np.testing.assert_allclose(sig, expected, atol=1e-10)


@pytest.mark.parametrize("loading", ["load", "displacement"])
def test_sliding_uniaxial_closed_form(loading: str) -> None:
    """Sliding grips: σ = T x̂⊗x̂ everywhere; U = −½T̃²L̃ (load) or E = ½T̃²L̃ (displacement)."""
    sc = Scene(state="tension_field", clamp="sliding", loading=loading, L=4.0, T=0.01)
    sol = tf.solve_tension_field(sc, Resolution("ci", -4))
    assert sol.meta.converged
    x = np.linspace(-1.9, 1.9, 13)
    X, Yg = np.meshgrid(x, np.linspace(-0.45, 0.45, 7))
    s = sol.sample_stress(X.ravel(), Yg.ravel())
    np.testing.assert_allclose(s[0], sc.T, rtol=1e-8)
    np.testing.assert_allclose(s[1:], 0.0, atol=1e-10 * sc.T)
    expected = -0.5 * sc.T**2 * sc.L if loading == "load" else 0.5 * sc.T**2 * sc.L
    assert sol.energy == pytest.approx(expected, rel=1e-9)
    assert sol.realized_tension == pytest.approx(sc.T, rel=1e-9)


def test_sliding_minimizers_form_a_family() -> None:
    """Sliding grips: u_y → u_y − c y (any c ≥ 0) is another minimizer — same stress, same enthalpy,
    still stationary — with a different Δ̃ (the TFT displacement is not unique; the stress is)."""
    sc = Scene(state="tension_field", clamp="sliding", L=4.0, T=0.01)
    sol = tf.solve_tension_field(sc, Resolution("ci", -3))
    assert sol.meta.converged
    pb, info = relaxed_ribbon_problem(sc, tf.tension_field_grid(sc.L, Resolution("ci", -3)).mesh)
    xd, yd = pb.basis.doflocs
    q = pb.PT @ np.where(info["comp"] == 0, *sol.sample_displacement(xd, yd)[:2]) / np.asarray(
        pb.P.multiply(pb.P).sum(axis=0)).ravel()
    c = 0.5 * sc.nu * sc.T
    q2 = q + pb.PT @ np.where(info["comp"] == 1, -c * yd, 0.0)
    assert pb.enthalpy(q2) == pytest.approx(pb.enthalpy(q), rel=1e-12)
    g_scale = sc.T  # total clamp force per unit width
    assert np.linalg.norm(pb.gradient(q2)) <= 1e-9 * g_scale
    s1, s2 = (relaxed.stress(pb.strain(pb.full(v)), sc.nu) for v in (q, q2))
    np.testing.assert_allclose(s2, s1, atol=1e-12)
    ev = PointEvaluator(pb.basis)
    D1, D2 = ((ev(pb.full(v), np.zeros(2), np.array([-0.5, 0.5]))[0][1] @ [1.0, -1.0]) for v in (q, q2))
    assert D2 - D1 == pytest.approx(c, rel=1e-9)


def test_seeded_initial_guess_gives_same_stress() -> None:
    """A seeded contracted initial guess (scene.seed) converges to the same stress and enthalpy."""
    base = Scene(state="tension_field", L=4.0, T=0.01)
    a = tf.solve_tension_field(base, Resolution("ci", -3))
    b = tf.solve_tension_field(base.replace(seed=3), Resolution("ci", -3))
    assert a.meta.converged and b.meta.converged
    X, Yg = np.meshgrid(np.linspace(-1.9, 1.9, 11), np.linspace(-0.45, 0.45, 5))
    np.testing.assert_allclose(b.sample_stress(X.ravel(), Yg.ravel()), a.sample_stress(X.ravel(), Yg.ravel()),
                               atol=1e-6 * base.T)
    assert a.energy == pytest.approx(b.energy, rel=1e-9)
    print("Delta_0 planar guess", a.diagnostics["Delta_0"], "seeded guess", b.diagnostics["Delta_0"])


# ------------------------------------------------------------------ Lamé annulus (known TFT solution)
def lame_annulus(n_r: int, R_in: float = 1.0, R_out: float = 3.0, L_I: float = 2.0, T_in: float = 0.01,
                 nu: float = 0.4) -> tuple[SemismoothResult, float, float, int]:
    """Quarter annulus pulled by radial tractions T_in (inner) and T_out (outer), TFT closed form.

    Tension field (Davidovitch et al., PNAS 108, 18227 (2011), the Lamé set-up): wrinkled for
    R_in < r < L_I with σ_rr = T_in R_in / r, σ_θθ = 0; taut (Lamé) for L_I < r < R_out with
    σ_rr = A + B/r², σ_θθ = A − B/r², continuity of σ_rr and σ_θθ(L_I) = 0 giving A = T_in R_in/(2L_I),
    B = A L_I²; σ_rr(R_out) = T_out fixes T_out = T_in R_in (R_out² + L_I²)/(2 L_I R_out²) for the
    chosen L_I.  Symmetry planes u_y(x, 0) = 0, u_x(0, y) = 0.  Returns (Newton result, relative L²
    stress error, relative elastic-energy error, number of triangles); the exact energy is the
    complementary energy of the exact stress (1-D quadrature in r).
    """
    T_out = T_in * R_in * (R_out**2 + L_I**2) / (2 * L_I * R_out**2)
    r = np.linspace(R_in, R_out, n_r + 1)
    th = np.linspace(0.0, np.pi / 2, int(round(n_r * np.pi / 2)) + 1)
    Rg, Tg = np.meshgrid(r, th, indexing="ij")
    p = np.vstack([(Rg * np.cos(Tg)).ravel(), (Rg * np.sin(Tg)).ravel()])
    nr, nt = r.size - 1, th.size - 1
    idx = np.arange((nr + 1) * (nt + 1)).reshape(nr + 1, nt + 1)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(nr), np.arange(nt), indexing="ij"))
    a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
    mesh = MeshTri(p, np.hstack([np.vstack([a, b, c]), np.vstack([a, c, d])]))
    elem = ElementVector(ElementTriP2())
    basis = Basis(mesh, elem, intorder=4)
    comp = np.zeros(basis.N, dtype=int)
    comp[basis.split_indices()[1]] = 1
    X = basis.doflocs
    fixed = ((comp == 1) & (np.abs(X[1]) < 1e-12)) | ((comp == 0) & (np.abs(X[0]) < 1e-12))
    free = np.flatnonzero(~fixed)
    P = sp.coo_matrix((np.ones(free.size), (free, np.arange(free.size))), shape=(basis.N, free.size)).tocsr()

    @LinearForm
    def traction(v, w):  # radial traction: −T_in e_r on r = R_in, +T_out e_r on r = R_out
        rr = np.hypot(w.x[0], w.x[1])
        Tn = np.where(rr < 0.5 * (R_in + R_out), -T_in, T_out)
        return Tn * (w.x[0] / rr * v[0] + w.x[1] / rr * v[1])

    arcs = mesh.facets_satisfying(
        lambda x: (np.hypot(x[0], x[1]) < R_in + 0.01) | (np.hypot(x[0], x[1]) > R_out - 0.01),
        boundaries_only=True,
    )
    f_full = asm(traction, FacetBasis(mesh, elem, facets=arcs, intorder=6))
    pb = RelaxedProblem(basis=basis, nu=nu, Y=1.0, P=P, u0=np.zeros(basis.N), f=P.T @ f_full)
    res = semismooth_newton(pb, hooke_solution(pb), force_scale=float(np.linalg.norm(f_full)))
    sig = relaxed.stress(pb.strain(pb.full(res.q)), nu)
    xq = basis.mapping.F(basis.quadrature[0])
    rq = np.hypot(xq[0], xq[1])
    cq, sq = xq[0] / rq, xq[1] / rq
    A = T_in * R_in / (2 * L_I)
    B = A * L_I**2
    srr = np.where(rq < L_I, T_in * R_in / rq, A + B / rq**2)
    stt = np.where(rq < L_I, 0.0, A - B / rq**2)
    exact = np.stack([srr * cq * cq + stt * sq * sq, srr * sq * sq + stt * cq * cq, (srr - stt) * cq * sq])
    wts = np.array([1.0, 1.0, 2.0])[:, None, None]  # σ:σ with the off-diagonal twice
    err = math.sqrt(np.sum(((sig - exact) ** 2 * wts).sum(0) * basis.dx)
                    / np.sum((exact**2 * wts).sum(0) * basis.dx))
    rr = np.linspace(R_in, R_out, 200001)
    sr = np.where(rr < L_I, T_in * R_in / rr, A + B / rr**2)
    st_ = np.where(rr < L_I, 0.0, A - B / rr**2)
    E_exact = np.pi / 2 * np.trapezoid((sr**2 + st_**2 - 2 * nu * sr * st_) / 2 * rr, rr)
    return res, err, abs(pb.elastic_energy(res.q) - E_exact) / E_exact, mesh.t.shape[1]


def test_lame_annulus_converges_at_observed_order() -> None:
    """Stress L² error of the wrinkled Lamé annulus decreases at order ≥ 1.5 in h.

    1.5 is the regularity bound (the strain has a kink at r = L_I, u ∈ H^{5/2−}); smooth P2 would give
    2, also the order of the straight-edged boundary approximation.  The fitted order is printed.
    """
    ns = np.array([8, 16, 32])
    errs, eE = [], []
    for n in ns:
        res, err, e_energy, _ = lame_annulus(int(n))
        assert res.converged, res.message
        errs.append(err)
        eE.append(e_energy)
    rate = np.polyfit(np.log(1.0 / ns), np.log(errs), 1)[0]
    rate_E = np.polyfit(np.log(1.0 / ns), np.log(eE), 1)[0]
    print(f"observed stress-L2 rate: {rate:.3f}, energy rate: {rate_E:.3f}, errors {errs}")
    assert rate >= 1.5, f"observed stress-L2 rate: {rate:.3f}"
    assert errs[-1] < 1e-3


@pytest.fixture(scope="module")
def ribbon() -> object:
    return tf.solve_tension_field(Scene(state="tension_field"), CI_COARSE)


def test_ribbon_converged_and_compression_free(ribbon) -> None:
    m = ribbon.meta
    assert m.converged and m.residual <= SEMISMOOTH_RTOL, m.message
    assert ribbon.diagnostics["sigma_min_over_T"] >= -1e-12
    # the planar state on the same mesh is compressed (the reason TFT exists, Part I / §III)
    assert ribbon.diagnostics["sigma_min_plane_over_T"] < 0.0
    fr = [ribbon.diagnostics[k] for k in ("taut_fraction", "wrinkled_fraction", "slack_fraction")]
    assert sum(fr) == pytest.approx(1.0, abs=1e-12)
    assert ribbon.realized_tension == pytest.approx(0.01, rel=1e-8)


def test_ribbon_energy_theorems(ribbon) -> None:
    """U_TFT ≤ U_plane (pointwise w ≤ w_Hooke) and the enthalpy never increases along Newton."""
    assert ribbon.energy <= ribbon.diagnostics["U_plane"]
    U = np.array(ribbon.meta.extra["enthalpy_history"])
    assert np.all(np.diff(U) <= 1e-13 * abs(U[0]))


def test_ribbon_profiles_present(ribbon) -> None:
    x, D = ribbon.profiles["Delta"]
    assert x.shape == D.shape and np.all(np.isfinite(D))
    _, zone = ribbon.profiles["zone_map"]
    assert zone.size == ribbon.triangles.shape[0]
    assert set(np.unique(zone)) <= {relaxed.SLACK, relaxed.WRINKLED, relaxed.TAUT}
    s = ribbon.sample_stress(np.array([0.0, 3.9]), np.array([0.0, 0.4]))
    assert s.shape == (3, 2)


@settings(max_examples=2, deadline=None)
@given(lam=st.floats(0.2, 5.0))
def test_homogeneity_in_tension(lam: float) -> None:
    """Small-strain TFT is positively homogeneous: σ(λT̃) = λσ(T̃), u(λT̃) = λu(T̃), U ∝ T̃²."""
    sc = Scene(state="tension_field", T=0.01)
    a = tf.solve_tension_field(sc, COARSE)
    b = tf.solve_tension_field(sc.replace(T=0.01 * lam), COARSE)
    assert a.meta.converged and b.meta.converged
    X, Yg = np.meshgrid(np.linspace(-3.9, 3.9, 15), np.linspace(-0.5, 0.5, 5))
    x, y = X.ravel(), Yg.ravel()
    np.testing.assert_allclose(b.sample_stress(x, y), lam * a.sample_stress(x, y), atol=1e-7 * lam * sc.T)
    np.testing.assert_allclose(b.sample_displacement(x, y), lam * a.sample_displacement(x, y),
                               atol=1e-6 * lam * sc.T)
    assert b.energy == pytest.approx(lam**2 * a.energy, rel=1e-8)


def test_regularization_does_not_change_macro_observables() -> None:
    """δ only enters the Newton matrix: x*, U, σ agree for δ = 1e-6 and 1e-8 (to ~ the tolerance)."""
    sc = Scene(state="tension_field")
    a = tf.solve_tension_field(sc, COARSE, regularization=1e-6)
    b = tf.solve_tension_field(sc, COARSE, regularization=1e-8)
    assert a.meta.converged and b.meta.converged
    assert b.energy == pytest.approx(a.energy, rel=1e-9)
    assert b.diagnostics["x_star"] == pytest.approx(a.diagnostics["x_star"], abs=1e-6)
    X, Yg = np.meshgrid(np.linspace(-3.9, 3.9, 15), np.linspace(-0.5, 0.5, 5))
    np.testing.assert_allclose(b.sample_stress(X.ravel(), Yg.ravel()), a.sample_stress(X.ravel(), Yg.ravel()),
                               atol=1e-6 * sc.T)


# --------------------------------------------------------------- continuation, cost bound, finder
def _reduced(sol, scene: Scene, res: Resolution) -> tuple[RelaxedProblem, np.ndarray, dict]:
    """The exact discrete problem of ``sol`` and its reduced iterate, rebuilt from the sampled field."""
    quarter = bool(sol.meta.extra["quarter"])
    grid = tf.tension_field_grid(scene.L, res, quarter=quarter)
    pb, info = relaxed_ribbon_problem(scene, grid.mesh, quarter)
    xd, yd = pb.basis.doflocs
    u = np.where(info["comp"] == 0, *sol.sample_displacement(xd, yd)[:2])
    q = pb.PT @ (u - pb.u0) / np.asarray(pb.P.multiply(pb.P).sum(axis=0)).ravel()
    info = {**info, "grid": grid}
    return pb, q, info


def ribbon_observables(sol) -> dict[str, float]:
    """x*_TFT, U_TFT, Δ̃_TFT(0), min principal stress / T̃ of a ribbon solution."""
    keys = ("x_star", "U", "Delta_0", "sigma_min_over_T")
    return {k: sol.diagnostics[k] for k in keys}


def test_meta_residual_is_the_exact_relaxed_residual(ribbon) -> None:
    """meta.residual is ‖Pᵀ∇U‖/‖R‖ of the *exact* relaxed enthalpy at the returned displacement, and the
    returned stress is the exact relaxed stress of that displacement (not the smoothed one)."""
    sc = ribbon.scene
    pb, q, info = _reduced(ribbon, sc, CI_COARSE)
    hooke = pb.with_material("hooke")
    u_plane = hooke.full(hooke_solution(pb))
    scale = float(np.linalg.norm(hooke.internal_force(u_plane)[info["clamp_dofs"]]))
    # (rebuilding q from the sampled field costs a few 1e-13 of rounding: compare with RTOL, and see
    # test_time_budget_bounds_the_cost for an exact comparison at a large residual)
    assert np.linalg.norm(pb.gradient(q)) / scale <= SEMISMOOTH_RTOL
    assert ribbon.meta.residual <= SEMISMOOTH_RTOL
    quarter = info["quarter"]
    assert (4.0 if quarter else 1.0) * pb.enthalpy(q) == pytest.approx(ribbon.energy, rel=1e-12)
    ev = PointEvaluator(pb.basis, StructuredLocator(info["grid"]))
    ev = MirroredEvaluator(ev) if quarter else ev
    x, y = np.linspace(-3.9, 3.9, 9), np.linspace(-0.45, 0.45, 9)
    _, gr = ev(pb.full(q), x, y)
    expected = relaxed.stress(relaxed.engineering_strain(gr), sc.nu)
    np.testing.assert_allclose(ribbon.sample_stress(x, y), expected, atol=1e-12 * sc.T)
    stages = ribbon.meta.extra["stages"]
    assert [s["eta"] for s in stages[: len(ETA_SCHEDULE)]] == list(ETA_SCHEDULE)
    # the smoothed minimizers approach the exact one: exact residual decreases along the schedule
    r_exact = [s["residual_exact"] for s in stages[: len(ETA_SCHEDULE)]]
    assert r_exact[-1] < 1e-3 * r_exact[0]


@pytest.mark.parametrize("other", [
    {"etas": (1e-1, 1e-3, 1e-5, 1e-7)},
    {"etas": (3e-2, 3e-3, 3e-4, 3e-5, 3e-6, 3e-7)},
    {"method": "newton"},
], ids=["etas-x100", "etas-shifted", "semismooth"])
def test_observables_independent_of_schedule(ribbon, other: dict) -> None:
    """x*, U, Δ̃(0), σ_min agree to ≪ 1e-3 across continuation schedules and with plain semismooth Newton
    (which converges on this coarse mesh): the result is the exact-density minimizer, not the path's."""
    b = tf.solve_tension_field(Scene(state="tension_field"), CI_COARSE, **other)
    assert b.meta.converged, b.meta.message
    oa, ob = ribbon_observables(ribbon), ribbon_observables(b)
    for k in ("x_star", "U", "Delta_0"):
        assert ob[k] == pytest.approx(oa[k], rel=1e-5), k
    assert ob["sigma_min_over_T"] == pytest.approx(oa["sigma_min_over_T"], abs=1e-8)


def test_time_budget_bounds_the_cost() -> None:
    """An exhausted wall-time budget stops the solve at once with converged = False and says why."""
    sc = Scene(state="tension_field")
    sol = tf.solve_tension_field(sc, CI_COARSE, time_budget=0.0, method="newton")
    sol_c = tf.solve_tension_field(sc, CI_COARSE, time_budget=0.0)
    assert not sol_c.meta.converged and "time budget" in sol_c.meta.message and sol_c.meta.iterations == 0
    assert not sol.meta.converged
    assert "time budget" in sol.meta.message
    assert sol.meta.iterations == 0
    assert sol.meta.residual > SEMISMOOTH_RTOL
    # the reported residual is the exact relaxed one of the returned (here: planar) displacement
    pb, q, info = _reduced(sol, sc, CI_COARSE)
    hooke = pb.with_material("hooke")
    scale = float(np.linalg.norm(hooke.internal_force(hooke.full(hooke_solution(pb)))[info["clamp_dofs"]]))
    assert np.linalg.norm(pb.gradient(q)) / scale == pytest.approx(sol.meta.residual, rel=1e-6)
    assert tf.default_time_budget(10_816) <= tf.TIME_BUDGET_MAX
    assert tf.default_time_budget(2_704) <= 30.0  # the quadrant of ci 0, ≈ 4 s when converged


def test_quarter_equals_full_sheet() -> None:
    """The quarter solve (mirror conditions on the quadrant of the same mesh) reproduces the full-sheet
    solve: the relaxed problem is convex and the mesh and data are mirror symmetric, so symmetrizing a
    minimizer gives a minimizer; the continuation from the symmetric planar state stays symmetric.
    Points on mesh lines too (the one-sided stress there: the locator mirrors), e.g. the harness grid."""
    sc = Scene(state="tension_field")
    q = tf.solve_tension_field(sc, CI_COARSE)
    f = tf.solve_tension_field(sc, CI_COARSE, quarter=False)
    assert q.meta.extra["quarter"] and not f.meta.extra["quarter"]
    assert q.meta.converged and f.meta.converged
    n_solved = q.meta.extra["n_triangles_solved"]
    assert q.meta.extra["n_triangles"] == f.meta.extra["n_triangles"] == 4 * n_solved
    for k in ("x_star", "U", "U_plane", "Delta_0", "Phi2_strain_0", "taut_fraction", "x_star_plane"):
        assert q.diagnostics[k] == pytest.approx(f.diagnostics[k], rel=1e-9), k
    assert q.realized_tension == pytest.approx(f.realized_tension, rel=1e-9)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-4.0, 4.0, 500), rng.uniform(-0.5, 0.5, 500)
    np.testing.assert_allclose(q.sample_stress(x, y), f.sample_stress(x, y), atol=1e-9 * sc.T)
    xg, yg = (a.ravel() for a in np.meshgrid(np.linspace(-4.0, 4.0, 321), np.linspace(-0.5, 0.5, 41)))
    np.testing.assert_allclose(q.sample_stress(xg, yg), f.sample_stress(xg, yg), atol=1e-9 * sc.T)
    np.testing.assert_allclose(q.sample_displacement(x, y), f.sample_displacement(x, y), atol=1e-9 * sc.T)
    np.testing.assert_array_equal(q.profiles["zone_map"][1], f.profiles["zone_map"][1])


def test_tension_field_grid_is_graded_and_mirror_symmetric() -> None:
    """The quarter grid is the quadrant of the full one node for node, the full one mirror symmetric;
    the spacing shrinks monotonically towards the clamp and the free edge, ≈ ``ratio`` times finer there
    than in the middle (ρ = 1 + (ratio − 1) e^(−d/width), ``DensityGrading``)."""
    res = Resolution("ci", 0)
    full, quarter = tf.tension_field_grid(8.0, res), tf.tension_field_grid(8.0, res, quarter=True)
    nxq, nyq = quarter.xs.size - 1, quarter.ys.size - 1
    np.testing.assert_array_equal(full.xs[nxq:], quarter.xs)
    np.testing.assert_array_equal(full.ys[nyq:], quarter.ys)
    np.testing.assert_array_equal(full.xs, -full.xs[::-1])
    np.testing.assert_array_equal(full.ys, -full.ys[::-1])
    assert full.n_triangles == 4 * quarter.n_triangles == 2 * (2 * nxq) * (2 * nyq)
    assert full.n_triangles == pytest.approx(res.n_triangles(8.0), rel=0.05)
    hx, hy = np.diff(quarter.xs), np.diff(quarter.ys)
    assert np.all(np.diff(hx) < 0) and np.all(np.diff(hy) < 0)
    g = TENSION_FIELD_GRADING
    assert hx[0] / hx[-1] == pytest.approx(g.ratio_x, rel=0.05)
    assert hy[0] / hy[-1] == pytest.approx(g.ratio_y, rel=0.1)  # 13 cells on the half width: coarse


@pytest.mark.parametrize("quarter", [False, True], ids=["full", "quarter"])
def test_structured_locator_matches_skfem(quarter: bool) -> None:
    grid = tf.tension_field_grid(8.0, CI_COARSE, quarter=quarter)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-4.0, 4.0, 2000), rng.uniform(-0.5, 0.5, 2000)
    x, y = (np.abs(x), np.abs(y)) if quarter else (x, y)
    np.testing.assert_array_equal(StructuredLocator(grid)(x, y), grid.mesh.element_finder()(x, y))


def test_ribbon_ci_minus1_converges_schedule_independent() -> None:
    """ci−1 (2.9k triangles), where semismooth Newton alone stalls at ~1e-5: continuation converges to
    RTOL on the exact density, and a different schedule gives the same observables to ≪ 1e-3."""
    sc, res = Scene(state="tension_field"), Resolution("ci", -1)
    a = tf.solve(sc, res)
    b = tf.solve_tension_field(sc, res, etas=(1e-1, 1e-3, 1e-5, 1e-7))
    for s in (a, b):
        assert s.meta.converged and s.meta.residual <= SEMISMOOTH_RTOL, s.meta.message
        assert s.diagnostics["sigma_min_over_T"] >= -1e-12
        assert s.energy <= s.diagnostics["U_plane"]
        U = np.array(s.meta.extra["enthalpy_history"])
        assert np.all(np.diff(U) <= 1e-13 * abs(U[0]))
    oa, ob = ribbon_observables(a), ribbon_observables(b)
    for k in ("x_star", "U", "Delta_0"):
        assert ob[k] == pytest.approx(oa[k], rel=1e-5), k
