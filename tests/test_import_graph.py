"""The structure of ``repro/`` (issue 21): its modules import each other without a cycle — counting the
imports inside functions, so that none can hide one — and ``repro`` never imports ``paper_figures``
(the figures stand on the results and are found as an installed plugin, ``repro.report.FIGURE_GROUP``)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _module(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking_lines(tree: ast.AST) -> set[int]:
    """Lines inside ``if TYPE_CHECKING:`` blocks (imports for annotations only, never executed)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in node.body:
                out.update(range(sub.lineno, (sub.end_lineno or sub.lineno) + 1))
    return out


def imports(package: str, root: Path = ROOT) -> dict[str, set[str]]:
    """Module → the modules of the project it imports (executed imports only; ``from a import b`` counts
    as importing ``a.b`` when that is a module, else ``a``)."""
    files = {_module(p, root): p for p in (root / package).rglob("*.py")}
    known = {_module(p, root) for d in ("repro", "solvers", "paper_figures", package)
             for p in (root / d).rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in files.items():
        tree = ast.parse(path.read_text())
        skip = _type_checking_lines(tree)
        pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
        deps: set[str] = set()
        for node in ast.walk(tree):
            if getattr(node, "lineno", 0) in skip:
                continue
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                for a in node.names:
                    deps.add(f"{base}.{a.name}" if f"{base}.{a.name}" in known else base)
        graph[name] = {d for d in deps if d in known and d != name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every elementary cycle found by a depth-first search (one per back edge)."""
    out, state, stack = [], {}, []

    def visit(n: str) -> None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if m not in graph:
                continue
            if state.get(m) == 1:
                out.append(stack[stack.index(m):] + [m])
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)
    return out


def test_repro_modules_import_each_other_without_a_cycle():
    graph = imports("repro")
    within = {n: {d for d in deps if d.startswith("repro")} for n, deps in graph.items()}
    assert cycles(within) == []


def test_repro_never_imports_paper_figures():
    offenders = {n: sorted(d for d in deps if d.startswith("paper_figures"))
                 for n, deps in imports("repro").items()}
    assert {n: d for n, d in offenders.items() if d} == {}


def test_the_checker_sees_a_cycle_and_a_hidden_import(tmp_path):
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg import b\n")
    (pkg / "b.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import a\n")
    assert cycles(imports("pkg", tmp_path)) == []  # an annotation-only import is no cycle
    (pkg / "b.py").write_text("def f():\n    from pkg import a\n")
    assert cycles(imports("pkg", tmp_path)) == [["pkg.a", "pkg.b", "pkg.a"]]  # a hidden one is
