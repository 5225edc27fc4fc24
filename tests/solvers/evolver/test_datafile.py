"""The pieces of the se solver that need no binary: the datafile, the kinematics, the mirror expansion.

These run without ``evolver`` (marked ``needs_no_evolver``), so CI checks them either way.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from solvers.evolver.datafile import SheetModel, edge_table, write_datafile
from solvers.evolver.fields import free_mask
from solvers.evolver.kinematics import displacement_gradient, facet_energy, green_lagrange, nodal_gradient
from solvers.evolver.mesh import full_mesh, quarter_mesh
from solvers.evolver.tension_field import expand

pytestmark = pytest.mark.needs_no_evolver


def _model(quarter: bool, loading: str = "load", clamp: str = "clamped", planar: bool = True) -> SheetModel:
    X, tri = quarter_mesh(8.0, 680) if quarter else full_mesh(8.0, 680)
    return SheetModel(X, tri, np.zeros((X.shape[0], 3)), 8.0, 0.4, 0.01, loading, clamp, quarter, planar)


def test_edge_loops_close_and_follow_the_triangle_orientation() -> None:
    _, tri = full_mesh(8.0, 680)
    edges, fe = edge_table(tri)
    for t, loop in zip(tri[:50], fe[:50]):
        verts = [edges[abs(e) - 1][::1 if e > 0 else -1] for e in loop]
        assert [v[0] for v in verts] == list(t) and [v[1] for v in verts] == [t[1], t[2], t[0]]
    assert edges.shape[0] == len({tuple(sorted(e)) for t in tri
                                  for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))})


@pytest.mark.parametrize("quarter", [True, False])
def test_datafile_declares_clamps_load_and_zero_tension(quarter: bool) -> None:
    m = _model(quarter)
    txt = write_datafile(m)
    assert txt.count(" tension 0 ") == m.triangles.shape[0]
    assert "optimizing_parameter grip" in txt and "method linear_elastic global" in txt
    weights = [float(w) for w in re.findall(r" wload ([-0-9.e]+)", txt)]
    n_clamps = 1 if quarter else 2
    assert sum(weights) == pytest.approx(m.clamp_width * n_clamps, rel=1e-14)
    vlines = txt.split("\nvertices\n")[1].split("\n\nedges")[0].splitlines()
    on_grip = [ln for ln in vlines if re.search(r"constraint [0-9,]*\b1\b", ln)]
    assert len(on_grip) == m.right.size + m.left.size


def test_displacement_control_fixes_the_grip() -> None:
    txt = write_datafile(_model(True, loading="displacement"))
    assert "parameter grip = 0.040000000000000001" in txt and "optimizing_parameter" not in txt
    assert "quantity work" not in txt


def test_free_mask_matches_the_constraints() -> None:
    m = _model(True, planar=False)
    f = free_mask(m)
    assert not f[m.right].any()  # clamped: x tied to the grip, y and ζ fixed
    on_x0 = np.abs(m.X[:, 0]) < 1e-9
    assert not f[on_x0, 0].any() and f[on_x0 & (m.X[:, 1] > 0), 1].all() and f[on_x0, 2].all()
    s = _model(True, clamp="sliding", planar=False)
    sliding_clamp = s.right[s.X[s.right, 1] > 1e-9]  # u_y free on a sliding clamp (off the mirror line)
    assert free_mask(s)[sliding_clamp, 1].all()


def test_nodal_gradient_is_the_derivative_of_the_energy() -> None:
    X, tri = full_mesh(2.0, 64)
    rng = np.random.default_rng(2)
    u, d = rng.normal(size=(X.shape[0], 3)) * 0.05, rng.normal(size=(X.shape[0], 3))

    def E(v: np.ndarray) -> float:
        H, A = displacement_gradient(X, tri, v)
        return float(facet_energy(green_lagrange(H), A, 0.4).sum())

    h = 1e-6
    fd = (E(u + h * d) - E(u - h * d)) / (2 * h)
    assert fd == pytest.approx(float((nodal_gradient(X, tri, u, 0.4) * d).sum()), rel=1e-7)


def test_energy_is_invariant_under_a_rigid_rotation() -> None:
    X, tri = full_mesh(2.0, 64)
    rng = np.random.default_rng(4)
    u = rng.normal(size=(X.shape[0], 3)) * 0.03
    x = np.column_stack([X, np.zeros(X.shape[0])]) + u
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    u_rot = x @ q.T - np.column_stack([X, np.zeros(X.shape[0])])
    e = [facet_energy(green_lagrange(displacement_gradient(X, tri, v)[0]),
                      displacement_gradient(X, tri, v)[1], 0.4).sum() for v in (u, u_rot)]
    assert e[1] == pytest.approx(e[0], rel=1e-10)


def test_expand_mirrors_with_the_parities_of_the_symmetric_subspace() -> None:
    Xq, _ = quarter_mesh(8.0, 680)
    Xf, _ = full_mesh(8.0, 680)
    uq = np.column_stack([Xq[:, 0] * 2.0, Xq[:, 1] * 3.0, 1.0 + Xq[:, 0] ** 2 + Xq[:, 1] ** 2])
    uf = expand(Xq, uq, Xf)
    assert np.allclose(uf, np.column_stack([Xf[:, 0] * 2.0, Xf[:, 1] * 3.0,
                                            1.0 + Xf[:, 0] ** 2 + Xf[:, 1] ** 2]))
