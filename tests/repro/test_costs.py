"""The generated cost table (repro/costs.py): sums, medians, the branch-study split, the README block."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from repro.costs import BEGIN, END, cost_markdown, cost_table, update_readme


def _obs() -> pd.DataFrame:
    return pd.DataFrame({
        "tier": ["ci"] * 5,
        "state": ["planar", "planar", "wrinkled", "wrinkled", "wrinkled"],
        "solver": ["fem", "fem", "fem", "fem", "dmesh"],
        "start": ["default", "default", "default", "sine6", "default"],
        "wall_time": [1.0, 3.0, 20.0, 50.0, 4.0],
    })


def test_totals_medians_and_branch_split():
    t = cost_table(_obs(), pd.DataFrame({"tier": ["ci"], "solver": ["fem"], "wall_time": [7.0]}))
    row = t.set_index(["part", "solver"])
    assert row.loc[("planar", "fem"), "solves"] == 2
    assert row.loc[("planar", "fem"), "median_s"] == pytest.approx(2.0)
    assert row.loc[("planar", "fem"), "max_s"] == pytest.approx(3.0)
    assert row.loc[("wrinkled", "fem"), "total_s"] == pytest.approx(20.0)
    assert row.loc[("wrinkled (branch study)", "fem"), "total_s"] == pytest.approx(50.0)
    assert row.loc[("extreme scenes", "fem"), "total_s"] == pytest.approx(7.0)
    whole = row.loc[("whole job", "all")]
    assert whole["total_s"] == pytest.approx(1 + 3 + 20 + 50 + 4 + 7)
    assert whole["solves"] == 6
    assert math.isnan(whole["median_s"])


def test_empty_store_gives_empty_table():
    assert cost_table(pd.DataFrame(columns=["tier", "state", "solver", "wall_time"])).empty


def test_markdown_and_readme_block(tmp_path):
    md = cost_markdown(cost_table(_obs()), label="from a test store")
    assert md.splitlines()[0] == "| tier | state | fem | dmesh | all |"
    assert "| `ci` | planar | 2 × 2 s (3 s); 4 s | — | 4 s |" in md
    assert "| `ci` | whole job |  |  | 5 solves, **78 s** |" in md
    assert md.index("| planar |") < md.index("| wrinkled |") < md.index("| whole job |")
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{BEGIN}\nold\n{END}\noutro\n")
    assert update_readme(readme, md)
    text = readme.read_text()
    assert "old" not in text and md in text and text.startswith("intro") and text.endswith("outro\n")
    assert not update_readme(readme, md)  # idempotent


def test_readme_without_markers_is_refused(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("no block here\n")
    with pytest.raises(ValueError, match="costs:begin"):
        update_readme(readme, "x")


def test_cli_costs_prints_the_table_and_rewrites_the_readme(tmp_path, capsys):
    from repro.cli import main
    from repro.results import Store

    store = Store(tmp_path / "res" / "ci", tier="ci")
    for i, (state, wall) in enumerate([("planar", 0.5), ("wrinkled", 12.0)]):
        store.put({"key": f"fem-scene{i}-ci+0-v1", "solver": "fem", "state": state, "start": "default",
                   "level": 0, "wall_time": wall, "code_version": "v1"})
    readme = tmp_path / "README.md"
    readme.write_text(f"x\n{BEGIN}\n{END}\n")
    assert main(["costs", "--results", str(tmp_path / "res"), "--readme", str(readme)]) == 0
    out = capsys.readouterr().out
    assert "| `ci` | wrinkled | 1 × 12 s (12 s); 12 s | 12 s |" in out
    assert "| `ci` | whole job |  | 2 solves, **12 s** |" in out and "code versions: fem v1" in out
    assert out.strip() in readme.read_text()


def test_cli_costs_on_an_empty_folder_is_exit_3(tmp_path, capsys):
    from repro.cli import main

    assert main(["costs", "--results", str(tmp_path)]) == 3
    assert "nothing stored" in capsys.readouterr().err
