"""Benchmark (not a timed test): dmesh buckling threshold ε_c under refinement, L̃ = 8, ν = 0.4.

For each refinement level of the ``ci`` tier it solves the planar prestress and the certified top of the
pencil −G₁v = μA₁v (:mod:`solvers.dmesh.buckling`), times each stage, and records ε_c and the shape of
the top mode.  Richardson extrapolation over the three finest levels gives the observed order p and the
extrapolated ε_c; each level's error is measured against it, so "time to get ε_c to 0.5%" is read off
the table.  A second sweep solves the prestress at T̃ = 1e-6 (the linear limit) and reports its
difference to T̃ = 0.01.

Run (heavy: minutes on 2 cores):

    flock /tmp/ribbon-heavy.lock python benchmarks/bench_buckling_dmesh.py --levels 0 1 2 3 \
        --out benchmarks/RESULTS_buckling_dmesh.json

The JSON holds the raw rows; the Markdown summary is printed and rendered from it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time

import numpy as np

from solvers.api import Resolution, Scene
from solvers.dmesh.buckling import (
    planar_prestress_state,
    buckling_operators,
    buckling_spectrum,
    mode_observables,
    top_eigenpairs,
)
from solvers.dmesh.mesh import TriangleLocator


def richardson(h: list[float], v: list[float]) -> dict[str, float]:
    """Observed order p and extrapolated value from three values at h, h/2, h/4 (ratio-2 refinement).

    p = log₂((v₁ − v₀)/(v₂ − v₁)),  v∞ = v₂ + (v₂ − v₁)/(2^p − 1).  NaN if the differences change sign.
    """
    d1, d2 = v[1] - v[0], v[2] - v[1]
    if d1 == 0 or d2 == 0 or np.sign(d1) != np.sign(d2):
        return {"order": float("nan"), "extrapolated": float("nan"), "error_estimate": abs(d2)}
    r = h[0] / h[1]
    p = math.log(d1 / d2) / math.log(r)
    vinf = v[2] + d2 / (r**p - 1.0)
    return {"order": p, "extrapolated": vinf, "error_estimate": abs(vinf - v[2])}


def run_level(scene: Scene, level: int, prestress_T: float | None, guess: float | None) -> dict:
    res = Resolution("ci", level)
    n = res.n_triangles(scene.L)
    t0 = time.perf_counter()
    ops, eig, info = buckling_spectrum(scene, n, prestress_T=prestress_T, shift_guess=guess)
    wall = time.perf_counter() - t0
    row = {
        "level": level, "n_triangles": int(ops.triangles.shape[0]), "n_free": int(ops.free.size),
        "h": res.h(scene.L), "prestress_T": info["prestress_T"], "wall_s": wall,
        "t_planar": info["t_planar"], "t_operators": info["t_operators"], "t_eigen": info["t_eigen"],
        "certified": bool(eig.certified), "message": eig.message,
        "values": eig.values.tolist(),
        "count_above_cut": eig.certificate.get("count_above_cut"),
        "max_residual": float(np.max(eig.certificate["residuals"][: eig.values.size])),
    }
    if eig.values.size:
        z = np.zeros(ops.points.shape[0])
        z[ops.free] = eig.vectors[:, 0]
        row["mode0"] = mode_observables(ops.points, ops.triangles, z, scene.L)
    return row


def prestress_split(scene: Scene, levels: list[int], fine: int, guess: float) -> list[dict]:
    """Separate the two discretization errors in ε_c: on each buckling mesh, solve (K2) once with its own
    planar prestress and once with the planar displacement of the ``fine`` level interpolated onto it.

    own(ℓ) − fine(ℓ) is then the planar-prestress error P(ℓ) − P(fine), and fine(ℓ) − own(fine) the
    buckling-operator error B(ℓ) − B(fine).
    """
    pf, tf, uf, _ = planar_prestress_state(scene, Resolution("ci", fine).n_triangles(scene.L))
    loc = TriangleLocator.build(pf, tf)
    rows = []
    clamps = (-0.5 * scene.L, 0.5 * scene.L)
    for lev in levels:
        p, t, u, _ = planar_prestress_state(scene, Resolution("ci", lev).n_triangles(scene.L))
        ui = loc.interpolate(uf, p[:, 0], p[:, 1]).T.copy()
        ui[:, 2] = 0.0
        row = {"level": lev, "fine_level": fine}
        for label, uu in (("own", u), ("fine_prestress", ui)):
            ops = buckling_operators(p, t, uu, scene.nu, scene.T, clamps)
            r = top_eigenpairs(ops.G, ops.A, 2, shift_guess=guess)
            row[label] = float(r.values[0])
            row[label + "_certified"] = bool(r.certified)
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--linear-levels", type=int, nargs="*", default=None,
                    help="levels for the T̃ = 1e-6 prestress sweep (default: same as --levels)")
    ap.add_argument("--out", default=None)
    ap.add_argument("--split-levels", type=int, nargs="*", default=[],
                    help="buckling levels for the prestress/buckling error split (prestress of --split-fine)")
    ap.add_argument("--split-fine", type=int, default=3)
    ap.add_argument("--md", default=None, help="also write the Markdown summary to this file")
    ap.add_argument("--split-only", default=None,
                    help="add the split to an existing JSON (its rows are kept) instead of re-running "
                         "sweeps; with no --split-levels, only re-render it")
    a = ap.parse_args()
    scene = Scene(state="buckling", L=8.0, nu=0.4, T=0.01, n_modes=6)
    if a.split_only:
        with open(a.split_only) as f:
            out = json.load(f)
        if a.split_levels:  # without levels: only re-render the existing JSON
            g = [r for r in out["rows"] if r["sweep"] == "T=0.01"][-1]["values"][0]
            out["split"] = prestress_split(scene, a.split_levels, a.split_fine, g)
        with open(a.out or a.split_only, "w") as f:
            json.dump(out, f, indent=1)
        _emit(out, a.md)
        return
    rows = []
    t_start, load_start = time.time(), os.getloadavg()[0]
    for label, Tp, levels in (("T=0.01", None, a.levels),
                              ("T=1e-6", 1e-6, a.levels if a.linear_levels is None else a.linear_levels)):
        guess = None
        for lev in levels:
            r = run_level(scene, lev, Tp, guess)
            r["sweep"] = label
            rows.append(r)
            if r["values"] and r["values"][0] > 0:
                guess = r["values"][0]
            print(json.dumps({k: r[k] for k in ("sweep", "level", "n_free", "wall_s", "certified")}
                             | {"eps_c": r["values"][0] if r["values"] else None}), flush=True)
    out = {"scene": scene.as_dict(), "machine": platform.processor() or platform.machine(), "rows": rows,
           # the run's conditions, for the rendered Summary (a timing is a headline figure only at load < 1.2)
           "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(t_start)),
           "loadavg": {"start": load_start, "end": os.getloadavg()[0]}}
    for label in ("T=0.01", "T=1e-6"):
        rs = [r for r in rows if r["sweep"] == label and r["values"]]
        if len(rs) >= 3:
            h3, v3 = [r["h"] for r in rs[-3:]], [r["values"][0] for r in rs[-3:]]
            out[f"richardson {label}"] = richardson(h3, v3)
    if a.split_levels:
        g = [r for r in rows if r["sweep"] == "T=0.01"][-1]["values"][0]
        out["split"] = prestress_split(scene, a.split_levels, a.split_fine, g)
    if a.out:
        with open(a.out, "w") as f:
            json.dump(out, f, indent=1)
    _emit(out, a.md)


def _emit(out: dict, md: str | None) -> None:
    text = render(out)
    print(text)
    if md:
        with open(md, "w") as f:
            f.write("# dmesh buckling threshold: refinement benchmark\n\n"
                    "Rendered by `benchmarks/bench_buckling_dmesh.py` from its JSON; "
                    "do not edit by hand.\n\n")
            f.write(summary(out) + "\n")
            f.write(f"Scene: {json.dumps(out['scene'])}; tier ci; machine: 2 shared cores.\n")
            f.write(text + "\n")


def split_estimate(out: dict) -> dict[str, float] | None:
    """ε_c corrected for both error parts from the split: own(f) − B_f − P_f with X_f = ΔX·x/(1 − x),
    x = 2^(−p), ΔX = X(f−1) − X(f) and p from (X(f−2) − X(f))/(X(f−1) − X(f)) = 1 + 2^p."""
    split = out.get("split")
    if not split or len(split) < 2:
        return None
    f = split[0]["fine_level"]
    own_f = [r for r in out["rows"] if r["sweep"] == "T=0.01" and r["level"] == f]
    by = {r["level"]: r for r in split}
    if not own_f or (f - 1) not in by or (f - 2) not in by:
        return None
    v_f = own_f[0]["values"][0]
    res: dict[str, float] = {"own_fine": v_f}
    corr = 0.0
    for name, X in (("buckling", lambda r: r["fine_prestress"] - v_f),
                    ("prestress", lambda r: r["own"] - r["fine_prestress"])):
        d2, d1 = X(by[f - 2]), X(by[f - 1])
        if d1 == 0 or d2 / d1 <= 1.0:
            return None
        p = math.log2(d2 / d1 - 1.0)
        x = 2.0 ** (-p)
        res[f"order_{name}"] = p
        res[f"correction_{name}"] = d1 * x / (1.0 - x)
        corr += res[f"correction_{name}"]
    res["estimate"] = v_f - corr
    return res


def _reference(out: dict, label: str) -> float:
    """The ε_c each level's error is measured against: the split-corrected estimate at T̃ = 0.01 when the
    split is there, otherwise the plain Richardson value of the three finest levels (NaN if none)."""
    est = split_estimate(out) if label == "T=0.01" else None
    if est is not None:
        return est["estimate"]
    return out.get(f"richardson {label}", {}).get("extrapolated", float("nan"))


def summary(out: dict) -> str:
    """The ``## Summary`` block that opens the Markdown: the finest level's ε_c and its error, the cheapest
    level within 0.5 %, the run's conditions, and what is open — all read off ``out`` (nothing typed)."""
    if "date" in out:
        la = out.get("loadavg", {})
        cond = (f"Run of {out['date']} on 2 shared cores, load average {la.get('start', float('nan')):.1f} "
                f"at the start and {la.get('end', float('nan')):.1f} at the end\n(a wall time is a headline "
                f"figure only below 1.2).")
    else:
        cond = ("Run on 2 shared cores; its date and load average are not recorded in the JSON (written\n"
                "before those fields existed), so the wall times are indicative.")
    lines = ["## Summary", "", cond]
    open_items = []
    for label in ("T=0.01", "T=1e-6"):
        rs = [r for r in out["rows"] if r["sweep"] == label and r["values"]]
        if not rs:
            continue
        ref, fin = _reference(out, label), rs[-1]
        kind = "split-corrected extrapolation" if label == "T=0.01" and split_estimate(out) else "Richardson"
        head = (f"* **prestress at {label}**, finest level {fin['level']} ({fin['n_triangles']} triangles):\n"
                f"  ε_c = {fin['values'][0]:.5e}, certified {fin['certified']}, {fin['wall_s']:.1f} s")
        if math.isfinite(ref):
            lines.append(f"{head}; {fin['values'][0] / ref - 1.0:+.2%} from the {kind} {ref:.5e}.")
            within = [abs(r["values"][0] / ref - 1.0) <= 5e-3 for r in rs]
            if within[-1]:  # the first level from which every finer one is within 0.5 %
                c = rs[next(i for i in range(len(rs)) if all(within[i:]))]
                lines.append(f"  Within 0.5 % of it at every level from {c['level']} on (level {c['level']}: "
                             f"{c['n_triangles']} triangles, {c['wall_s']:.1f} s).")
        else:
            lines.append(f"{head}; no extrapolation (the sequence is not monotone).")
            open_items.append(f"no reference for the {label} sweep")
        rich = out.get(f"richardson {label}", {})
        if rich and not (math.isfinite(rich["order"]) and rich["order"] > 0) and math.isfinite(ref):
            open_items.append(f"plain Richardson at {label} fails (order {rich['order']:.2f}: not "
                              f"monotone),\n  so the error column rests on the prestress/buckling split")
        bad = [r["level"] for r in rs if not r["certified"]]
        if bad:
            open_items.append(f"levels {bad} at {label} not certified")
    lines.append("* **Open**: " + ("; ".join(open_items) if open_items else "nothing recorded") + ".")
    return "\n".join(lines) + "\n"


def render(out: dict) -> str:
    """Markdown summary of the benchmark JSON (numbers rounded for display only)."""
    lines = []
    for label in ("T=0.01", "T=1e-6"):
        rs = [r for r in out["rows"] if r["sweep"] == label]
        rich = out.get(f"richardson {label}", {})
        ref = rich.get("extrapolated", float("nan"))
        est = split_estimate(out) if label == "T=0.01" else None
        if est is not None:
            ref = est["estimate"]
        lines.append(f"\n### prestress at {label}\n")
        lines.append("| level | triangles | free dofs | h | ε_c | err vs extrapolation | certified | "
                     "wall [s] (planar / ops / eigen) | zero spacing y⁺−y⁻ | clamp dist. | parity x,y | "
                     "gap μ₁→μ₃ (x-parity split) |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in rs:
            v = r["values"]
            m = r.get("mode0", {})
            err = (v[0] / ref - 1.0) if v and math.isfinite(ref) else float("nan")
            gap = (v[0] - v[2]) / v[0] if len(v) > 2 else float("nan")
            lines.append(
                f"| {r['level']} | {r['n_triangles']} | {r['n_free']} | {r['h']:.4f} | "
                f"{v[0]:.5e} | {err:+.2%} | {r['certified']} | {r['wall_s']:.1f} "
                f"({r['t_planar']:.1f} / {r['t_operators']:.1f} / {r['t_eigen']:.1f}) | "
                f"{m.get('zero_spacing', float('nan')):.4f} | {m.get('clamp_distance', float('nan')):.3f} | "
                f"{m.get('parity_x', float('nan')):+.2f},{m.get('parity_y', float('nan')):+.2f} | {gap:.2%} |"
            )
        if math.isfinite(ref):
            within = {r["level"]: abs(r["values"][0] / ref - 1.0) <= 5e-3 for r in rs if r["values"]}
            ok = [r for r in rs if within.get(r["level"])]
            if ok:
                stays = min(lv for lv in within if all(within[q] for q in within if q >= lv))
                lines.append(f"\nTime to ε_c within 0.5% of the extrapolation: level {ok[0]['level']}, "
                             f"{ok[0]['wall_s']:.1f} s (within it at every level from {stays} on)")
        if rich:
            lines.append(f"\nPlain Richardson (three finest levels): observed order p = {rich['order']:.2f}, "
                         f"extrapolated ε_c = {rich['extrapolated']:.5e} (NaN or negative order: the "
                         f"sequence is not monotone)")
        if est is not None:
            lines.append(f"\nSplit-corrected extrapolation (error column): ε_c ≈ {est['estimate']:.5e}; "
                         f"buckling part order {est['order_buckling']:.2f}, correction "
                         f"{est['correction_buckling']:+.2e}; prestress part order "
                         f"{est['order_prestress']:.2f}, correction {est['correction_prestress']:+.2e}")
    split = out.get("split")
    if split:
        own_f = [r for r in out["rows"] if r["sweep"] == "T=0.01" and r["level"] == split[0]["fine_level"]]
        lines.append("\n### error split (T=0.01): buckling operators vs planar prestress\n")
        lines.append("| level | ε_c own prestress | ε_c with fine-level prestress | planar part P(ℓ)−P(f) | "
                     "buckling part B(ℓ)−B(f) |")
        lines.append("|---|---|---|---|---|")
        for r in split:
            bpart = (r["fine_prestress"] / own_f[0]["values"][0] - 1.0) if own_f else float("nan")
            lines.append(f"| {r['level']} | {r['own']:.5e} | {r['fine_prestress']:.5e} | "
                         f"{r['own'] / r['fine_prestress'] - 1.0:+.3%} | {bpart:+.3%} |")
        if own_f and len(split) >= 3:
            f0 = own_f[0]["values"][0]
            b = [r["fine_prestress"] - f0 for r in split[-3:]]
            pp = [r["own"] - r["fine_prestress"] for r in split[-3:]]
            # differences to the fine level: (X(ℓ)−X(f)) ∝ h^p − h_f^p; ratio of the last two levels
            for name, d in (("buckling", b), ("prestress", pp)):
                if d[1] != 0 and d[2] != 0 and d[1] / d[2] > 1:
                    rp = d[1] / d[2] - 1.0  # = 2^p when the fine level is one finer than the last
                    lines.append(f"\n{name} part: observed order p = {math.log2(rp):.2f} (levels "
                                 f"{split[-2]['level']}, {split[-1]['level']} vs {split[0]['fine_level']})")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
