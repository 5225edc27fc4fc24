"""Guards of the layout a newcomer reads (issue 21): the README's length and generated cost block, and the
size of modules (one job each: ≤ 500 lines; a module over it would be listed here and could not grow)."""

from __future__ import annotations

from pathlib import Path

from repro.costs import BEGIN, END

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 500
#: Modules allowed over MAX_LINES, each at most its length then, until it is split: none since
#: 2026-12-21 (repro/cli.py and solvers/fem/newton.py were split).
OVER: dict[str, int] = {}


def test_readme_is_short_and_has_the_generated_cost_block():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    assert text.count(BEGIN) == 1 and text.count(END) == 1 and text.index(BEGIN) < text.index(END)


def test_no_module_grows_past_500_lines():
    too_long = {}
    for package in ("repro", "solvers", "paper_figures"):
        for path in (ROOT / package).rglob("*.py"):
            rel = path.relative_to(ROOT).as_posix()
            n = len(path.read_text(encoding="utf-8").splitlines())
            if n > OVER.get(rel, MAX_LINES):
                too_long[rel] = n
    assert not too_long, f"modules over {MAX_LINES} lines (split them): {too_long}"
