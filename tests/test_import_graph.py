"""The import graph of mjcrowd: no circles, the CLI on top, and runners apart from the report.

Every module under ``mjcrowd/`` is parsed with ``ast`` (nothing is imported),
and every import statement counts wherever it is: at the top, inside a
function, or under ``if TYPE_CHECKING``. ``from a.b import c`` is an edge to
``a.b.c`` when that is a module, else to ``a.b``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "mjcrowd"
RUNNERS = {f"mjcrowd.evaluation.{name}" for name in ("evaluate", "gap", "ladder", "sweep")}
REPORT = "mjcrowd.evaluation.report"

# Circles that are known and being removed in parallel (issue 22: the sweep
# builds its requests through the CLI's parser). Each is expected to be found,
# and its test below is an expected failure; once a circle is gone that test
# passes, fails as strict, and its entry here must be deleted. Add nothing.
KNOWN_CYCLES_BEING_REMOVED: set[frozenset[str]] = set()


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The mjcrowd module ``name`` is, or lives in (None outside mjcrowd)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(module: str) -> set[str]:
    """The mjcrowd modules that ``module`` imports, at any depth of its code."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the package, up level - 1
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, *([base] if base else [])])
            targets = [f"{base}.{alias.name}" for alias in node.names]
        else:
            continue
        found |= {target for name in targets if (target := _resolve(name)) and target != module}
    return found


GRAPH = {module: imports_of(module) for module in MODULES}


def strongly_connected(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The graph's circles: its strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(frozenset(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def reachable(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for nxt in graph.get(todo.pop(), ()):
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def _in_report(module: str) -> bool:
    return module == REPORT or module.startswith(REPORT + ".")


def _on_known_cycle(a: str, b: str) -> bool:
    return any({a, b} <= cycle for cycle in KNOWN_CYCLES_BEING_REMOVED)


def _show(cycles) -> str:
    return "; ".join(" <-> ".join(sorted(cycle)) for cycle in cycles)


def test_the_parser_sees_what_python_imports():
    """The checks below can fail: the graph holds edges known to exist, at the top and inside functions."""
    assert len(MODULES) > 40 and "mjcrowd.evaluation.report.document" in MODULES
    assert "mjcrowd.evaluation.evaluate" in GRAPH["mjcrowd.evaluation.ladder"]  # top level
    assert "mjcrowd.evaluation.report" in GRAPH["mjcrowd.cli.commands"]  # inside cmd_report
    assert "mjcrowd.evaluation.run_dir" in GRAPH["mjcrowd.evaluation.gap"]  # from package import module
    assert strongly_connected({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [frozenset("abc")]
    assert strongly_connected({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    cycles = [cycle for cycle in strongly_connected(GRAPH) if cycle not in KNOWN_CYCLES_BEING_REMOVED]
    assert not cycles, f"import circles: {_show(cycles)}"


@pytest.mark.parametrize("cycle", [pytest.param(cycle, id=" <-> ".join(sorted(cycle)),
                                                marks=pytest.mark.xfail(strict=True, reason="being removed"))
                                   for cycle in sorted(KNOWN_CYCLES_BEING_REMOVED, key=sorted)])
def test_known_cycle_is_gone(cycle):
    assert cycle not in strongly_connected(GRAPH), f"still an import circle: {_show([cycle])}"


def test_evaluation_never_imports_the_cli():
    offenders = sorted(f"{module} imports {target}" for module, targets in GRAPH.items()
                       if module.startswith("mjcrowd.evaluation") for target in targets
                       if (target == "mjcrowd.cli" or target.startswith("mjcrowd.cli."))
                       and not _on_known_cycle(module, "mjcrowd.cli"))
    assert not offenders, "; ".join(offenders)


def test_runners_and_the_report_never_import_each_other():
    """Not directly, and not through any other module either (the known
    circles' edges aside: the sweep reaches the report only through the CLI)."""
    graph = {module: {t for t in targets if not _on_known_cycle(module, t)} for module, targets in GRAPH.items()}
    offenders = []
    for module in graph:
        if module in RUNNERS:
            offenders += [f"runner {module} imports {t}" for t in sorted(reachable(graph, module)) if _in_report(t)]
        if _in_report(module):
            offenders += [f"report {module} imports {t}" for t in sorted(reachable(graph, module)) if t in RUNNERS]
    assert not offenders, "; ".join(offenders)
