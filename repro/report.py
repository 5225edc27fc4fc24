"""The reproduction report (Markdown and HTML), rendered from the results on disk — it never re-solves.

Sections: provenance (code version, dependencies, machine); the claims × solvers table (paper value,
ours ± uncertainty, verdict, wall time, agreement); each claim's evidence; the resolution study with
observed convergence orders; the figures of ``paper_figures/``; the benchmark tables; the verdict rule.
"""

from __future__ import annotations

import datetime as _dt
import html
import importlib.util
import math
import os
import platform
import sys
from importlib import metadata
from pathlib import Path

import pandas as pd

from repro import verdict as V
from repro.claims import CLAIMS
from repro.plan import LADDER
from repro.results import Store, atomic_write_bytes, code_version
from repro.studies import (CONVERGED_REL, branch_table, gl_departure, resolution_study, tft_cross_check,
                           wrinkled_cross_check)
from solvers import SOLVER_NAMES

__all__ = ["build_report", "provenance"]

_ROOT = Path(__file__).resolve().parent.parent
_MARK = {V.PASS: "PASS", V.FAIL: "FAIL", V.INCONCLUSIVE: "INCONCLUSIVE", V.SKIPPED: "skipped"}


def provenance() -> dict[str, str]:
    """Code version, dependency versions, machine."""
    out = {"code version": code_version(), "python": sys.version.split()[0],
           "machine": f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores".strip(),
           "platform": platform.platform(), "generated": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    try:
        import subprocess

        out["git commit"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=_ROOT, capture_output=True,
                                           text=True, timeout=5).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        out["git commit"] = "unknown"
    for pkg in ("numpy", "scipy", "scikit-fem", "pandas", "matplotlib", "scikit-sparse"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _fmt(v: float, u: float | None = None) -> str:
    if v is None or not isinstance(v, (int, float)) or not math.isfinite(v):
        return "—"
    s = f"{v:.4g}"
    if u is not None and isinstance(u, (int, float)) and math.isfinite(u):
        s += f" ± {u:.2g}"
    return s


def _claims_table(df: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for c in CLAIMS:
        row = {"claim": c.id, "source": c.source, "paper": f"{c.fit}: {c.paper_value:.4g} (tol {c.tolerance:.2g})"}
        agree = ""
        for s in SOLVER_NAMES:
            r = df[(df.claim == c.id) & (df.solver == s)]
            if r.empty:
                row[s] = "not run"
                continue
            r = r.iloc[0]
            row[s] = (f"{_fmt(r.value, r.uncertainty)} **{_MARK.get(r.verdict, r.verdict)}**"
                      + (f" ({r.wall_time:.1f} s)" if r.verdict != V.SKIPPED else f" ({r.reason})"))
            agree = r.agreement if isinstance(r.agreement, str) and r.agreement else agree
        row["agreement"] = agree
        rows.append(row)
    return pd.DataFrame(rows)


def _provenance_warnings(store: Store) -> str:
    """Rows whose tier or code version differs from what is rendered, listed visibly (issue: a verdict
    of old code must never read as current)."""
    from repro.execute import versions

    warnings = store.check_provenance(versions())
    if not warnings:
        return "Every stored row is of this tier and of the current code version.\n"
    return "**Provenance warnings** (these rows are shown, but were not computed by the current code):\n\n" + \
        "\n".join(f"- {w}" for w in warnings) + "\n"


def _default_wrinkled(tier: str):
    from repro.scenes import SCENE_SETS

    return SCENE_SETS["wrinkle_T_sweep"].base_for(tier)


def _figures(store: Store, out: Path) -> list[tuple[str, Path]]:
    figs = []
    for script in sorted((_ROOT / "paper_figures").glob("fig_*.py")):
        spec = importlib.util.spec_from_file_location(script.stem, script)
        mod = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(mod)
            path = mod.make(store, out)
        except ImportError as exc:  # matplotlib is an optional extra
            print(f"figure {script.name} skipped: {exc}", file=sys.stderr)
            continue
        if path is not None:
            figs.append((getattr(mod, "CAPTION", script.stem), Path(path)))
    return figs


def _md_table(df: pd.DataFrame) -> str:
    if df.empty:
        return "_(nothing stored yet)_\n"
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(str(r[c]).replace("|", "\\|").replace("\n", " ") for c in cols) + " |")
    return "\n".join(lines) + "\n"


def build_report(store: Store, out: Path | str, tier: str) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` (with figures) into ``out``; return their paths."""
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    claims = store.claims()
    obs = store.observations()
    prov = provenance()
    figs = _figures(store, out / "figures")
    table = _claims_table(claims) if not claims.empty else pd.DataFrame()
    counts = claims.verdict.value_counts().to_dict() if not claims.empty else {}
    study = resolution_study(obs)
    md = [f"# ribbon-repro — reproduction report (tier `{tier}`)\n",
          "Xin & Davidovitch, *Stretching Hookean ribbons, Part II* — its claims, Part I's baselines and the "
          "Cerda–Mahadevan model, each checked against two independent solvers (`fem`: scikit-fem; `dmesh`: "
          "discrete triangulated-mesh energy minimizer).\n",
          "## Provenance\n", _md_table(pd.DataFrame([prov])), _provenance_warnings(store),
          f"Resolution ladder: levels {LADDER} of tier `{tier}` (each level ×4 triangles); "
          "uncertainty u = √(u_fit² + u_disc²).\n",
          "## Verdicts\n", " · ".join(f"{_MARK.get(k, k)}: {v}" for k, v in sorted(counts.items())) + "\n",
          _md_table(table), "\n## Evidence per claim\n"]
    for c in CLAIMS:
        md.append(f"### `{c.id}` — {c.source}\n\n{c.statement}  \nTolerance: {c.tolerance:g} — {c.tolerance_why}."
                  + (f"  \n**Refuted by our numerics ({', '.join(c.refuted_by)}):** {c.refuted}" if c.refuted else "") + "\n")
        for _, r in claims[claims.claim == c.id].iterrows() if not claims.empty else []:
            md.append(f"- **{r.solver}**: {_MARK.get(r.verdict, r.verdict)} — {r.reason}"
                      + (f"; value {_fmt(r.value, r.uncertainty)} (fit {_fmt(r.u_fit)}, discretization {_fmt(r.u_disc)})"
                         if isinstance(r.value, float) and math.isfinite(r.value) else "")
                      + (f"; {r.evidence}" if isinstance(r.evidence, str) and r.evidence else "")
                      + (f"; {r.agreement_text}" if r.agreement in ("agree", "disagree") else ""))
        md.append("")
    md += ["## Resolution study (default scene, L̃ = 8, ν = 0.4, T̃ = 0.01)\n",
           "Values on the claim ladder, the observed order of convergence p = log₂(|f₂−f₁|/|f₃−f₂|) and the "
           "grid-convergence-index error of the finest level.\n", "### Planar state\n", _md_table(study),
           "### Buckling threshold\n", _md_table(resolution_study(obs, "buckling", ("eps_c", "mode_wavelength"))),
           "### Tension field\n",
           _md_table(resolution_study(obs, "tension_field", ("x_star_mid", "U", "delta_center", "min_principal_over_T"))),
           "### Tension field: do the two routes agree?\n",
           "x*_TFT, the energy gain and Δ̃_TFT(0) per solver (finest converged level ± GCI error of the three "
           f"finest; converged iff that error ≤ {CONVERGED_REL:g} of the value, the paper's App. A criterion), "
           "and the agreement rule of the verdicts.\n",
           _md_table(tft_cross_check(obs)),
           "### Wrinkled state\n",
           _md_table(resolution_study(obs, "wrinkled", ("wrinkle_wavelength", "wrinkle_amplitude", "U",
                                                       "peak_compression_mid", "rows_per_wavelength"),
                                      scene=_default_wrinkled(tier))),
           "### Wrinkled state: do the two solvers agree?\n",
           "λ, A, U − U_TFT and the peak compression of the shared wrinkled scenes, per solver (finest level ± "
           "GCI error of its ladder), and the agreement rule.  NOTE: `dmesh` is compared at the claim's T̃ "
           "(no small-strain twin for wrinkled scenes: README, \"Agreement\").\n",
           _md_table(wrinkled_cross_check(obs)),
           "### Wrinkled state: every distinct minimum (branch study)\n",
           "Each start of the branch-study scenes (`Scene.start`) and each parity a solver reduced to, with its "
           "energy, λ, wrinkle count and full-space Hessian certificate.  The claims use the default start.\n",
           _md_table(branch_table(obs))]
    md += ["\n## Geometric nonlinearity: departure from linear elasticity against T̃\n",
           "Each cell: value (relative departure from the smallest T̃).  `fem` solves linear plane-stress "
           "elasticity (exactly linear in T̃); `dmesh` integrates the Green–Lagrange strain, as Surface "
           "Evolver's `linear_elastic` does, so it departs at O(T̃).\n", _md_table(gl_departure(obs))]
    md.append("\n## Figures\n")
    for cap, p in figs:
        md.append(f"![{cap}](figures/{p.name})\n\n*{cap}*\n")
    wp = store.table("work_precision")
    if not wp.empty:
        from repro.workprecision import time_to

        md.append("## Error against run time (`python -m repro bench`)\n")
        md.append("Reference: Richardson extrapolation of the three finest levels; see the work–precision figures.\n")
        tt = time_to(wp, 1e-2).merge(time_to(wp, 1e-3), on=["solver", "state", "observable"])
        md.append(_md_table(tt))
    ext = store.table("extremes")
    if not ext.empty:
        md.append("## Stiff and extreme scenes (`python -m repro extremes`)\n")
        md.append(_md_table(ext[["extreme", "solver", "level", "outcome", "wall_time", "expectation", "detail"]]
                            .assign(wall_time=lambda d: d.wall_time.map(lambda t: f"{t:.1f} s"))))
    bench = sorted((_ROOT / "benchmarks").glob("RESULTS_*.md"))
    if bench:
        md.append("## Benchmarks (cost and accuracy; `benchmarks/`, rerun with the command in each section)\n")
        for b in bench:
            md.append(b.read_text().replace("\n# ", "\n### ").replace("\n## ", "\n#### ") + "\n")
    md += ["## Verdict rule\n", V.RULES + "\n"]
    text = "\n".join(md)
    md_path, html_path = out / "report.md", out / "report.html"
    atomic_write_bytes(md_path, text.encode())
    atomic_write_bytes(html_path, _html(text, table, prov, figs, tier).encode())
    return md_path, html_path


def _html(md_text: str, table: pd.DataFrame, prov: dict, figs: list, tier: str) -> str:
    """A self-contained HTML page: the claims table as a real table, the rest as preformatted text."""
    parts = ["<!doctype html><meta charset='utf-8'><title>ribbon-repro report</title>",
             "<style>body{font-family:sans-serif;max-width:1200px;margin:auto}td,th{border:1px solid #ccc;"
             "padding:3px;font-size:13px}table{border-collapse:collapse}pre{white-space:pre-wrap}</style>",
             f"<h1>ribbon-repro — reproduction report (tier {html.escape(tier)})</h1>",
             pd.DataFrame([prov]).to_html(index=False), "<h2>Claims</h2>"]
    if not table.empty:
        t = table.copy()
        for s in SOLVER_NAMES:
            if s in t:
                t[s] = t[s].str.replace("**", "", regex=False)
        parts.append(t.to_html(index=False, escape=True))
    for cap, p in figs:
        parts.append(f"<figure><img src='figures/{html.escape(p.name)}' width='900'><figcaption>{html.escape(cap)}"
                     "</figcaption></figure>")
    parts.append("<h2>Full text</h2><pre>" + html.escape(md_text) + "</pre>")
    return "\n".join(parts)
