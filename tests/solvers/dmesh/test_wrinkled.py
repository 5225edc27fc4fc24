"""dmesh wrinkled state: the bending + stretching sheet energy, its symmetry reduction, a post-buckling
known answer, the minimum certificate, seeds, and the resolution facts (solvers/dmesh/wrinkled/)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

from solvers.api import Resolution, Scene
from solvers.dmesh.bending import bending_element_hessians, bending_energy, bending_stencil
from solvers.dmesh.mesh import rectangle_mesh
from solvers.dmesh.planar import planar_mesh
from solvers.dmesh.sheet_energy import sheet_energy
from solvers.dmesh.stretching import reference_triangles, stretching_energy
from solvers.dmesh.nc_newton import nc_newton_minimize
from solvers.dmesh.wrinkled import ROWS_NEEDED, build_wrinkled_problem, certify, solve_wrinkled

PARITIES = pytest.mark.parametrize("parity", [(1, 1), (1, -1)], ids=["y-even", "y-odd"])
TINY = Resolution("ci", -2)  # 680 triangles on the L̃ = 8 sheet


def _problem(parity, eps=6e-8, n=2000):
    scene = Scene(state="wrinkled", eps=eps)
    pq, tq = planar_mesh(scene.L, n, symmetric=True)
    return scene, build_wrinkled_problem(pq, tq, scene, parity)


@PARITIES
def test_quarter_energy_is_the_full_sheet_energy(parity):
    """U on S1 from the quarter's triangles × 4 equals the full-sheet stretching + bending − work."""
    scene, p = _problem(parity, eps=1e-3)
    q = 1e-2 * np.random.default_rng(1).standard_normal(p.energy.n_unknowns)
    u = p.energy.displacement(q)
    st = bending_stencil(p.points, p.triangles, (-0.5 * scene.L, 0.5 * scene.L))
    full = stretching_energy(reference_triangles(p.points, p.triangles), u, 1.0, scene.nu) \
        + bending_energy(st, u, scene.bending_modulus, scene.nu) - 2.0 * scene.T * q[-1]
    assert p.energy.energy(q) == pytest.approx(full, rel=1e-12)


@PARITIES
def test_gradient_and_hessian_against_finite_differences(parity):
    scene, p = _problem(parity, eps=1e-3)  # large B so that bending is not negligible against stretching
    rng = np.random.default_rng(2)
    q = 1e-2 * rng.standard_normal(p.energy.n_unknowns)
    d = rng.standard_normal(q.size)
    h = 1e-6
    fd = (p.energy.energy(q + h * d) - p.energy.energy(q - h * d)) / (2 * h)
    assert p.energy.gradient(q) @ d == pytest.approx(fd, rel=1e-6)
    K, _ = p.hessians(q)
    fdH = (p.energy.gradient(q + h * d) - p.energy.gradient(q - h * d)) / (2 * h)
    assert np.linalg.norm(K @ d - fdH) <= 1e-6 * np.linalg.norm(fdH)
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()


def test_fast_bending_hessian_matches_full_complex_step():
    pts, tri = rectangle_mesh(2.0, 1.0, 300, origin=(-1.0, -0.5))
    st = bending_stencil(pts, tri, (-1.0, 1.0))
    u = 1e-2 * np.random.default_rng(3).standard_normal((pts.shape[0], 3))
    for (_, a), (_, b) in zip(bending_element_hessians(st, u, 1.0, 0.3, method="full"),
                              bending_element_hessians(st, u, 1.0, 0.3, method="own")):
        assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max()


@pytest.mark.parametrize("n_triangles", [2000, 8000])
def test_free_edge_bending_of_a_rolled_strip(n_triangles):
    """A strip rolled (isometrically) into a cylinder about the x axis, free long edges: E_b = B κ²/2 · area.

    Exercises the free-edge least-squares patches and the clamp ghosts (ζ depends on y only: ∂ₓζ = 0)."""
    L, R, B, nu = 2.0, 0.7, 1.0, 0.4
    pts, tri = rectangle_mesh(L, 1.0, n_triangles, origin=(-0.5 * L, -0.5))
    st = bending_stencil(pts, tri, (-0.5 * L, 0.5 * L))
    y = pts[:, 1]
    u = np.column_stack([np.zeros_like(y), R * np.sin(y / R) - y, R - R * np.cos(y / R)])
    exact = 0.5 * B / R**2 * L * 1.0
    rel = abs(bending_energy(st, u, B, nu) - exact) / exact
    assert rel < (2e-2 if n_triangles == 2000 else 6e-3), rel


def _compressed_strip(strain: float, e_c: float, n_triangles: int = 600):
    """Clamped strip L × w (ν = 0), ends pushed together by strain·L (displacement control), free long
    edges; B chosen so that the Euler strain of the clamped column is e_c = 4π²B/(Y L²)."""
    L, w, nu = 1.0, 0.05, 0.0
    B = e_c * L**2 / (4.0 * math.pi**2)
    pts, tri = rectangle_mesh(L, w, n_triangles, origin=(-0.5 * L, -0.5 * w))
    st = bending_stencil(pts, tri, (-0.5 * L, 0.5 * L))
    n = pts.shape[0]
    clamp = np.abs(np.abs(pts[:, 0]) - 0.5 * L) < 1e-12
    fixed = np.zeros(3 * n, bool)
    fixed[3 * np.flatnonzero(clamp)[:, None] + np.arange(3)] = True
    c = np.zeros(3 * n)
    c[3 * np.flatnonzero(clamp)] = -strain * pts[clamp, 0]
    free = np.flatnonzero(~fixed)
    A = sp.csr_matrix((np.ones(free.size), (free, np.arange(free.size))), shape=(3 * n, free.size))
    en = sheet_energy(pts, tri, np.arange(tri.shape[0]), st, A, c, nu, B, 1.0, 0.0)
    # a compressed start with the clamped Euler shape
    u0 = np.zeros((n, 3))
    u0[:, 0] = -strain * pts[:, 0]
    u0[:, 2] = 1e-3 * (1.0 + np.cos(2.0 * math.pi * pts[:, 0] / L))
    q0 = u0.ravel()[free]
    mass = np.ones(free.size) * (L * w / n)

    def hessians(q):  # K = K_s + K_b, exact, as both the Hessian and its modification
        Ks, _, Kb = en.hessians(q)
        K = (Ks + Kb).tocsr()
        return K, K

    res = nc_newton_minimize(en.energy, en.gradient, hessians,
                             q0, mass, force_scale=strain * w, nc_tol=1e-12, nc_length=1e-3, rtol=1e-10,
                             max_iter=200, time_limit=60.0)
    return res, en


def test_post_buckling_amplitude_of_a_clamped_strip():
    """Past the Euler strain the clamped column's amplitude (peak-to-peak of ζ = (A/2)(1 + cos 2πx/L)) obeys
    A = (2L/π) √(e − e_c): the excess shortening (e − e_c)L is taken up by the arclength π²A²/(4L)
    (inextensible elastica to leading order).  Known answer: slope of A² against e is 4L²/π²."""
    e_c = 1e-4
    amps = []
    strains = (1.5e-4, 2.5e-4)
    for e in strains:
        res, en = _compressed_strip(e, e_c)
        assert res.converged, res.message
        z = en.displacement(res.q)[:, 2]
        amps.append(float(np.max(np.abs(z))))
    slope = (amps[1] ** 2 - amps[0] ** 2) / (strains[1] - strains[0])
    assert slope == pytest.approx(4.0 / math.pi**2, rel=0.03)
    e_c_fit = strains[0] - amps[0] ** 2 / slope
    assert e_c_fit == pytest.approx(e_c, rel=0.05)  # discrete Euler strain, first-order clamp error


def test_certificate_catches_the_planar_saddle():
    """Below ε_c the planar state is a critical point (∇U = 0) but a saddle: the inertia count sees it."""
    scene, p = _problem((1, 1), eps=6e-8, n=Resolution("ci", 0).n_triangles(8.0))
    from solvers.dmesh.planar import solve_planar

    pq = p.points[: p.n_quarter_vertices]
    pl = solve_planar(scene.replace(state="planar", eps=0.0), Resolution("ci", 0), mesh=(pq, _quarter_tri(p)))
    u = pl.sample_displacement(pq[:, 0], pq[:, 1]).T.copy()
    u[:, 2] = 0.0
    q = p.quarter.unknowns(u)
    st = bending_stencil(p.points, p.triangles, (-0.5 * scene.L, 0.5 * scene.L))
    c = certify(p, q, 1e-8, st)
    assert c["gradient_norm"] < 1e-8
    assert c["n_negative"] > 0 and not c["certified"]


def _quarter_tri(p):
    return p.triangles[: p.energy.ref.n_triangles]


def test_far_above_threshold_returns_the_planar_state():
    """ε = 10⁴ ε_c: the seeded noise (10⁻³ h) decays to round-off of the gradient criterion, no wrinkles."""
    s = solve_wrinkled(Scene(state="wrinkled", eps=1e-2), TINY)
    assert s.meta.converged, s.meta.message
    assert s.energy == pytest.approx(s.reference_planar_energy, rel=1e-10)
    X = s.points
    assert np.max(np.abs(s.sample_displacement(X[:, 0], X[:, 1])[2])) < 1e-6 * TINY.h(8.0)


def test_fixed_seed_reproduces_the_minimum():
    sc = Scene(state="wrinkled", eps=2e-7, start="random", seed=5)
    a = solve_wrinkled(sc, Resolution("ci", -1), parities=((1, 1),))
    b = solve_wrinkled(sc, Resolution("ci", -1), parities=((1, 1),))
    assert a.meta.extra["seed"] == 5
    assert a.energy == pytest.approx(b.energy, rel=1e-13, abs=0.0)
    ys = np.linspace(-0.5, 0.5, 101)
    za = a.sample_displacement(0 * ys, ys)[2]
    zb = b.sample_displacement(0 * ys, ys)[2]
    assert np.max(np.abs(za - zb)) <= 1e-8 * max(np.max(np.abs(za)), 1e-30)


def test_wrinkled_solution_contract_and_resolution_facts():
    """Below ε_c on ci −1: a certified wrinkled minimum with every field the harness reads; h_across is the
    row spacing of the mesh and rows_needed the measured constant, so λ/h_across < rows_needed flags this
    coarse mesh as under-resolved (the harness does the flagging)."""
    s = solve_wrinkled(Scene(state="wrinkled", eps=2e-7), Resolution("ci", -1))
    assert s.meta.converged, s.meta.message
    assert s.certificate is not None and s.certificate.certified and s.certificate.n_negative == 0
    assert s.energy < s.reference_planar_energy
    assert len(s.branches) == 2 and min(b.energy for b in s.branches) == pytest.approx(s.energy, rel=1e-14)
    ys = np.unique(np.round(s.points[:, 1], 12))
    assert s.h_across == pytest.approx(float(np.mean(np.diff(ys))), rel=1e-12)
    assert s.rows_needed == ROWS_NEEDED
    lam = min(s.branches, key=lambda b: b.energy).wavelength
    assert np.isfinite(lam) and lam / s.h_across < s.rows_needed
    st = s.sample_stress(np.array([0.0, 1.0]), np.array([0.0, 0.2]))
    assert st.shape == (3, 2) and np.all(np.isfinite(st))
    assert all(isinstance(v, float) for v in s.diagnostics.values())


def test_half_sheet_problem_is_exact_and_orthonormal():
    """The x-mirror half space (no y-symmetry): orthonormal basis, U from the x ≥ 0 triangles × 2 equals
    the full-sheet U, and a quarter state is represented exactly."""
    from solvers.dmesh.wrinkled import build_half_problem

    scene, p = _problem((1, 1), eps=1e-3)
    st = bending_stencil(p.points, p.triangles, (-0.5 * scene.L, 0.5 * scene.L))
    hp = build_half_problem(p, st)
    assert abs(hp.R.T @ hp.R - sp.eye(hp.R.shape[1])).max() < 1e-14
    assert abs(hp.R.T @ hp.R_odd).max() == 0.0
    assert hp.R.shape[1] + hp.R_odd.shape[1] == hp.full.n_unknowns
    q = 1e-2 * np.random.default_rng(4).standard_normal(hp.energy.n_unknowns)
    u = hp.energy.displacement(q)
    full = stretching_energy(reference_triangles(p.points, p.triangles), u, 1.0, scene.nu) \
        + bending_energy(st, u, scene.bending_modulus, scene.nu) - 2.0 * scene.T * q[-1]
    assert hp.energy.energy(q) == pytest.approx(full, rel=1e-12)
    q4 = 1e-2 * np.random.default_rng(5).standard_normal(p.energy.n_unknowns)
    qh = hp.R.T @ hp.full.unknowns(p.energy.displacement(q4))
    assert hp.energy.energy(qh) == pytest.approx(p.energy.energy(q4), rel=1e-12)


@pytest.mark.parametrize("start", ["sine3", "threshold", "random"])
def test_every_start_is_honoured(start):
    s = solve_wrinkled(Scene(state="wrinkled", eps=2e-7, start=start), Resolution("ci", -1),
                       parities=((1, 1),))
    assert s.meta.extra["start"] == start
    label = s.branches[0].label
    assert {"sine3": "sine k=3", "threshold": "threshold", "random": "random seed 0"}[start] in label
    assert s.energy <= s.reference_planar_energy


def test_negative_direction_by_inertia_bracket():
    """The shift-invert search returns a direction of negative curvature of an indefinite K."""
    from solvers.dmesh.wrinkled.certificate import negative_direction

    rng = np.random.default_rng(6)
    n = 150
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    lam = np.concatenate([[-3e-9], rng.uniform(1e-6, 1.0, n - 1)])
    K = sp.csr_matrix((Q * lam) @ Q.T)
    d = negative_direction(K, np.ones(n))
    assert d is not None
    assert d @ (K @ d) / (d @ d) == pytest.approx(-3e-9, rel=1e-3)


def test_a_quarter_saddle_below_every_certified_minimum_is_continued_on_the_half_sheet() -> None:
    from types import SimpleNamespace

    from solvers.dmesh.wrinkled.driver import saddle_to_continue

    def r(U: float, certified: bool, sectors: dict[str, int], converged: bool = True) -> SimpleNamespace:
        return SimpleNamespace(energy=U, converged=converged, certificate={
            "certified": certified, "inertia_reliable": True, "n_negative": sum(sectors.values()),
            "per_sector": sectors})

    ok, ys = {"++": 0, "+-": 0}, {"++": 0, "+-": 1}
    low_saddle = r(-1.0 - 1e-8, False, ys)
    assert saddle_to_continue([r(-1.0, True, ok), low_saddle]) is low_saddle
    assert saddle_to_continue([r(-1.0, True, ok), r(-1.0 + 1e-8, False, ys)]) is None
    assert saddle_to_continue([r(-1.0, True, ok), r(-1.0 - 1e-14, False, ys)]) is None  # round-off
    assert saddle_to_continue([r(-1.0, True, ok), r(-2.0, False, {"++": 1, "+-": 0})]) is None  # not "+-"
    assert saddle_to_continue([r(-1.0, False, ys), r(-2.0, False, ys, converged=False)]).energy == -1.0
