"""The HTML report: one self-contained page (styles, script and figures inline; nothing is fetched).

What a reader gets, top to bottom: the verdict counts per solver and what each verdict means; the claims
table, one row per claim × solver, colour-coded by verdict and filterable by state, solver, verdict and
free text (the filter also reads the page's address: ``report.html#state=wrinkled&verdict=fail``); the
evidence of each claim (its rows of ``claims.csv``, the ladder, the fit plot, links to the figures that
show it); the figures; and the rest of the Markdown report (resolution study, cross-checks, benchmarks,
verdict rule) rendered as HTML.  ``repro.report`` assembles the content; this module only renders.
"""

from __future__ import annotations

import base64
import html
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from repro import verdict as V
from repro.markdown import md_to_html
from repro.claims import CLAIMS, Claim
from repro.scenes import SCENE_SETS
from solvers import SOLVER_NAMES
from solvers.api import STATES

__all__ = ["Figure", "render", "md_to_html", "NOT_RUN"]

NOT_RUN = "not run"
_LABEL = {
    V.PASS: "PASS",
    V.FAIL: "FAIL",
    V.INCONCLUSIVE: "INCONCLUSIVE",
    V.SKIPPED: "skipped",
    NOT_RUN: "not run",
}
_ORDER = (V.PASS, V.FAIL, V.INCONCLUSIVE, V.SKIPPED, NOT_RUN)
_MEANING = {
    V.PASS: "ours ± 2u lies inside the paper's value ± the claim's tolerance",
    V.FAIL: "ours ± 2u lies wholly outside it: the claim does not hold in this solver",
    V.INCONCLUSIVE: "the numbers cannot decide (too large an uncertainty, a solve that did not converge or "
    "is under-resolved, a refused fit, or solvers that disagree)",
    V.SKIPPED: "the solver does not implement a state the claim needs — never a pass",
    NOT_RUN: "no row in claims.csv for this claim and solver",
}


@dataclass(frozen=True)
class Figure:
    """One drawn figure: its module name (the anchor ``fig-<name>``), caption, file and claim ids."""

    name: str
    caption: str
    path: Path
    claims: tuple[str, ...] = field(default_factory=tuple)


_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;max-width:1400px;margin:0 auto;
 padding:0 18px 60px;
 color:#1f2328;line-height:1.45;font-size:15px}
h1{font-size:26px;margin:18px 0 4px}
h2{font-size:21px;margin-top:34px;border-bottom:2px solid #d0d7de;padding-bottom:3px}
h3{font-size:17px;margin:22px 0 6px}h4{font-size:15px}
nav.toc{position:sticky;top:0;background:#f6f8fa;
 border-bottom:1px solid #d0d7de;padding:6px 10px;z-index:5;font-size:14px}
nav.toc a{margin-right:14px}
a{color:#0969da;text-decoration:none}a:hover{text-decoration:underline}
code{background:#f2f4f6;padding:0 3px;border-radius:3px;font-size:90%}
pre{background:#f6f8fa;padding:8px;overflow-x:auto;font-size:13px}
.lead{color:#444;max-width:1000px}
.scroll{overflow-x:auto;max-width:100%}
table{border-collapse:collapse;margin:6px 0 14px;font-size:13px}
th,td{border:1px solid #d0d7de;padding:3px 6px;vertical-align:top;text-align:left}
th{background:#f6f8fa}
#claims th{position:sticky;top:34px;z-index:2}
#claims td.num{white-space:nowrap;font-variant-numeric:tabular-nums}
#claims{width:100%}#claims td:first-child code{overflow-wrap:anywhere}
tr.v-pass td.verdict{background:#dafbe1}tr.v-fail td.verdict{background:#ffd8d3}
tr.v-inconclusive td.verdict{background:#fff1b8}
tr.v-skipped td.verdict,tr.v-not-run td.verdict{background:#eaeef2;color:#57606a}
.badge{display:inline-block;padding:1px 7px;
 border-radius:10px;font-weight:600;font-size:12px;white-space:nowrap}
.b-pass{background:#1a7f37;color:#fff}.b-fail{background:#cf222e;color:#fff}.b-inconclusive{background:#bf8700;color:#fff}
.b-skipped,.b-not-run{background:#8c959f;color:#fff}
.b-agree{background:#dafbe1;color:#1a7f37}.b-disagree{background:#ffd8d3;color:#a40e26}
.b-na{background:#eaeef2;color:#57606a}.b-refuted{background:#8250df;color:#fff}
.small{font-size:12px;color:#57606a}
.filters{display:flex;gap:14px;flex-wrap:wrap;align-items:center;background:#f6f8fa;border:1px solid #d0d7de;
 padding:8px 10px;border-radius:6px;margin:8px 0}
.filters label{font-size:13px}.filters select,.filters input{font-size:14px;padding:2px 4px}
.legend{display:grid;grid-template-columns:max-content 1fr;gap:3px 10px;font-size:13px;margin:8px 0 4px}
.summary td{text-align:center}
.warn{background:#fff8c5;border:1px solid #d4a72c;padding:8px 12px;border-radius:6px}
.ok{background:#dafbe1;border:1px solid #4ac26b;padding:6px 12px;border-radius:6px}
.claim{border:1px solid #d0d7de;
 border-left:6px solid #8c959f;border-radius:6px;padding:6px 14px 10px;margin:14px 0}
.claim.v-pass{border-left-color:#1a7f37}.claim.v-fail{border-left-color:#cf222e}.claim.v-inconclusive{border-left-color:#bf8700}
.claim .body{display:flex;gap:18px;flex-wrap:wrap}.claim .text{flex:1 1 520px;min-width:320px}
.claim .plot img{width:520px;max-width:100%;border:1px solid #eaeef2}
.claim ul{padding-left:18px;margin:4px 0}
figure{margin:16px 0;border:1px solid #d0d7de;border-radius:6px;padding:8px}
figure img{max-width:100%;height:auto}figcaption{font-size:14px;color:#333;margin-top:4px}
details summary{cursor:pointer}
"""

_JS = """
(function () {
  var table = document.getElementById('claims');
  if (!table) return;
  var rows = Array.prototype.slice.call(table.tBodies[0].rows);
  var keys = ['state', 'solver', 'verdict'];
  var sel = {};
  keys.forEach(function (k) { sel[k] = document.getElementById('f-' + k); });
  var text = document.getElementById('f-text');
  var shown = document.getElementById('shown');
  function apply(user) {
    var q = text.value.trim().toLowerCase(), n = 0;
    rows.forEach(function (r) {
      var ok = keys.every(function (k) { return !sel[k].value || r.dataset[k] === sel[k].value; })
               && (!q || r.textContent.toLowerCase().indexOf(q) >= 0);
      r.style.display = ok ? '' : 'none';
      if (ok) n++;
    });
    shown.textContent = 'showing ' + n + ' of ' + rows.length + ' rows';
    document.body.setAttribute('data-shown-rows', String(n));
    if (user) {
      var p = [];
      keys.forEach(function (k) { if (sel[k].value) p.push(k + '=' + encodeURIComponent(sel[k].value)); });
      if (q) p.push('q=' + encodeURIComponent(q));
      try { history.replaceState(null, '', p.length ? '#' + p.join('&') : location.pathname); } catch (e) {}
    }
  }
  var params = new URLSearchParams(location.hash.replace(/^#/, ''));
  keys.forEach(function (k) { if (params.get(k)) sel[k].value = params.get(k); });
  if (params.get('q')) text.value = params.get('q');
  keys.forEach(function (k) { sel[k].addEventListener('change', function () { apply(true); }); });
  text.addEventListener('input', function () { apply(true); });
  document.getElementById('f-reset').addEventListener('click', function () {
    keys.forEach(function (k) { sel[k].value = ''; }); text.value = ''; apply(true);
  });
  apply(false);
  document.body.setAttribute('data-filter-ready', '1');
  window.addEventListener('load', function () {
    var imgs = Array.prototype.slice.call(document.images);
    var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
    document.body.setAttribute('data-images-ok', ok + '/' + imgs.length);
  });
})();
"""


def _e(v: object) -> str:
    return html.escape(str(v), quote=True)


def _num(v: object) -> float:
    try:
        f = float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan
    return f


def _fmt(v: object, u: object = None) -> str:
    """``v ± u`` with u to 2 significant figures and v to the digit u allows (at least 3 figures)."""
    x, du = _num(v), _num(u)
    if not math.isfinite(x):
        return "—"
    if not math.isfinite(du) or du <= 0:
        return f"{x:.4g}" + (" ± 0" if du == 0 else "")
    # the digits u resolves, at least 3 and at most 6 (a u of 1e-16 is round-off: no 17-digit values)
    digits = int(math.floor(math.log10(abs(x)) if x else 0) - math.floor(math.log10(du))) + 2
    return f"{x:.{min(max(digits, 3), 6)}g} ± {du:.2g}"


def _slug(v: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", str(v).lower()).strip("-")


def _badge(verdict: str) -> str:
    return f"<span class='badge b-{_slug(verdict)}'>{_e(_LABEL.get(verdict, verdict))}</span>"


def _agree_badge(a: object, text: object) -> str:
    a = a if isinstance(a, str) and a else "n/a"
    cls = {"agree": "agree", "disagree": "disagree"}.get(a, "na")
    return f"<span class='badge b-{cls}' title='{_e(text if isinstance(text, str) else '')}'>{_e(a)}</span>"


def img_src(path: Path) -> str:
    """A figure inlined as a data: URI, so the page stands alone."""
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def _state(c: Claim) -> str:
    return SCENE_SETS[c.scenes].state


def _row_of(claims: pd.DataFrame, cid: str, solver: str) -> pd.Series | None:
    if claims.empty:
        return None
    r = claims[(claims.claim == cid) & (claims.solver == solver)]
    return None if r.empty else r.iloc[-1]


def _verdict(r: pd.Series | None) -> str:
    return NOT_RUN if r is None else str(r.verdict)


def _paper(c: Claim) -> str:
    what = {
        "power_law": "exponent",
        "spread": "spread ≤",
        "greater": ">",
        "less": "<",
        "value": "=",
        "mesh_variation": "mesh variation ≤",
    }[c.fit]
    if c.fit in ("spread", "mesh_variation"):
        return f"{what} {c.tolerance:g}"
    return f"{what} {c.paper_value:.4g}" + (f" ± {c.tolerance:g}" if c.fit not in ("greater", "less") else "")


def _summary(claims: pd.DataFrame) -> str:
    head = "".join(f"<th>{_badge(v)}</th>" for v in _ORDER)
    body = []
    for s in SOLVER_NAMES:
        counts = {v: 0 for v in _ORDER}
        for c in CLAIMS:
            counts[_verdict(_row_of(claims, c.id, s))] += 1
        body.append(f"<tr><th>{_e(s)}</th>" + "".join(f"<td>{counts[v]}</td>" for v in _ORDER) + "</tr>")
    legend = "".join(f"<div>{_badge(v)}</div><div>{_e(_MEANING[v])}</div>" for v in _ORDER)
    return (
        f"<table class='summary'><tr><th>solver</th>{head}</tr>{''.join(body)}</table>"
        f"<div class='legend'>{legend}<div><span class='badge b-refuted'>refuted</span></div>"
        "<div>a finding of ours contradicts the claim (the registry records it): "
        "FAIL is the expected verdict there</div>"
        "<div><span class='badge b-agree'>agree</span></div><div>the solvers' numbers agree within "
        "2·√(u₁² + u₂²) (the verdict rule, below)</div></div>"
        "<p class='small'>u = √(u_fit² + u_disc²): the fit's regression error "
        "and the discretization error of the finest mesh of the resolution ladder. "
        "Hover a value for its two parts.</p>"
    )


def _claims_table(claims: pd.DataFrame, figs: list[Figure], fits: dict[str, Path]) -> str:
    states = [s for s in STATES if any(_state(c) == s for c in CLAIMS)]
    verdicts = [v for v in _ORDER]
    opts = {"state": states, "solver": list(SOLVER_NAMES), "verdict": verdicts}
    filt = "".join(
        f"<label>{k} <select id='f-{k}'><option value=''>all</option>"
        + "".join(f"<option value='{_e(_slug(v))}'>{_e(_LABEL.get(v, v))}</option>" for v in vals)
        + "</select></label>"
        for k, vals in opts.items()
    )
    filt = (
        f"<div class='filters'>{filt}<label>text "
        "<input id='f-text' type='search' placeholder='claim, source, reason…'></label>"
        "<button id='f-reset' type='button'>show all</button>"
        "<span id='shown' class='small'></span></div>"
    )
    head = (
        "<thead><tr><th>claim</th><th>state</th><th>source</th><th>solver</th><th>paper</th><th>ours ± u</th>"
        "<th>verdict</th><th>solvers agree?</th><th>wall time</th><th>see</th></tr></thead>"
    )
    body = []
    for c in CLAIMS:
        figs_c = [f for f in figs if c.id in f.claims]
        for s in c.solvers:
            r = _row_of(claims, c.id, s)
            v = _verdict(r)
            ours, tip, wall, agree, note = "—", "", "", "", ""
            if r is not None:
                ours = _fmt(r.value, r.uncertainty)
                tip = f"u_fit = {_fmt(r.u_fit)}, u_disc = {_fmt(r.u_disc)}"
                wall = (
                    f"{_num(r.wall_time):.1f} s"
                    if math.isfinite(_num(r.wall_time)) and v != V.SKIPPED
                    else ""
                )
                agree = _agree_badge(r.get("agreement"), r.get("agreement_text"))
                own = str(r.get("solver_verdict") or "")
                if own and own != v:
                    note = f"<div class='small'>own verdict {_e(_LABEL.get(own, own))}</div>"
                if v in (V.SKIPPED, V.INCONCLUSIVE) and isinstance(r.reason, str):
                    short = r.reason if len(r.reason) <= 90 else r.reason[:88] + "…"
                    note += f"<div class='small' title='{_e(r.reason)}'>{_e(short)}</div>"
            if c.refuted and s in c.refuted_by:
                note += f"<div><span class='badge b-refuted' title='{_e(c.refuted)}'>refuted</span></div>"
            links = [f"<a href='#claim-{_e(c.id)}'>evidence</a>"]
            if c.id in fits:
                links.append(f"<a href='#fit-{_e(c.id)}'>fit</a>")
            links += [f"<a href='#fig-{_e(f.name)}'>figure</a>" for f in figs_c[:2]]
            body.append(
                f"<tr class='v-{_slug(v)}' data-state='{_e(_state(c))}' data-solver='{_e(s)}' "
                f"data-verdict='{_e(_slug(v))}'><td><a href='#claim-{_e(c.id)}' title='{_e(c.statement)}'>"
                f"<code>{_e(c.id)}</code></a></td>"
                f"<td>{_e(_state(c))}</td><td class='small'>{_e(c.source)}</td><td>{_e(s)}</td>"
                f"<td class='num'>{_e(_paper(c))}</td><td class='num' title='{_e(tip)}'>{_e(ours)}</td>"
                f"<td class='verdict'>{_badge(v)}{note}</td><td>{agree}</td><td class='num'>{wall}</td>"
                f"<td>{' · '.join(links)}</td></tr>"
            )
    # NOTE: no overflow wrapper here: a sticky header sticks to its scrolling ancestor, and the page is that
    return f"{filt}<table id='claims'>{head}<tbody>{''.join(body)}</tbody></table>"


def _evidence(claims: pd.DataFrame, figs: list[Figure], fits: dict[str, Path]) -> str:
    out = []
    for c in CLAIMS:
        rows = [(s, _row_of(claims, c.id, s)) for s in c.solvers]
        vs = {_verdict(r) for _, r in rows}
        worst = next((v for v in (V.FAIL, V.INCONCLUSIVE, V.PASS) if v in vs), V.SKIPPED)
        items = []
        for s, r in rows:
            if r is None:
                items.append(f"<li><b>{_e(s)}</b>: {_badge(NOT_RUN)}</li>")
                continue
            parts = [f"<b>{_e(s)}</b>: {_badge(_verdict(r))} — {_e(r.reason)}"]
            if math.isfinite(_num(r.value)):
                parts.append(
                    f"value <b>{_e(_fmt(r.value, r.uncertainty))}</b> (fit {_e(_fmt(r.u_fit))}, "
                    f"discretization {_e(_fmt(r.u_disc))})"
                )
            if isinstance(r.get("evidence"), str) and r.evidence:
                parts.append(f"<span class='small'>{_e(r.evidence)}</span>")
            if r.get("agreement") in ("agree", "disagree"):
                parts.append(f"{_agree_badge(r.agreement, '')} {_e(r.get('agreement_text', ''))}")
            items.append("<li>" + "<br>".join(parts) + "</li>")
        refuted = (
            f"<p><span class='badge b-refuted'>refuted</span> "
            f"by our numerics ({_e(', '.join(c.refuted_by))}): {_e(c.refuted)}</p>"
            if c.refuted
            else ""
        )
        note = f"<p class='small'>Note: {_e(c.note)}</p>" if c.note else ""
        see = [f"<a href='#fig-{_e(f.name)}'>{_e(f.name)}</a>" for f in figs if c.id in f.claims]
        plot = (
            f"<div class='plot' id='fit-{_e(c.id)}'>"
            f"<img alt='fit of {_e(c.id)}' src='{img_src(fits[c.id])}'></div>"
            if c.id in fits
            else ""
        )
        out.append(
            f"<section class='claim v-{_slug(worst)}' id='claim-{_e(c.id)}'><h3><code>{_e(c.id)}</code> — "
            f"{_e(c.source)} <span class='small'>({_e(_state(c))}; fit {_e(c.fit)}; paper {_e(_paper(c))})"
            f"</span></h3><div class='body'><div class='text'><p>{_e(c.statement)}</p>"
            f"<p class='small'>Tolerance {c.tolerance:g}: {_e(c.tolerance_why)}.</p>{refuted}{note}"
            f"<ul>{''.join(items)}</ul>"
            + (f"<p>Figures: {' · '.join(see)}</p>" if see else "")
            + f"<p class='small'><a href='#claims-table'>↑ claims table</a></p></div>{plot}</div></section>"
        )
    return "".join(out)


def _figures(figs: list[Figure], failed: list[str]) -> str:
    if not figs and not failed:
        return (
            "<p>No figure could be drawn: nothing they need is stored (or matplotlib is not installed).</p>"
        )
    out = []
    for f in figs:
        links = " ".join(f"<a href='#claim-{_e(cid)}'><code>{_e(cid)}</code></a>" for cid in f.claims)
        out.append(
            f"<figure id='fig-{_e(f.name)}'><img alt='{_e(f.name)}' src='{img_src(f.path)}'>"
            f"<figcaption><b>{_e(f.name)}</b>: {_e(f.caption)}"
            + (f"<br><span class='small'>Illustrates: {links}</span>" if links else "")
            + "</figcaption></figure>"
        )
    if failed:
        out.append("<div class='warn'>" + "<br>".join(_e(x) for x in failed) + "</div>")
    return "".join(out)


def render(
    *,
    tier: str,
    title: str,
    intro_md: str,
    prov: dict[str, str],
    warnings: list[str],
    claims: pd.DataFrame,
    figs: list[Figure],
    failed_figs: list[str],
    fits: dict[str, Path],
    studies_md: str,
    tail_md: str,
    benchmarks: list[tuple[str, str]] = (),
    archive_md: str = "",
) -> str:
    """The whole page (``benchmarks``: (name, Markdown) of each ``benchmarks/RESULTS_*.md``, folded)."""
    bench = "".join(
        f"<details><summary><code>{_e(name)}</code></summary>{md_to_html(text, shift=2, top=4)}</details>"
        for name, text in benchmarks
    )
    if bench:
        bench = (
            "<h3>Benchmarks</h3><p>Cost and accuracy of each solver and state "
            "(<code>benchmarks/</code>; each section names the command that reproduces it). "
            "Click one to open it.</p>" + bench
        )
    prov_rows = "".join(f"<tr><th>{_e(k)}</th><td>{_e(v)}</td></tr>" for k, v in prov.items())
    short = ", ".join(f"{k} {prov[k]}" for k in ("code version", "git commit", "generated") if k in prov)
    if warnings:
        first, rest = warnings[:3], warnings[3:]
        warn = (
            f"<div class='warn'><b>{len(warnings)} provenance warning{'s' * (len(warnings) > 1)}</b> — these "
            "rows are shown, but were not computed by the current code:<ul>"
            + "".join(f"<li>{_e(w)}</li>" for w in first)
            + "</ul>"
            + (
                f"<details><summary>{len(rest)} more</summary><ul>"
                + "".join(f"<li>{_e(w)}</li>" for w in rest)
                + "</ul></details>"
                if rest
                else ""
            )
            + "</div>"
        )
    else:
        warn = "<div class='ok'>Every stored row is of this tier and of the current code version.</div>"
    toc = (
        "<nav class='toc'><a href='#summary'>Summary</a><a href='#claims-table'>Claims</a>"
        "<a href='#evidence'>Evidence per claim</a><a href='#figures'>Figures</a>"
        "<a href='#studies'>Resolution study &amp; cross-checks</a>"
        "<a href='#more'>Cost, extremes, benchmarks, verdict rule</a></nav>"
    )
    return "\n".join([
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>ribbon-repro report — tier {_e(tier)}</title><style>{_CSS}</style></head><body>",
        toc,
        f"<h1>{_e(title)}</h1>",
        f"<div class='lead'>{md_to_html(intro_md)}</div>",
        f"<details><summary>Provenance: {_e(short)} (click for dependencies and machine)</summary>"
        f"<table>{prov_rows}</table></details>",
        warn,
        "<h2 id='summary'>Summary</h2>",
        _summary(claims),
        "<h2 id='claims-table'>Claims</h2>",
        "<p class='small'>One row per claim × solver. Filter by state, solver and verdict, "
        "or type to search; the address bar keeps the filter "
        "(e.g. <code>#state=wrinkled&amp;verdict=fail</code>). "
        "“evidence” opens the claim's ladder and reasons, “fit” its fit plot, "
        "“figure” the paper figure it belongs to.</p>",
        _claims_table(claims, figs, fits),
        md_to_html(archive_md) if archive_md else "",  # the archived standard tier (repro.report_archive)
        "<h2 id='evidence'>Evidence per claim</h2>",
        _evidence(claims, figs, fits),
        "<h2 id='figures'>Figures</h2>",
        _figures(figs, failed_figs),
        "<h2 id='studies'>Resolution study and cross-checks</h2>",
        md_to_html(studies_md, shift=1, top=3),
        "<h2 id='more'>Cost, extremes, benchmarks and the verdict rule</h2>",
        md_to_html(tail_md, shift=1, top=3),
        bench,
        f"<script>{_JS}</script></body></html>",
    ])
