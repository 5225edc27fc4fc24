"""Fields out: every stored solution's fields as a VTK unstructured grid (``.vtu``), to open in ParaView.

``python -m repro export`` reads the fields each solve stored beside its row (``<tier>/fields/<row
key>.npz``, ``repro.execute.solution_fields``) and writes one ``<out>/<row key>.vtu`` per stored row,
through ``meshio`` (optional extra ``export``: ``pip install -e ".[export]"``), plus ``index.csv``
(file, row key, solver, state, scene, level, triangles, status) to find a scene among the files.

Each file holds the solver's own mesh in the reference configuration (z = 0; a quarter sheet where the
solver solves one), with

- point data: ``u_x``, ``u_y``, ``zeta`` (units of W) and ``displacement`` = (u_x, u_y, ζ), for
  ParaView's *Warp By Vector*; for buckling also ``mode_<k>`` (ζ of mode k, max |ζ_k| = 1);
- cell data: ``sigma_xx``, ``sigma_yy``, ``sigma_xy`` (units of Y, thickness-integrated) at the
  triangle centroids; for the tension field ``zone`` (0 slack, 1 wrinkled, 2 taut);
- field data (buckling): ``eps_eigenvalues``, the ε-eigenvalues of the modes (ε_c first).

An array a solver does not provide is absent (dmesh buckling: the modes only, no prestress field).

Rows are selected by name ``<solver>-<state>`` (``fem-planar``, ``dmesh-tension_field``, as
``python -m repro bench`` does) with a pytest-style ``-k`` expression, and by ``--level``; only the
latest row per scene and resolution is exported (older code versions are history).  A row without a
stored field (stored before fields were kept, a failed solve, a solution without a mesh) is listed as
missing, not an error.

What keeping the fields costs (ci tier, measured 2026-12-15 on the 2-core machine at load ≈ 8, lossless
float64 arrays in a compressed ``.npz``; sampling = ``solution_fields``, write = ``Store.put_field``):

    solver state          level  solve s  sample s  write s  field kB  profiles kB   points  triangles
    fem    planar            +0     0.49     0.029    0.039       213           24     5587      10800
    dmesh  planar            +0     0.12     0.030    0.016        88           24     1462       2702
    dmesh  planar            +2     4.78     0.569    0.317      1378           24    22144      43400
    fem    buckling          +0    16.6      0.102    0.088       344           30     5587      10800
    dmesh  buckling          +1    18.5      0.868    0.158      1192           35    22115      43344
    fem    tension_field     +0    27.9      0.084    0.048       232           62     5643      10816
    dmesh  tension_field     +1    60.1      0.382    0.175      1597           33    22115      43344
    dmesh  tension_field     +2   571        2.83     1.19       6339           33    87687     173600

About 1 % of a solve's time (more, in relative terms, only for sub-second planar solves: 0.01–0.07 s
each), and a field is 4–200 × its row's profiles.  Estimated from these sizes and the 332 solves of the
ci claim sweep (the wrinkled fields taken as large as the tension field's on the same mesh): ≈ 0.3 GB,
most of it the dmesh tension-field and wrinkled solves on ci +2.  A field grows with the mesh (×4–5 per
level), so a paper-tier dmesh tension-field field would be of the order of 0.4 GB (not measured).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import pandas as pd

from repro.archive import clean_temporaries
from repro.results import ResultsCorrupt, Store, atomic_write_bytes

__all__ = ["FORMATS", "ExportError", "ExportReport", "row_name", "select_rows", "field_mesh", "export_fields"]

#: ``--format`` values (meshio writes many more; VTU is what ParaView opens with every array named).
FORMATS = ("vtu",)
_POINT = ("u_x", "u_y", "zeta")
_CELL = ("sigma_xx", "sigma_yy", "sigma_xy", "zone")


class ExportError(RuntimeError):
    """Export cannot run (meshio not installed, an unknown format)."""


@dataclass
class ExportReport:
    """What an export did: the files written, and the rows without a stored field (key, reason)."""

    written: list[Path] = field(default_factory=list)
    missing: list[tuple[str, str]] = field(default_factory=list)
    index: Path | None = None


def _meshio() -> Any:
    try:
        import meshio
    except ImportError:
        raise ExportError('export needs the optional extra "export" (meshio): '
                          'pip install -e ".[export]"') from None
    return meshio


def row_name(row: dict[str, Any] | pd.Series) -> str:
    """The name ``-k`` matches for an observation row: ``<solver>-<state>``."""
    return f"{row['solver']}-{row['state']}"


def select_rows(store: Store, expr: str | None = None, solvers: Iterable[str] | None = None,
                levels: Iterable[int] | None = None) -> pd.DataFrame:
    """The latest observation rows whose name ``<solver>-<state>`` matches ``expr``, of ``solvers`` and
    ``levels`` (None: all)."""
    from repro.kexpr import matches

    df = store.observations(latest=True)
    if df.empty:
        return df
    keep = pd.Series(True, index=df.index)
    if expr:
        keep &= np.array([matches(expr, row_name(r)) for _, r in df.iterrows()], dtype=bool)
    if solvers is not None:
        keep &= df["solver"].astype(str).isin(set(solvers))
    if levels is not None:
        keep &= df["level"].astype(int).isin({int(v) for v in levels})
    return df[keep]


def field_mesh(arrays: dict[str, np.ndarray]) -> Any:
    """The ``meshio.Mesh`` of a stored field (see the module docstring for its arrays)."""
    meshio = _meshio()
    pts = np.asarray(arrays["points"], dtype=float)
    points = np.column_stack([pts[:, 0], pts[:, 1], np.zeros(len(pts))])
    point_data = {k: np.asarray(arrays[k], dtype=float) for k in _POINT if k in arrays}
    if all(k in arrays for k in _POINT):
        point_data["displacement"] = np.column_stack([arrays[k] for k in _POINT]).astype(float)
    point_data.update({k: np.asarray(v, dtype=float) for k, v in arrays.items() if k.startswith("mode_")})
    cell_data = {k: [np.asarray(arrays[k])] for k in _CELL if k in arrays}
    field_data = {k: np.asarray(arrays[k], dtype=float) for k in ("eps_eigenvalues",) if k in arrays}
    return meshio.Mesh(points, [("triangle", np.asarray(arrays["triangles"], dtype=np.int64))],
                       point_data=point_data, cell_data=cell_data, field_data=field_data)


def _missing_reason(row: pd.Series) -> str:
    if str(row.get("status")) == "error":
        return f"the solve failed ({str(row.get('message', ''))[:80]})"
    return "no field stored: the row was stored before fields were kept, or the solution has no mesh"


def export_fields(store: Store, out: Path | str, expr: str | None = None,
                  solvers: Iterable[str] | None = None, levels: Iterable[int] | None = None,
                  fmt: str = "vtu") -> ExportReport:
    """Write one ``<out>/<row key>.<fmt>`` per selected row that has a stored field, and ``index.csv``."""
    if fmt not in FORMATS:
        raise ExportError(f"--format must be one of {FORMATS}, got {fmt!r}")
    meshio = _meshio()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    clean_temporaries([out], time.time())  # the temporaries a killed export left (ours only)
    report = ExportReport()
    index = []
    for _, row in select_rows(store, expr, solvers, levels).iterrows():
        key = str(row["key"])
        try:
            arrays = store.field(key)
        except ResultsCorrupt as exc:  # one damaged archive must not stop the export of the others
            report.missing.append((key, str(exc)))
            continue
        if not arrays:
            report.missing.append((key, _missing_reason(row)))
            continue
        path = out / f"{key}.{fmt}"
        # meshio writes to a path; written beside the target and moved over it, so that a file ParaView
        # has open is replaced whole, never seen half-written
        tmp = out / f".{key}.tmp.{fmt}"
        try:
            meshio.write(tmp, field_mesh(arrays), file_format="vtu")
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)
        report.written.append(path)
        index.append({"file": path.name, "key": key, "solver": row["solver"], "state": row["state"],
                      **{k: row.get(k) for k in ("L", "nu", "T", "eps", "loading", "clamp", "tier", "level",
                                                 "n_triangles", "status", "converged", "code_version")},
                      "n_points": len(arrays["points"]), "n_cells": len(arrays["triangles"])})
    if index:
        report.index = out / "index.csv"
        atomic_write_bytes(report.index, pd.DataFrame(index).to_csv(index=False).encode())
    return report
