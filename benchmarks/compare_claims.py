"""Compare two claims tables (``<results>/<tier>/claims.csv``): verdict, solver verdict and agreement
changes, and every value or uncertainty that moved by more than 1e-9 relative.

    python benchmarks/compare_claims.py OLD/ci/claims.csv NEW/ci/claims.csv

(How this session's "verdicts unchanged" checks were made: a store from ``python -m repro run --tier ci``
or from a CI run's claim tests, ``RIBBON_REPRO_TEST_RESULTS``, re-evaluated with ``python -m repro run
--tier ci --results <copy of it>``, which solves nothing and writes claims.csv.)
"""

from __future__ import annotations

import argparse
import math

import pandas as pd

REL = 1e-9


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    args = ap.parse_args()
    old = pd.read_csv(args.old, comment="#").set_index(["claim", "solver"])
    new = pd.read_csv(args.new, comment="#").set_index(["claim", "solver"])
    common = old.index.intersection(new.index)
    print(f"rows: {len(old)} old, {len(new)} new, {len(common)} in both")
    for col in ("verdict", "solver_verdict", "agreement"):
        changed = [(i, old.loc[i, col], new.loc[i, col]) for i in common
                   if str(old.loc[i, col]) != str(new.loc[i, col])]
        print(f"{col} changes: {changed}")
    moved = []
    for i in common:
        for col in ("value", "uncertainty"):
            a, b = float(old.loc[i, col]), float(new.loc[i, col])
            if math.isnan(a) and math.isnan(b):
                continue
            rel = abs(a - b) / max(abs(a), abs(b), 1e-300)
            if not rel <= REL:
                moved.append((rel, i, col, a, b))
    print(f"{len(moved)} values moved by more than {REL:g} relative:")
    for rel, i, col, a, b in sorted(moved, reverse=True):
        print(f"  {i[0]} [{i[1]}] {col}: {a:.6g} -> {b:.6g} (relative {rel:.2g})")


if __name__ == "__main__":
    main()
