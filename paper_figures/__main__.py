"""``python -m paper_figures RESULTS_DIR OUT_DIR``: draw every figure from a results folder."""

from __future__ import annotations

import sys
from pathlib import Path

from repro.results import Store

from . import FIGURES


def _main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m paper_figures RESULTS_DIR (e.g. results/ci) OUT_DIR", file=sys.stderr)
        return 2
    store, out = Store(argv[0]), Path(argv[1])
    for mod in FIGURES:
        path = mod.main(store, out)
        print(f"{mod.__name__}: {path if path else 'skipped (its data is not stored)'}")
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
