"""Known-answer tests of the fem planar state (solvers/fem/planar.py, solvers/fem/mesh.py).

* uniform uniaxial stretch with sliding grips: σ = T e_x ⊗ e_x, Δ̃ = ν T̃ (exact; P2/P3 hold it to round-off);
* a manufactured solution of plane-stress elasticity: observed L2 / H1 rates of P2 (3 / 2) and P3 (4 / 3);
* the clamp condition u_y = 0 on x = ±L̃/2 forces ε_yy = 0 there, i.e. σ_yy = ν σ_xx on the clamp;
* linearity in T̃ (hypothesis), Clapeyron's theorem U = −E under load control;
* quarter domain with symmetry conditions = full sheet; load control = rescaled displacement control;
* sample_stress is Hooke's law of the (finite-differenced) sample_displacement.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from skfem import Basis, ElementTriP2, ElementTriP3, ElementVector, Functional, LinearForm, condense, solve

from solvers import get_solver
from solvers.api import Resolution, Scene, SceneError
from solvers.fem.mesh import DEFAULT_GRADING, UNIFORM, Grading, graded_nodes, ribbon_mesh
from solvers.fem.planar import plane_stress_stiffness, solve_planar

COARSE = Resolution("ci", -2)  # ~680 triangles on the L̃ = 8 sheet: the cheapest honest mesh
LOADINGS = pytest.mark.parametrize("loading", ["load", "displacement"])
QUARTER = pytest.mark.parametrize("quarter", [True, False], ids=["quarter", "full"])
ELEMENTS = pytest.mark.parametrize("element", ["P2", "P3"])
#: Expected (L2, H1) convergence rates of Lagrange P_k: k + 1 and k.
RATES = {"P2": (3.0, 2.0), "P3": (4.0, 3.0)}

rng = np.random.default_rng(20261212)


def random_sheet_points(L: float, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Uniform random points on the full sheet, plus its corners and the centre."""
    x = np.concatenate([rng.uniform(-L / 2, L / 2, n), [-L / 2, L / 2, -L / 2, L / 2, 0.0]])
    y = np.concatenate([rng.uniform(-0.5, 0.5, n), [-0.5, -0.5, 0.5, 0.5, 0.0]])
    return x, y


# --- uniform uniaxial stress (sliding grips) ------------------------------------------------------


@LOADINGS
@QUARTER
@ELEMENTS
@pytest.mark.parametrize("nu", [0.0, 0.4, 0.49])
def test_sliding_grips_give_uniform_uniaxial_stress(
    loading: str, quarter: bool, element: str, nu: float
) -> None:
    """Sliding grips: σ = T e_x⊗e_x, u = (T x, −ν T y) exactly, so Δ̃ = ν T̃ and E = ½ T̃² L̃ W²."""
    T, L = 0.013, 5.0
    scene = Scene(L=L, nu=nu, T=T, loading=loading, clamp="sliding")
    sol = solve_planar(scene, COARSE, quarter=quarter, element=element)
    assert sol.meta.converged and sol.meta.residual < 1e-10
    x, y = random_sheet_points(L)
    s = sol.sample_stress(x, y)
    # Round-off level: the condition number of K times machine epsilon (P3 reaches ~1e-12 relative).
    np.testing.assert_allclose(s, np.array([[T], [0.0], [0.0]]) * np.ones_like(x), rtol=0, atol=1e-10 * T)
    u = sol.sample_displacement(x, y)
    np.testing.assert_allclose(u, np.array([T * x, -nu * T * y, 0 * x]), rtol=0, atol=1e-10 * T * L)
    np.testing.assert_allclose(sol.diagnostics["Delta_center"], nu * T, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(sol.realized_tension, T, rtol=1e-10)
    E = 0.5 * T**2 * L
    np.testing.assert_allclose(sol.energy, -E if loading == "load" else E, rtol=1e-10)


# --- manufactured solution: convergence rate of P2 -------------------------------------------------

NU_MMS = 0.3
A_MMS, B_MMS = np.pi, 1.5 * np.pi


def u_exact(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """u = (sin(a x) cos(b y), cos(a x) sin(b y))."""
    return np.array([np.sin(A_MMS * x) * np.cos(B_MMS * y), np.cos(A_MMS * x) * np.sin(B_MMS * y)])


def grad_u_exact(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    a, b = A_MMS, B_MMS
    return np.array(
        [
            [a * np.cos(a * x) * np.cos(b * y), -b * np.sin(a * x) * np.sin(b * y)],
            [-a * np.sin(a * x) * np.sin(b * y), b * np.cos(a * x) * np.cos(b * y)],
        ]
    )


def body_force(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """f = −div σ(u) = −[(1−ν)/2 Δu + (1+ν)/2 ∇(div u)]/(1−ν²) for the u of ``u_exact``."""
    a, b, nu = A_MMS, B_MMS, NU_MMS
    lap = -(a * a + b * b) * u_exact(x, y)
    grad_div = (a + b) * np.array([-a * np.sin(a * x) * np.cos(b * y), -b * np.cos(a * x) * np.sin(b * y)])
    return -(0.5 * (1 - nu) * lap + 0.5 * (1 + nu) * grad_div) / (1 - nu * nu)


def mms_errors(n_triangles: int, grading, element: str = "P2") -> tuple[float, float, float]:
    """(h, ‖u_h − u‖_L2, |u_h − u|_H1) on the quarter mesh of an L̃ = 2 sheet, Dirichlet data from u."""
    grid = ribbon_mesh(2.0, n_triangles, quarter=True, grading=grading)
    elem_cls = {"P2": ElementTriP2, "P3": ElementTriP3}[element]
    basis = Basis(grid.mesh, ElementVector(elem_cls()), intorder=6)
    K = plane_stress_stiffness.assemble(basis, nu=NU_MMS)

    @LinearForm
    def load(v, w):
        f = body_force(*w.x)
        return f[0] * v[0] + f[1] * v[1]

    F = load.assemble(basis)
    g = np.zeros(basis.N)
    for comp, key in enumerate(("u^1", "u^2")):
        dofs = basis.get_dofs().all(key)  # boundary dofs
        g[dofs] = u_exact(*basis.doflocs[:, dofs])[comp]
    D = basis.get_dofs().flatten()
    uh = solve(*condense(K, F, x=g, D=D))

    @Functional
    def l2(w):
        e = w.uh - u_exact(*w.x)
        return e[0] ** 2 + e[1] ** 2

    @Functional
    def h1(w):
        e = w.uh.grad - grad_u_exact(*w.x)
        return (e**2).sum(axis=(0, 1))

    fine = Basis(grid.mesh, basis.elem, intorder=8)
    uh_f = fine.interpolate(uh)
    h = float(grid.mesh.params().max())
    return h, float(np.sqrt(l2.assemble(fine, uh=uh_f))), float(np.sqrt(h1.assemble(fine, uh=uh_f)))


@ELEMENTS
@pytest.mark.parametrize("grading", [UNIFORM, DEFAULT_GRADING], ids=["uniform", "graded"])
def test_manufactured_solution_convergence_rate(grading, element: str) -> None:
    """P_k on shape-regular refinements: ‖e‖_L2 = O(h^(k+1)), |e|_H1 = O(h^k) (as scikit-fem tests)."""
    (rateL2, rateH1), eps = RATES[element], 0.1
    sizes = (256, 1024, 4096, 16384) if element == "P2" else (128, 512, 2048, 8192)
    data = np.array([mms_errors(n, grading, element) for n in sizes])
    hs, l2, h1 = data.T
    pL2 = np.polyfit(np.log(hs), np.log(l2), 1)[0]
    pH1 = np.polyfit(np.log(hs), np.log(h1), 1)[0]
    assert abs(pL2 - rateL2) < eps * rateL2, f"observed L2 rate: {pL2:.3f}"
    assert abs(pH1 - rateH1) < eps * rateH1, f"observed H1 rate: {pH1:.3f}"
    print(f"{element}: observed L2 rate: {pL2:.3f}, observed H1 rate: {pH1:.3f}")


# --- boundary conditions and energy identities ------------------------------------------------------


@LOADINGS
def test_clamp_forces_sigma_yy_equal_nu_sigma_xx(loading: str) -> None:
    """u_y ≡ 0 along x = ±L̃/2 ⇒ ε_yy = 0 there ⇒ σ_yy = ν σ_xx on the clamp (Part I, Sec. II)."""
    scene = Scene(L=8.0, nu=0.4, T=0.01, loading=loading)
    sol = solve_planar(scene, COARSE)
    y = np.linspace(-0.5, 0.5, 101)
    for xc in (scene.L / 2, -scene.L / 2):
        s = sol.sample_stress(np.full_like(y, xc), y)
        np.testing.assert_allclose(s[1], scene.nu * s[0], rtol=0, atol=1e-12 * scene.T)
        np.testing.assert_allclose(sol.sample_displacement(np.full_like(y, xc), y)[1], 0.0, atol=1e-15)


def test_clapeyron_load_control() -> None:
    """Clapeyron's theorem under load control: Work = 2 T W u_x(L/2) = 2E at equilibrium, so U = −E."""
    sol = solve_planar(Scene(L=8.0, nu=0.4, T=0.01, loading="load"), COARSE)
    E = sol.meta.extra["elastic_energy"]
    np.testing.assert_allclose(sol.energy, -E, rtol=1e-10)
    np.testing.assert_allclose(2 * sol.scene.T * sol.diagnostics["clamp_displacement"], 2 * E, rtol=1e-10)
    np.testing.assert_allclose(sol.realized_tension, sol.scene.T, rtol=1e-10)


def test_clamped_planar_state_has_transverse_compression() -> None:
    """Part I: σ_yy(x, 0) is tensile next to the clamp and turns compressive within ~1 W of it."""
    scene = Scene(L=8.0, nu=0.4, T=0.01, loading="load")
    sol = solve_planar(scene, Resolution("ci", -1))
    d = np.linspace(0.0, 2.0, 401)
    syy = sol.sample_stress(scene.L / 2 - d, 0 * d)[1]
    assert syy[0] > 0.1 * scene.T
    assert syy.min() < 0.0
    first_negative = d[np.argmax(syy < 0)]
    assert 0.2 < first_negative < 1.5


# --- linearity in T̃ -------------------------------------------------------------------------------


@LOADINGS
@settings(max_examples=6, deadline=None)
@given(T=st.floats(min_value=1e-5, max_value=0.49))
def test_planar_state_is_linear_in_T(loading: str, T: float) -> None:
    """Hookean small strain: σ/T̃, Δ̃/T̃, U/T̃², u/T̃ and realized tension/T̃ do not depend on T̃."""
    T0 = 0.01
    ref = solve_planar(Scene(L=6.0, nu=0.4, T=T0, loading=loading), COARSE)
    sol = solve_planar(Scene(L=6.0, nu=0.4, T=T, loading=loading), COARSE)
    x, y = random_sheet_points(6.0, 200)
    np.testing.assert_allclose(sol.sample_stress(x, y) / T, ref.sample_stress(x, y) / T0, rtol=0, atol=1e-10)
    np.testing.assert_allclose(
        sol.sample_displacement(x, y) / T, ref.sample_displacement(x, y) / T0, rtol=0, atol=1e-10
    )
    np.testing.assert_allclose(sol.energy / T**2, ref.energy / T0**2, rtol=1e-10)
    np.testing.assert_allclose(sol.diagnostics["Delta_center"] / T, ref.diagnostics["Delta_center"] / T0,
                               rtol=1e-10)
    np.testing.assert_allclose(sol.realized_tension / T, ref.realized_tension / T0, rtol=1e-10)


# --- quarter vs full; load vs displacement -------------------------------------------------------


@LOADINGS
@ELEMENTS
@pytest.mark.parametrize("clamp", ["clamped", "sliding"])
def test_quarter_domain_reproduces_full_sheet(loading: str, element: str, clamp: str) -> None:
    """The full mesh is the mirror of the quarter mesh, so the two solves agree to round-off."""
    scene = Scene(L=8.0, nu=0.4, T=0.01, loading=loading, clamp=clamp)
    q = solve_planar(scene, COARSE, quarter=True, element=element)
    f = solve_planar(scene, COARSE, quarter=False, element=element)
    assert q.meta.converged and f.meta.converged
    x, y = random_sheet_points(scene.L)
    T = scene.T
    np.testing.assert_allclose(q.sample_stress(x, y), f.sample_stress(x, y), rtol=0, atol=1e-10 * T)
    np.testing.assert_allclose(
        q.sample_displacement(x, y), f.sample_displacement(x, y), rtol=0, atol=1e-10 * T
    )
    np.testing.assert_allclose(q.energy, f.energy, rtol=1e-9)
    np.testing.assert_allclose(q.realized_tension, f.realized_tension, rtol=1e-9)
    np.testing.assert_allclose(q.diagnostics["Delta_center"], f.diagnostics["Delta_center"], rtol=1e-9)
    # The full-sheet solve is symmetric by itself: σ_xx, σ_yy even, σ_xy odd under x → −x and y → −y.
    # (Interior random points only: on a mesh line the sampled, element-wise stress is one-sided.)
    x, y = x[:-5], y[:-5]
    for sx, sy in ((-1, 1), (1, -1)):
        parity = np.array([[1.0], [1.0], [sx * sy]])
        np.testing.assert_allclose(
            f.sample_stress(sx * x, sy * y), parity * f.sample_stress(x, y), rtol=0, atol=1e-10 * T
        )


@pytest.mark.parametrize("clamp", ["clamped", "sliding"])
def test_load_control_is_rescaled_displacement_control(clamp: str) -> None:
    """Linear problem: the load-control state at T̃ equals the displacement-control state scaled by
    T̃ / T_r, with T_r the tension that displacement control realizes; U_load = −E_disp (T̃/T_r)²."""
    T = 0.01
    disp = solve_planar(Scene(L=8.0, nu=0.4, T=T, loading="displacement", clamp=clamp), COARSE)
    load = solve_planar(Scene(L=8.0, nu=0.4, T=T, loading="load", clamp=clamp), COARSE)
    k = T / disp.realized_tension
    x, y = random_sheet_points(8.0)
    np.testing.assert_allclose(load.sample_stress(x, y), k * disp.sample_stress(x, y), rtol=0, atol=1e-10 * T)
    np.testing.assert_allclose(load.diagnostics["clamp_displacement"], k * T * 8.0 / 2, rtol=1e-10)
    np.testing.assert_allclose(load.energy, -disp.energy * k**2, rtol=1e-10)
    if clamp == "clamped":
        assert disp.realized_tension > T  # clamping (u_y = 0) stiffens the sheet
    else:
        np.testing.assert_allclose(k, 1.0, rtol=1e-10)


# --- the Solution record ---------------------------------------------------------------------------


def test_solution_record_is_complete() -> None:
    scene = Scene(L=8.0, nu=0.4, T=0.01)
    sol = get_solver("fem").solve(scene, Resolution("ci", -1))
    m = sol.meta
    assert m.solver == "fem" and m.converged and m.iterations == 1 and m.residual < 1e-10
    assert m.n_dofs > 0 and m.wall_time > 0
    pts, tri = sol.points, sol.triangles
    assert pts.shape[1] == 2 and tri.shape[1] == 3 and tri.max() < pts.shape[0]
    a, b, c = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    area = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    np.testing.assert_allclose(area.sum(), scene.L * 1.0, rtol=1e-12)  # the whole sheet, for figures
    assert sol.sample_stress(np.zeros(3), np.zeros(3)).shape == (3, 3)
    assert sol.sample_displacement(np.zeros(4), np.zeros(4)).shape == (3, 4)
    with pytest.raises(ValueError):
        sol.sample_stress(np.array([scene.L]), np.array([0.0]))
    with pytest.raises(SceneError):
        solve_planar(scene.replace(state="buckling"), COARSE)


def test_mesh_budget_and_grading() -> None:
    """The quarter mesh holds a quarter of the full-sheet budget (±2 %); cells shrink towards the
    refined edges (monotone spacing) and the spacing law h ∝ (s + c)^q is reproduced for q = 1."""
    for n in (2_000, 40_000):
        for grading in (DEFAULT_GRADING, UNIFORM, Grading(q_y=1.0, c_y=0.02)):
            g = ribbon_mesh(8.0, n, grading=grading)
            assert abs(g.n_triangles - n / 4) < 0.02 * n / 4 + 4
            dx, dy = np.diff(g.xs), np.diff(g.ys)
            assert np.all(dx > 0) and np.all(dy > 0)
            assert np.all(np.diff(dx) <= 1e-12) and np.all(np.diff(dy) <= 1e-12)  # finest at x = L̃/2, y = ½
    s = graded_nodes(1.0, 50, c=0.01, q=1.0)
    h = np.diff(s)
    np.testing.assert_allclose(h[1:] / h[:-1], h[1] / h[0], rtol=1e-9)  # geometric for q = 1
    np.testing.assert_allclose(graded_nodes(1.0, 50, c=0.01, q=1.0, growth=1e-9), s, atol=1e-6)


@QUARTER
@ELEMENTS
def test_sampled_stress_is_hookes_law_of_sampled_displacement(quarter: bool, element: str) -> None:
    """sample_stress = σ(sym ∇u) of sample_displacement (central differences, away from mesh lines),
    including the mirrored quadrants of a quarter solve."""
    scene = Scene(L=8.0, nu=0.4, T=0.01, loading="load")
    sol = solve_planar(scene, COARSE, quarter=quarter, element=element)
    x, y = random_sheet_points(scene.L, 300)
    x, y = 0.98 * x[:-5], 0.98 * y[:-5]
    h = 1e-6
    u = sol.sample_displacement
    ux = (u(x + h, y) - u(x - h, y))[:2] / (2 * h)
    uy = (u(x, y + h) - u(x, y - h))[:2] / (2 * h)
    # Drop the few points whose difference stencil straddles an element edge (the gradient jumps there).
    same = np.ones_like(x, dtype=bool)
    field = sol.sample_stress.__self__
    for dx_, dy_ in ((h, 0), (-h, 0), (0, h), (0, -h)):
        xx, yy = (x + dx_, y + dy_) if not field.grid.quarter else (np.abs(x + dx_), np.abs(y + dy_))
        x0, y0 = (x, y) if not field.grid.quarter else (np.abs(x), np.abs(y))
        same &= field.locate(xx, yy) == field.locate(x0, y0)
    assert same.mean() > 0.9
    nu = scene.nu
    exx, eyy, exy = ux[0], uy[1], 0.5 * (uy[0] + ux[1])
    expected = np.array([exx + nu * eyy, eyy + nu * exx, (1 - nu) * exy]) / (1 - nu**2)
    np.testing.assert_allclose(
        sol.sample_stress(x, y)[:, same], expected[:, same], rtol=0, atol=1e-7 * scene.T
    )
