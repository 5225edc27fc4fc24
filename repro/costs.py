"""What a tier costs, generated from a results store: tier × state × solver → time per solve, and the job.

The README's cost table is this module's output for a stored ``python -m repro all --tier ci`` run
(``python -m repro costs --results <store> --readme README.md`` rewrites the block between the
``<!-- costs:begin -->`` and ``<!-- costs:end -->`` markers), so no cost figure is typed by hand.

The time of a solve is its row's ``wall_time`` (the solver's own clock: ``SolveMeta.wall_time``);
solves of the branch study (``start`` ≠ default) are counted under the state as ``branch study``.  The
job's total is the sum over every table of the store (claims' solves, work–precision's extra levels,
extreme scenes): what a run from an empty store spends solving, without the start-up and the report.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pandas as pd

from solvers.api import STATES

__all__ = ["cost_table", "cost_markdown", "update_readme", "BEGIN", "END"]

BEGIN = "<!-- costs:begin -->"
END = "<!-- costs:end -->"


#: The part of a solve from a non-default start: ``<state>`` + this.
BRANCH_PART = " (branch study)"


def _part(obs: pd.DataFrame) -> pd.Series:
    """The row's state, or ``<state> (branch study)`` for a solve from a non-default start."""
    start = obs["start"].fillna("") if "start" in obs else pd.Series("", index=obs.index)
    is_branch = ~start.astype(str).isin(["", "default", "nan"])
    return obs["state"].where(~is_branch, obs["state"] + BRANCH_PART)


def cost_table(observations: pd.DataFrame, extremes: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per (tier, part, solver): solves, median and max seconds per solve, total seconds.

    ``observations`` is ``Store.observations()`` (one row per solve); ``extremes`` the extremes table
    (one row per extreme scene × solver; its ``wall_time`` includes the child process).  A last row per
    tier, part ``whole job``, sums every total of that tier.
    """
    frames = []
    if len(observations):
        obs = observations.assign(part=_part(observations))
        frames.append(obs[["tier", "part", "solver", "wall_time"]])
    if extremes is not None and len(extremes):
        frames.append(extremes.assign(part="extreme scenes")[["tier", "part", "solver", "wall_time"]])
    cols = ["tier", "part", "solver", "solves", "median_s", "max_s", "total_s"]
    if not frames:
        return pd.DataFrame(columns=cols)
    rows = pd.concat(frames, ignore_index=True)
    rows["wall_time"] = pd.to_numeric(rows["wall_time"], errors="coerce")
    g = rows.groupby(["tier", "part", "solver"], sort=True)["wall_time"]
    table = pd.DataFrame({"solves": g.size(), "median_s": g.median(), "max_s": g.max(),
                          "total_s": g.sum(min_count=1)}).reset_index()
    whole = (table.groupby("tier", as_index=False)
             .agg(solves=("solves", "sum"), total_s=("total_s", "sum"))
             .assign(part="whole job", solver="all", median_s=math.nan, max_s=math.nan))
    return pd.concat([table, whole[cols]], ignore_index=True)[cols]


def _s(v: float) -> str:
    if not math.isfinite(v):
        return "—"
    if v >= 600:
        return f"{v / 60:.1f} min"
    return f"{v:.2g} s" if v < 10 else f"{v:.0f} s"


def cost_markdown(table: pd.DataFrame, label: str = "") -> str:
    """The table as Markdown, one row per (tier, state) and one column per solver: "n × median (max);
    total" (times rounded for display only); the last row per tier is the whole job.  ``label`` is the
    provenance line under it."""
    solvers = [s for s in dict.fromkeys(table["solver"]) if s != "all"]
    lines = ["| tier | state | " + " | ".join(solvers) + " | all |",
             "|---|---|" + "---|" * (len(solvers) + 1)]
    # the paper's order of the states, each part of a state (its branch study too) under it
    order = {part: i for i, st in enumerate(STATES) for part in (st, st + BRANCH_PART)}
    table = table.assign(_o=[(order.get(part, len(STATES)), part == "whole job", part)
                             for part in table.part])
    for (tier, part), g in table.sort_values(["tier", "_o"]).groupby(["tier", "part"], sort=False):
        by = {r.solver: r for r in g.itertuples(index=False)}
        if part == "whole job":
            cells = [""] * len(solvers) + [f"{int(by['all'].solves)} solves, **{_s(by['all'].total_s)}**"]
        else:
            cells = [f"{int(by[s].solves)} × {_s(by[s].median_s)} ({_s(by[s].max_s)}); {_s(by[s].total_s)}"
                     if s in by else "—" for s in solvers] + [_s(g.total_s.sum())]
        lines.append(f"| `{tier}` | {part} | " + " | ".join(cells) + " |")
    if label:
        lines += ["", label]
    return "\n".join(lines)


def update_readme(readme: Path | str, block: str) -> bool:
    """Replace the text between ``BEGIN`` and ``END`` in ``readme`` by ``block``; True if it changed.

    Raises ValueError when the markers are missing (the README's cost section was edited by hand)."""
    path = Path(readme)
    text = path.read_text(encoding="utf-8")
    pattern = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END), re.S)
    if not pattern.search(text):
        raise ValueError(f"{path}: no {BEGIN} … {END} block to rewrite")
    new = pattern.sub(lambda _: f"{BEGIN}\n{block}\n{END}", text, count=1)
    if new == text:
        return False
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(new, encoding="utf-8")
    tmp.replace(path)
    return True
