"""ε continuation of the fem wrinkled state on the fine tiers (:func:`solve_class_continued`).

A class solve at a small ε from the scene's own start (the threshold mode) spends 100–200 shifted Newton
steps finding the pattern, and on the standard tier's meshes it may not converge in 200.  From the
minimum of a neighbouring ε (ratio 1.6) on the same mesh it takes 19–89 (measured at ci −1, ci 0 and
standard −1: benchmarks/RESULTS_wrinkled_fem.md §13).  So on ``TIERS`` a scene with ε < ``EPS_TOP`` is
solved along a fixed chain ε_k = EPS_TOP / RATIO^k (k = 0, 1, … while ε_k > ε), then ε itself: the
chain's first point from the scene's own start, every later one from the previous minimum.

The chain is the scene's own (a fixed grid, the same whatever else is solved), so a row does not depend
on what the process solved before; the minima of its points are kept per process (``_MEMO``, keyed by
mesh, scene without ε, class and ε_k) so that the scenes of an ε sweep share them — a kept point and a
recomputed one are the same numbers (tested).  ``solvers.fem.release_caches`` drops them.  A chain point
that does not converge is not kept, and the chain goes on from its state.  NOTE: it used to end the
chain, the class then solved from its own start; measured, that start failed at ε = 9.3e-10 on standard
0's companion mesh (the threshold mode's inertia fell back to SuperLU, which pivoted off the diagonal:
an error, not a row), and from the own start a small ε is the 100–200-step pattern search anyway.

Across processes: where the environment names a folder (``solvers.fem.KEEP_VARIABLE``, set by the
harness on the archived tiers, one folder per fem code version: ``repro.solver_keep``), every converged
chain point is also written there (``<sha1 of the key>.npz``, atomically) and read back before it is
solved, so that a run stopped at the end of a sitting resumes its chains where they stopped (a level-0
chain is hours of steps).  A file that is absent, unreadable or for another key is recomputed.  The
folder's minima are this code's only if the folder is this code version's: the harness's part.

On these tiers a class solve may take ``MAX_ITERATIONS`` Newton steps (the ci tier's solves keep
``newton.MAX_ITERATIONS`` = 200).  NOTE: measured (``benchmarks/wrinkled_fem_chain_ratio.py``, standard
−2, L̃ = 8, T̃ = 0.01, y-even): between neighbouring chain points the pattern reorganizes (λ ∝ ε^(1/4)
changes by 12 % per point at ratio 1.6, a few wrinkles more across the width) and Newton crawls through
it, 20–200 steps per point (172 at 6.1e-9; 200 and not converged at 2.38e-9), about the same total
for any ratio (4e-8 → 2e-9: 897, 790 and 746 steps at ratios 1.25, 1.6 and 2.5, with one or two points
stopped at 200); the archived standard −1 rows at ε = 2e-9 and 3.7e-9 stopped at the 200-step cap from
the chain point next to them.

Companion mesh: on these tiers a level's chain does not run on the level's own mesh but on its companion
(``companion_mesh``): the same y lines — the rows across the width, which set how many wrinkles fit — and
the x lines of ``COMPANION_X_LEVELS`` levels below (the wrinkles vary slowly along x): a quarter of the
unknowns, half on −1 (the floor's x lines, below); the companion's minimum at the scene's own ε,
prolonged, starts the level's Newton, a polish. NOTE: measured (``benchmarks/wrinkled_fem_nested_fine.py``
and ``…_companion.py``, L̃ = 8, T̃ = 0.01, y-even, counts under load 3–6), level 0 reached three ways at ε
= 3.7e-9 (8.3 rows per period on standard −1): from the chain on the companion (37 × 295 lines, as many
unknowns as −1; 908 steps) the level-0 Newton takes **17** steps (86 CPU s) to U = −3.97927481727718e-4;
from standard −1's own chain minimum (nested iteration; 960 steps on −1) **174** (895 CPU s: ten to 1e-11
of U, then a crawl along the soft pattern valley) to the same U to the last digit; a chain on level 0
itself is ≈ 900 steps at 4× the unknowns. At ε = 1.5e-8 (14 rows on −1) the nested path took 18. So the
rows across the width, not the x lines, decide whether the finer level only polishes. Standard −1 at ε =
3.7e-9 from its companion (37 × 149 lines, half the unknowns: 995 chain steps at about half the cost of
−1's own 960) polishes in **10** steps, to U 7.8e-13 (3e-5 of the gain) below the minimum of −1's own
chain, whose 3.815e-9 point had stopped at the 200-step cap (the companion's took 346). The floor: x lines
of standard −3 (19 × 149 for −1) failed in the threshold mode of the chain's first point (the inertia's
SuperLU fallback pivoted off the diagonal), so no companion has coarser x lines than −2's, and −2 goes
along the chain on its own mesh, as before.

NOTE: the price is the branch's history: where a neighbouring ε has another wrinkle number, the chain
may stay on a metastable branch (ci −1 at t/W = 4e-5: 13 half-waves against the own start's 11, U 0.6 %
of the gain higher); at ci 0 and standard −1 it found the same or a lower minimum in every measured case.
"""

from __future__ import annotations

import dataclasses
import fcntl
import hashlib
import json
import os
import zipfile
from pathlib import Path
from typing import Any, Callable

import numpy as np

from solvers.api import Resolution, Scene
from solvers.fem import KEEP_VARIABLE
from solvers.fem.linalg import SPDSolver
from solvers.fem.wrinkled.class_solve import ClassSolve, solve_class
from solvers.fem.wrinkled.field import prolong

__all__ = ["TIERS", "EPS_TOP", "RATIO", "MAX_ITERATIONS", "COMPANION_X_LEVELS", "COMPANION_X_FLOOR", "chain",
           "uses_chain", "companion_mesh", "solve_class_continued", "solve_class_fine", "clear_memo"]

Mesh = tuple[np.ndarray, np.ndarray]

#: Tiers whose wrinkled solves go along the ε chain (the ci tier's ε ≥ 0.1 ε_c never would).
TIERS = ("standard", "paper")
#: ε of the chain's first point (0.04 ε_c at ε_c = 1e-6), and the ratio of neighbouring points (measured
#: at 1.6; 0.04 / 1.6⁸ = 9.31e-4, the paper's smallest ε/ε_c).
EPS_TOP = 4e-8
RATIO = 1.6
MEMO_SIZE = 64
#: A fine-tier level's chain runs on its companion mesh: its own y lines, the x lines of this many levels
#: below, and not below COMPANION_X_FLOOR (module docstring, "Companion mesh").
COMPANION_X_LEVELS = 2
COMPANION_X_FLOOR = -2
#: Newton steps allowed to each class solve along the chain (module docstring, NOTE).
MAX_ITERATIONS = 600
_MEMO: dict[tuple, tuple[dict[str, np.ndarray], float]] = {}


def chain(eps: float) -> list[float]:
    """The ε of the chain to ``eps``: EPS_TOP / RATIO^k while above ε (to 1e-6 relative), then ε."""
    points = []
    k = 0
    while (e := EPS_TOP / RATIO**k) > eps * (1.0 + 1e-6):
        points.append(e)
        k += 1
    return points + [eps]


def uses_chain(scene: Scene, resolution: Resolution) -> bool:
    """Whether the solve of ``scene`` goes along the ε chain: a fine tier, the default start, ε < EPS_TOP."""
    return resolution.tier in TIERS and scene.start == "default" and 0.0 < scene.eps < EPS_TOP


def clear_memo() -> None:
    """Forget the kept chain minima."""
    _MEMO.clear()


def _key(scene: Scene, mesh: tuple[np.ndarray, np.ndarray], parity_y: int, eps: float, scaling: str) -> tuple:
    others = {k: v for k, v in scene.as_dict().items() if k != "eps"}  # the scene without its ε
    return (mesh[0].tobytes(), mesh[1].tobytes(), json.dumps(others, sort_keys=True, default=repr), parity_y,
            float(eps), scaling)


def solve_class_continued(scene: Scene, mesh: tuple[np.ndarray, np.ndarray], parity_y: int, *,
                          scaling: str = "jacobi", deadline: float | None = None,
                          solver: SPDSolver | None = None) -> ClassSolve:
    """The class solve of ``scene`` on ``mesh`` at the end of its ε chain (module docstring); its
    ``info`` counts the chain's points solved here and their Newton steps (``eps_chain_*``)."""
    points = chain(scene.eps)
    raw: dict[str, np.ndarray] | None = None
    eps_c = float("nan")
    solved, steps, unconverged = 0, 0, 0
    for i, e in enumerate(points):
        last = i == len(points) - 1
        key = _key(scene, mesh, parity_y, e, scaling)
        if not last and (kept := _kept(key)) is not None:
            raw, eps_c = kept
            continue
        cs = solve_class(scene.replace(eps=e), [mesh], parity_y, scaling=scaling, deadline=deadline,
                         solver=solver, start_raw=raw, max_iterations=MAX_ITERATIONS)
        solved, steps = solved + 1, steps + cs.result.iterations
        if i == 0:
            eps_c = cs.eps_c
        raw = cs.raw
        if not cs.result.converged:  # not kept; the chain goes on from its state (module docstring)
            unconverged += not last
            continue
        _keep(key, raw, eps_c)  # the scene's own point too: the start of the level's polish
    how = f"continued in ε from {points[0]:.4g} over {len(points) - 1} points" if len(points) > 1 else ""
    if unconverged:
        how += f", {unconverged} of them not converged"
    return _noted(cs, eps_c, how, solved, steps, unconverged)


def companion_mesh(resolution: Resolution, mesh_of: Callable[[Resolution], Mesh]) -> Mesh:
    """The mesh a fine-tier level's chain runs on (module docstring, "Companion mesh"): this level's y
    lines (the rows across the width, which set λ) and the x lines of ``COMPANION_X_LEVELS`` levels below
    (not below ``COMPANION_X_FLOOR``)."""
    x_level = max(resolution.level - COMPANION_X_LEVELS, COMPANION_X_FLOOR)
    return mesh_of(Resolution(resolution.tier, x_level))[0], mesh_of(resolution)[1]


def solve_class_fine(scene: Scene, resolution: Resolution, mesh_of: Callable[[Resolution], Mesh],
                     parity_y: int, *, scaling: str = "jacobi", deadline: float | None = None,
                     solver: SPDSolver | None = None) -> ClassSolve:
    """The class solve of ``scene`` on the fine tier ``resolution`` (``uses_chain``): the ε chain on the
    level's companion mesh down to the scene's own ε (kept), its minimum prolonged to the level's mesh
    (``field.prolong``), then Newton there (module docstring, "Companion mesh").  ``info``: the chain's
    counts (``eps_chain_*``, 0 where the companion's minimum at this ε was kept) and
    ``companion_x_nodes``."""
    fine = mesh_of(resolution)
    companion = companion_mesh(resolution, mesh_of)
    if all(np.array_equal(a, b) for a, b in zip(companion, fine)):  # the floor level: its own mesh
        return solve_class_continued(scene, fine, parity_y, scaling=scaling, deadline=deadline, solver=solver)
    counts = ("eps_chain_points_solved", "eps_chain_iterations", "eps_chain_points_unconverged")
    chain_info = dict.fromkeys(counts, 0.0)
    chain_label = "its minimum at this ε kept"
    if (kept := _kept(_key(scene, companion, parity_y, scene.eps, scaling))) is None:
        cs_chain = solve_class_continued(scene, companion, parity_y, scaling=scaling, deadline=deadline,
                                         solver=solver)
        kept, chain_label = (cs_chain.raw, cs_chain.eps_c), cs_chain.label
        chain_info = {k: cs_chain.info[k] for k in chain_info}
    raw, eps_c = kept
    cs = solve_class(scene, [fine], parity_y, scaling=scaling, deadline=deadline, solver=solver,
                     start_raw=prolong(raw, companion, fine), max_iterations=MAX_ITERATIONS)
    info = {**cs.info, **chain_info, "companion_x_nodes": float(companion[0].size)}
    parity = f"ζ y-{'even' if parity_y == 1 else 'odd'}"
    chain_label = chain_label.replace(f", {parity}", "")  # said once, at the end
    lines = f"{companion[0].size} × {companion[1].size} lines"
    label = f"from the companion mesh ({lines}: {chain_label}), {parity}"
    return dataclasses.replace(cs, eps_c=eps_c, info=info, label=label)


def _digest(key: tuple) -> str:
    h = hashlib.sha1()
    for part in key:
        h.update(part if isinstance(part, bytes) else repr(part).encode())
        h.update(b"\0")
    return h.hexdigest()


def _description(key: tuple) -> str:
    """The key without its mesh bytes (their digest is the file name), to check a file against."""
    return json.dumps([repr(p) for p in key[2:]] + [len(key[0]), len(key[1])])


def _keep_path(key: tuple) -> Path | None:
    folder = os.environ.get(KEEP_VARIABLE)
    return Path(folder) / f"{_digest(key)}.npz" if folder else None


def _kept(key: tuple) -> tuple[dict[str, np.ndarray], float] | None:
    """A chain point's kept minimum: this process's, else the keep folder's, else None."""
    if key in _MEMO:
        return _MEMO[key]
    path = _keep_path(key)
    if path is None or not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["description"]) != _description(key):
                return None
            kept = ({k[4:]: np.array(z[k]) for k in z.files if k.startswith("raw_")}, float(z["eps_c"]))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None  # damaged or half-written by another writer: recomputed
    _remember(key, kept)
    return kept


def _remember(key: tuple, kept: tuple[dict[str, np.ndarray], float]) -> None:
    while len(_MEMO) >= MEMO_SIZE:
        _MEMO.pop(next(iter(_MEMO)))
    _MEMO[key] = kept


def _keep(key: tuple, raw: dict[str, np.ndarray], eps_c: float) -> None:
    """Keep a converged chain point in this process and, if the environment names one, in the folder
    (written to ``.<name>.<pid>.tmp``, locked while written, then renamed: a reader never sees half a
    file, and the harness's clean-up of killed writers' temporaries knows the name)."""
    _remember(key, (raw, eps_c))
    path = _keep_path(key)
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            np.savez(f, description=np.array(_description(key)), eps_c=np.array(eps_c),
                     **{f"raw_{k}": v for k, v in raw.items()})
            f.flush()
            os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _noted(cs: ClassSolve, eps_c: float, how: str, solved: int, steps: int, unconverged: int) -> ClassSolve:
    info: dict[str, Any] = {**cs.info, "eps_chain_points_solved": float(solved),
                            "eps_chain_iterations": float(steps),
                            "eps_chain_points_unconverged": float(unconverged)}
    label = f"{cs.label} ({how})" if how else cs.label
    return dataclasses.replace(cs, eps_c=eps_c, info=info, label=label)
