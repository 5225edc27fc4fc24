"""Fields out: each solve's field stored beside its row, written as .vtu by ``python -m repro export`` and
read back with meshio (points, cells, point and cell data equal to the stored arrays)."""

from __future__ import annotations

import dataclasses

import sys
from pathlib import Path

import numpy as np
import pytest

from repro import cli
from repro import run as R
from repro.claims import by_id
from repro.execute import ZONE_SLACK, ZONE_TAUT, ZONE_WRINKLED, solve_and_observe, solution_fields
from repro.plan import Job
from repro.results import ResultsCorrupt, Store
from solvers.api import Resolution, Scene
from tests.repro.fakes import FakeSolver

__all__ = ["MeshFake", "use_fake"]


class MeshFake(FakeSolver):
    """The fake solver with a mesh: a structured triangulation of the quarter sheet [0, L̃/2] × [0, ½]."""

    def solve(self, scene, resolution):  # type: ignore[no-untyped-def]
        sol = super().solve(scene, resolution)
        nx, ny = 6 + resolution.level + 2, 3
        x, y = np.meshgrid(np.linspace(0, scene.L / 2, nx + 1), np.linspace(0, 0.5, ny + 1), indexing="ij")
        idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
        a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
        return dataclasses.replace(sol, points=np.column_stack([x.ravel(), y.ravel()]),
                                   triangles=np.concatenate([np.column_stack([a, b, c]),
                                                             np.column_stack([a, c, d])]))


def use_fake(monkeypatch: pytest.MonkeyPatch, fake: FakeSolver) -> None:
    """The fake solver everywhere the harness looks a solver up, and a pinned code version (as
    ``tests/repro/test_results.py::_use_fake``)."""
    from repro import evaluate, observe_job, plan, versions

    for mod in (R, plan, observe_job, evaluate):
        monkeypatch.setattr(mod, "get_solver", lambda name: fake)
    monkeypatch.setattr(versions, "code_version", lambda solver=None: "pinned")


def _sweep(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Store:
    use_fake(monkeypatch, MeshFake())
    store = Store(tmp_path / "res" / "ci")
    R.run_jobs(store, R.jobs_for([by_id("plane_linear_in_load")], ["fem"], "ci"), quiet=True)
    return store


def test_field_is_stored_beside_each_row(tmp_path, monkeypatch):
    store = _sweep(tmp_path, monkeypatch)
    rows = store.observations()
    assert len(rows) == 9
    for _, row in rows.iterrows():
        f = store.field(row["key"])
        assert f["points"].shape[1] == 2 and f["triangles"].shape[1] == 3
        # nodal displacement at the points, stress at the centroids: the fake's analytic fields
        assert np.allclose(f["u_x"], row["T"] * f["points"][:, 0])
        assert np.allclose(f["u_y"], -row["nu"] * row["T"] * f["points"][:, 1])
        assert np.allclose(f["sigma_xx"], row["T"]) and f["sigma_yy"].shape == (len(f["triangles"]),)


def test_damaged_field_is_refused(tmp_path):
    store = Store(tmp_path / "ci")
    store.put_field("a", {"points": np.zeros((3, 2)), "triangles": np.array([[0, 1, 2]])})
    assert set(store.field("a")) == {"points", "triangles"} and store.field("missing") == {}
    path = tmp_path / "ci" / "fields" / "a.npz"
    path.write_bytes(path.read_bytes()[:20])
    with pytest.raises(ResultsCorrupt, match="a.npz is damaged"):
        store.field("a")


def test_vtu_reads_back_with_the_stored_arrays(tmp_path, monkeypatch, capsys):
    meshio = pytest.importorskip("meshio", reason="the export extra (meshio) is not installed")
    store = _sweep(tmp_path, monkeypatch)
    out = tmp_path / "vtu"
    assert cli.main(["export", "-k", "fem-planar", "--results", str(tmp_path / "res"),
                     "--out", str(out)]) == 0
    assert "9 files written" in capsys.readouterr().out
    index = __import__("pandas").read_csv(out / "index.csv")
    assert len(index) == 9 and set(index.state) == {"planar"}
    for key in store.observations().key:
        f = store.field(key)
        m = meshio.read(out / f"{key}.vtu")
        assert np.array_equal(m.points[:, :2], f["points"]) and not m.points[:, 2].any()
        assert [c.type for c in m.cells] == ["triangle"] and np.array_equal(m.cells[0].data, f["triangles"])
        for k in ("u_x", "u_y", "zeta"):
            assert np.array_equal(m.point_data[k], f[k])
        assert np.array_equal(m.point_data["displacement"], np.column_stack([f["u_x"], f["u_y"], f["zeta"]]))
        for k in ("sigma_xx", "sigma_yy", "sigma_xy"):
            assert np.array_equal(m.cell_data[k][0], f[k])


def test_real_tension_field_zones_read_back(tmp_path):
    """A real (cheap) fem tension-field solve: its zones and stresses survive the round trip."""
    meshio = pytest.importorskip("meshio", reason="the export extra (meshio) is not installed")
    from repro.export import field_mesh

    job = Job("fem", Scene(state="tension_field"), Resolution("ci", -2))
    fields: dict = {}
    row, _ = solve_and_observe(job, fields)
    assert row["status"] == "ok" and row["converged"]
    zone = fields["zone"]
    assert zone.dtype == np.int8 and set(np.unique(zone)) <= {ZONE_SLACK, ZONE_WRINKLED, ZONE_TAUT}
    assert ZONE_WRINKLED in zone and ZONE_TAUT in zone  # the wrinkled centre and the taut clamps
    meshio.write(tmp_path / "tf.vtu", field_mesh(fields))
    m = meshio.read(tmp_path / "tf.vtu")
    assert np.array_equal(m.cell_data["zone"][0], zone)
    assert np.array_equal(m.cell_data["sigma_yy"][0], fields["sigma_yy"])
    assert np.array_equal(m.point_data["zeta"], fields["zeta"])


def test_fields_do_not_change_the_row(monkeypatch):
    """``solve_and_observe`` gives the same row and profiles whether or not it keeps the field."""
    monkeypatch.setattr("repro.observe_job.get_solver", lambda name: MeshFake())
    job = Job("fem", Scene(), Resolution("ci", -1))
    fields: dict = {}
    row1, prof1 = solve_and_observe(job)
    row2, prof2 = solve_and_observe(job, fields)
    assert row1 == row2 and prof1.keys() == prof2.keys()
    assert all(np.array_equal(prof1[k], prof2[k]) for k in prof1)
    assert fields.keys() >= {"points", "triangles", "u_x", "sigma_xy"}
    # a solution without a mesh (the plain fake) keeps no field, and its row is the same
    monkeypatch.setattr("repro.observe_job.get_solver", lambda name: FakeSolver())
    fields = {}
    assert solve_and_observe(job, fields)[0] == row1 and fields == {}
    assert solution_fields(FakeSolver().solve(Scene(), Resolution("ci", -1))) == {}


def test_missing_fields_are_reported_not_errors(tmp_path, monkeypatch, capsys):
    pytest.importorskip("meshio", reason="the export extra (meshio) is not installed")
    store = _sweep(tmp_path, monkeypatch)
    old = store.observations().key.iloc[0]
    (tmp_path / "res" / "ci" / "fields" / f"{old}.npz").unlink()  # as a row stored before fields were kept
    out = tmp_path / "vtu"
    assert cli.main(["export", "--results", str(tmp_path / "res"), "--out", str(out), "--level", "0"]) == 0
    cap = capsys.readouterr()
    level0 = set(store.observations().query("level == 0").key)
    assert {p.stem for p in out.glob("*.vtu")} == level0 - {old}
    assert ("missing field" in cap.err) == (old in level0)
    # a damaged archive is reported as missing too, and the others are written
    damaged = sorted(level0 - {old})[0]
    path = tmp_path / "res" / "ci" / "fields" / f"{damaged}.npz"
    path.write_bytes(path.read_bytes()[:30])
    assert cli.main(["export", "--results", str(tmp_path / "res"), "--out", str(out), "--level", "0"]) == 0
    err = capsys.readouterr().err
    assert f"missing field: {damaged}: " in err and f"{damaged}.npz is damaged" in err
    # nothing to write at all: exit 3, and why
    for p in (tmp_path / "res" / "ci" / "fields").iterdir():
        p.unlink()
    assert cli.main(["export", "--results", str(tmp_path / "res"), "--out", str(out)]) == cli.EXIT_RESULTS
    assert "has a stored field" in capsys.readouterr().err


def test_empty_selection_and_missing_meshio_are_one_line(tmp_path, monkeypatch, capsys):
    _sweep(tmp_path, monkeypatch)
    res = ["--results", str(tmp_path / "res")]
    assert cli.main(["export", "-k", "dmesh", *res]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "\n" not in err.strip() and "selected no stored row" in err and "fem-planar (9)" in err
    monkeypatch.setitem(sys.modules, "meshio", None)  # as if not installed
    assert cli.main(["export", *res]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "\n" not in err.strip() and 'extra "export"' in err and 'pip install -e ".[export]"' in err
