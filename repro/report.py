"""The reproduction report (Markdown and HTML), rendered from the results on disk — it never re-solves.

Sections: provenance (code version, dependencies, machine); the claims × solvers table (paper value,
ours ± uncertainty, verdict, wall time, agreement); each claim's evidence; the resolution study with
observed convergence orders; the figures of ``paper_figures`` (its ``FIGURES`` list) and a fit plot per
claim (``paper_figures.fits``); the benchmark tables; the verdict rule.  The Markdown is for CI logs; the
HTML page (``repro.report_html``) is the one to read: self-contained, colour-coded, filterable, with each
claim linked to its evidence, its fit and its figures.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import platform
import sys
import time
from importlib import metadata
from pathlib import Path

import pandas as pd

from repro import verdict as V
from repro.branches import BRANCH_LEVEL
from repro.claims import CLAIMS
from repro.plan import LADDER
from repro.report_archive import archive_section
from repro.report_html import Figure, render
from repro.archive import clean_temporaries
from repro.results import ResultsCorrupt, Store, atomic_write_bytes
from repro.versions import code_version, code_versions
from repro.states import STATES, TENSION_FIELD, WRINKLED
from repro.studies import (
    CONVERGED_REL,
    branch_rows,
    branch_summary,
    gl_departure,
    resolution_study,
    tft_cross_check,
    time_to,
    wrinkled_cross_check,
)
from solvers import SOLVER_NAMES

__all__ = ["build_report", "provenance"]

_ROOT = Path(__file__).resolve().parent.parent
_MARK = {V.PASS: "PASS", V.FAIL: "FAIL", V.INCONCLUSIVE: "INCONCLUSIVE", V.SKIPPED: "skipped"}


def provenance() -> dict[str, str]:
    """Code version, dependency versions, machine."""
    out = {"code version": code_version(), "python": sys.version.split()[0],
           "machine": f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores".strip(),
           "platform": platform.platform(),
           "generated": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    try:
        import subprocess

        out["git commit"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=_ROOT,
                                           capture_output=True, text=True,
                                           timeout=5).stdout.strip() or "unknown"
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
        row = {"claim": c.id, "source": c.source,
               "paper": f"{c.fit}: {c.paper_value:.4g} (tol {c.tolerance:.2g})"}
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


def _provenance_warnings(store: Store, warnings: list[str]) -> str:
    """Rows whose tier or code version differs from what is rendered, listed visibly (issue: a verdict
    of old code must never read as current)."""
    if not warnings:
        return "Every stored row is of this tier and of the current code version.\n"
    return ("**Provenance warnings** (these rows are shown, but were not computed by the current code):"
            "\n\n" + "\n".join(f"- {w}" for w in warnings) + "\n")


#: The entry-point group of figure sets (pyproject.toml registers ``paper_figures`` in it): the report
#: draws the sets that are installed and imports none by name, so the figures stand on the stored
#: results and ``repro`` never imports them (issue 21).  A set is a module with ``FIGURES`` (modules with
#: ``main(store, out)``, ``CAPTION``, ``CLAIMS``) and ``fit_plot(store, claim_id, out)``.
FIGURE_GROUP = "ribbon_repro.figures"


def figure_sets() -> tuple[list, str]:
    """(the installed figure sets, why there are none or "")."""
    sets, why = [], ""
    for ep in metadata.entry_points(group=FIGURE_GROUP):
        try:
            sets.append(ep.load())
        except ImportError as exc:  # the figures' own dependencies (matplotlib: extra ``figures``)
            why = f"figures skipped: figure set {ep.name!r} cannot be loaded: {exc}"
    if not sets and not why:
        why = (f"figures skipped: no figure set is installed (entry points {FIGURE_GROUP!r}; "
               "`pip install -e .` registers paper_figures)")
    return sets, why


def _figures(store: Store, out: Path, loaded: tuple[list, str] | None = None
             ) -> tuple[list[Figure], list[str]]:
    """Draw every figure of the installed figure sets that has its data; (drawn, one line per failure).
    ``loaded``: ``figure_sets()`` if the caller has it already.

    A figure that raises is reported in the report, not fatal: the report of a long run must still be
    written (the figures' smoke test, tests/repro/test_figures.py, is where a failure turns CI red)."""
    from repro.accelerators import figures_missing

    why = figures_missing()  # without matplotlib the section says why it is empty, data stored or not
    sets, no_sets = loaded if loaded is not None else figure_sets()
    why = why or no_sets
    if why:
        print(why, file=sys.stderr)
        return [], [why]
    figs, failed = [], []
    for mod in (m for fs in sets for m in fs.FIGURES):
        name = mod.__name__.rsplit(".", 1)[-1]
        try:
            path = mod.main(store, out)
        except ImportError as exc:
            print(f"figure {name} skipped: {exc}", file=sys.stderr)
            return figs, [f"figures skipped: {exc}"]
        except ResultsCorrupt as exc:  # a deleted or damaged profile: say which figure, and why
            print(f"figure {name} not drawn: {exc}", file=sys.stderr)
            failed.append(f"figure {name} not drawn: {exc}")
            continue
        except Exception as exc:  # noqa: BLE001 — see the docstring
            print(f"figure {name} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
            failed.append(f"figure {name} failed: {type(exc).__name__}: {exc}")
            continue
        if path is not None:
            figs.append(Figure(name, mod.CAPTION, Path(path), tuple(mod.CLAIMS)))
    return figs, failed


def _fit_plots(store: Store, out: Path, loaded: tuple[list, str] | None = None) -> dict[str, Path]:
    """The fit plot of every claim with a stored number (each figure set's ``fit_plot``), by claim id;
    ``loaded`` as for ``_figures``."""
    sets, why = loaded if loaded is not None else figure_sets()
    if why:
        print(why.replace("figures skipped", "fit plots skipped"), file=sys.stderr)
    plots: dict[str, Path] = {}
    for fit_plot in (fs.fit_plot for fs in sets):
        for c in CLAIMS:
            if c.id in plots:
                continue
            try:
                path = fit_plot(store, c.id, out)
            except ImportError as exc:
                print(f"fit plots skipped: {exc}", file=sys.stderr)
                return plots
            except Exception as exc:  # noqa: BLE001 — as for the figures
                print(f"fit plot of {c.id} failed: {type(exc).__name__}: {exc}", file=sys.stderr)
                continue
            if path is not None:
                plots[c.id] = Path(path)
    return plots


def _cell(v: object) -> str:
    """A table cell: floats to 6 significant figures (rounding for display only; the tables keep all)."""
    if isinstance(v, float) and math.isfinite(v):
        return f"{v:.6g}"
    return str(v)


def _md_table(df: pd.DataFrame) -> str:
    if df.empty:
        return "_(nothing stored yet)_\n"
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(_cell(r[c]).replace("|", "\\|").replace("\n", " ") for c in cols)
                     + " |")
    return "\n".join(lines) + "\n"


def _tft_checks(obs: pd.DataFrame) -> list[str]:
    """The tension field's cross-check of the two routes (after its resolution section)."""
    return ["### Tension field: do the two routes agree?\n",
            "x*_TFT, the energy gain and Δ̃_TFT(0) per solver (finest converged level ± GCI error of the "
            f"three finest; converged iff that error ≤ {CONVERGED_REL:g} of the value, "
            "the paper's App. A criterion), and the agreement rule of the verdicts.\n",
            _md_table(tft_cross_check(obs))]


def _wrinkled_checks(obs: pd.DataFrame, tier: str) -> list[str]:
    """The wrinkled state's cross-check and branch study (after its resolution section)."""
    return ["### Wrinkled state: do the two solvers agree?\n",
            "λ, A, the energy gain U_plane − U and the peak compression of the shared wrinkled scenes, "
            "per solver (finest level ± GCI error of its ladder; a finest level short of the solver's "
            "rows per wavelength makes the comparison indicative), and the agreement rule.  "
            "NOTE: `dmesh` is compared here at the claim's T̃, as it is: its Green–Lagrange departure from "
            "FvK is not small in the wrinkled state (at T̃ = 0.01 fem's energy gain, A and U − U_TFT are "
            "28–34 %, 11–14 % and 33–37 % above dmesh's), while its small-strain twin agrees with fem "
            "within 1–4 % (`benchmarks/bench_wrinkled_cross.py --small-strain`, "
            "`benchmarks/RESULTS_wrinkled_cross.md`); the claims' agreement column uses that twin wherever "
            "dmesh has a value (README, \"Agreement\").\n",
            _md_table(wrinkled_cross_check(obs)),
            "### Wrinkled state: which minima the starts reach (branch study)\n",
            "`python -m repro branches` (part of `all`): the default wrinkled scene at each ε of the tier's "
            f"ε sweep, on level {BRANCH_LEVEL:+d} of the ladder (plus the solver's shift), from the default "
            "path (what the claims use), the threshold mode, sinusoids with k − 1, k, k + 1 periods across "
            "the width (k from the default λ) and a seeded random field.  Summary: distinct minima (wrinkle "
            "count and λ), whether the default path reached the lowest energy, and the spread of λ among "
            "the minima whose energy lies within the energy's discretization error of the lowest "
            "(u_disc(U) = |U(level) − U(level + 1)| of the default path).  NOTE: the claims use the default "
            "path; where it is not the lowest, or the spread is not 0, a λ claim on that mesh has an "
            "uncertainty its error bar does not show.\n",
            _md_table(branch_summary(obs, tier, SOLVER_NAMES)),
            "\nEvery start (lowest energy first per solver and ε):\n",
            _md_table(branch_rows(obs, tier, SOLVER_NAMES))]


def _bench_summary(path: Path, out: Path) -> str:
    """A ``benchmarks/RESULTS_*.md`` file as its title, a link (relative to the report in ``out``) and its
    first summary paragraph: that of its "## Summary" section, else the first paragraph after the title.
    The file itself holds the commands and the raw output."""
    text = path.read_text()
    lines = text.splitlines()
    title = next((ln[2:].strip() for ln in lines if ln.startswith("# ")), path.stem)
    body = text.split("\n## Summary", 1)[1].split("\n", 1)[-1] if "\n## Summary" in text else text
    paras = [p.strip() for p in body.split("\n\n") if p.strip() and not p.lstrip().startswith("#")]
    first = paras[0] if paras else ""
    link = os.path.relpath(path, out)
    return f"### {title}\n\n[`benchmarks/{path.name}`]({link})\n\n{first}\n"


def build_report(store: Store, out: Path | str, tier: str) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` (with figures) into ``out``; return their paths."""
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    clean_temporaries([out, out / "figures"], time.time())  # what a killed report left (ours only)
    claims = store.claims()
    obs = store.observations()
    prov = provenance()
    loaded = figure_sets()  # once, for the figures and the fit plots
    figs, failed_figs = _figures(store, out / "figures", loaded)
    fits = _fit_plots(store, out / "figures", loaded)
    table = _claims_table(claims) if not claims.empty else pd.DataFrame()
    counts = claims.verdict.value_counts().to_dict() if not claims.empty else {}
    warnings = store.check_provenance(code_versions(SOLVER_NAMES))
    # the committed standard tier beside this tier's verdicts (repro.report_archive)
    archive_md = (archive_section(store.root.parent / "standard", claims, code_versions(SOLVER_NAMES))
                  if tier != "standard" else "")
    md = [f"# ribbon-repro — reproduction report (tier `{tier}`)\n",
          "Xin & Davidovitch, *Stretching Hookean ribbons, Part II* — its claims, Part I's baselines and the "
          "Cerda–Mahadevan model, each checked against two independent solvers (`fem`: scikit-fem; `dmesh`: "
          "discrete triangulated-mesh energy minimizer).\n",
          "## Provenance\n", _md_table(pd.DataFrame([prov])), _provenance_warnings(store, warnings),
          f"Resolution ladder: levels {LADDER} of tier `{tier}` (each level ×4 triangles); "
          "uncertainty u = √(u_fit² + u_disc²).\n",
          "## Verdicts\n", " · ".join(f"{_MARK.get(k, k)}: {v}" for k, v in sorted(counts.items())) + "\n",
          _md_table(table), archive_md, "\n## Evidence per claim\n"]
    for c in CLAIMS:
        md.append(f"### `{c.id}` — {c.source}\n\n{c.statement}  \n"
                  f"Tolerance: {c.tolerance:g} — {c.tolerance_why}."
                  + (f"  \n**Refuted by our numerics ({', '.join(c.refuted_by)}):** {c.refuted}"
                     if c.refuted else "")
                  + "\n")
        for _, r in claims[claims.claim == c.id].iterrows() if not claims.empty else []:
            md.append(f"- **{r.solver}**: {_MARK.get(r.verdict, r.verdict)} — {r.reason}"
                      + (f"; value {_fmt(r.value, r.uncertainty)} "
                         f"(fit {_fmt(r.u_fit)}, discretization {_fmt(r.u_disc)})"
                         if isinstance(r.value, float) and math.isfinite(r.value) else "")
                      + (f"; {r.evidence}" if isinstance(r.evidence, str) and r.evidence else "")
                      + (f"; {r.agreement_text}" if r.agreement in ("agree", "disagree") else ""))
        md.append("")
    i_studies = len(md)
    md += ["## Resolution study (default scene, L̃ = 8, ν = 0.4, T̃ = 0.01)\n",
           "Values on the claim ladder, the observed order of convergence p = log₂(|f₂−f₁|/|f₃−f₂|) and the "
           "grid-convergence-index error of the finest level.\n"]
    checks = {TENSION_FIELD.name: _tft_checks(obs), WRINKLED.name: _wrinkled_checks(obs, tier)}
    for st in STATES.values():  # each state's resolution section, then its cross-checks
        md += [f"### {st.title}\n",
               _md_table(resolution_study(obs, st.name, st.study, scene=st.default_scene(tier))),
               *checks.get(st.name, [])]
    md += ["\n## Geometric nonlinearity: departure from linear elasticity against T̃\n",
           "Each cell: value (relative departure from the smallest T̃).  `fem` solves linear plane-stress "
           "elasticity (exactly linear in T̃); `dmesh` integrates the Green–Lagrange strain, as Surface "
           "Evolver's `linear_elastic` does, so it departs at O(T̃).\n", _md_table(gl_departure(obs))]
    i_figs = len(md)
    md.append("\n## Figures\n")
    for f in figs:
        md.append(f"![{f.caption}](figures/{f.path.name})\n\n*{f.caption}*\n")
    md += [f"- **{line}**\n" for line in failed_figs]  # a figure not drawn says so, and why
    i_tail = len(md)
    wp = store.table("work_precision")
    if not wp.empty:
        md.append("## Error against run time (`python -m repro bench`)\n")
        md.append("Reference: Richardson extrapolation of the three finest levels; "
                  "see the work–precision figures.\n")
        tt = time_to(wp, 1e-2).merge(time_to(wp, 1e-3), on=["solver", "state", "observable"])
        md.append(_md_table(tt))
    ext = store.table("extremes")
    if not ext.empty:
        md.append("## Stiff and extreme scenes (`python -m repro extremes`)\n")
        md.append(_md_table(ext[["extreme", "solver", "level", "outcome", "wall_time", "expectation",
                                 "detail"]]
                            .assign(wall_time=lambda d: d.wall_time.map(lambda t: f"{t:.1f} s"))))
    bench = [(b.name, _bench_summary(b, out)) for b in sorted((_ROOT / "benchmarks").glob("RESULTS_*.md"))]
    i_bench = len(md)
    if bench:
        md.append("## Benchmarks (cost and accuracy; `benchmarks/`, "
                  "rerun with the command in each file)\n")
        md += [text for _, text in bench]
    i_rule = len(md)
    md += ["## Verdict rule\n", V.RULES + "\n"]
    text = "\n".join(md)
    md_path, html_path = out / "report.md", out / "report.html"
    atomic_write_bytes(md_path, text.encode())
    page = render(tier=tier, title=f"ribbon-repro — reproduction report (tier {tier})", intro_md=md[1],
                  prov=prov, warnings=warnings,
                  claims=claims, figs=figs, failed_figs=failed_figs, fits=fits,
                  studies_md="\n".join(md[i_studies:i_figs]), archive_md=archive_md,
                  tail_md="\n".join(md[i_tail:i_bench] + md[i_rule:]),
                  benchmarks=bench)
    atomic_write_bytes(html_path, page.encode())
    return md_path, html_path
