"""The layering (DEVELOPERS.md), read from the source so that it cannot rot: the solver-neutral core
``fishway`` <- ``mps`` and ``openfoam_cases`` (never each other) <- ``compare``; no package imports
another package's private ``_module``; no import cycle anywhere, late imports included.

The tests themselves are left out: a package's tests may open its private modules (white box)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from .conftest import ROOT

ALLOWED = {
    "fishway": set(),
    "mps": {"fishway"},
    "openfoam_cases": {"fishway"},
    "compare": {"fishway", "mps", "openfoam_cases"},
    "bench": {"fishway", "mps", "openfoam_cases", "compare"},
}
"""Which of the project's packages each may import."""


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in ALLOWED:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


MODULES = _modules()


def _typing_only(node: ast.AST, parents: dict) -> bool:
    """Inside ``if TYPE_CHECKING:`` (no import at run time)."""
    while node in parents:
        node = parents[node]
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return True
    return False


def imports_of(name: str) -> list[tuple[str, int]]:
    """(imported module, line) of every run-time import in a module, relative ones resolved; for
    ``from pkg import x`` where ``pkg.x`` is a module of the project, that module."""
    path = MODULES[name]
    tree = ast.parse(path.read_text())
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    package = name if path.stem == "__init__" else name.rsplit(".", 1)[0]
    if not package:
        package = name
    out = []
    for node in ast.walk(tree):
        if _typing_only(node, parents):
            continue
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([base] if base else []))
            for a in node.names:
                sub = f"{base}.{a.name}"
                out.append((sub if sub in MODULES else base, node.lineno))
    return [(m, line) for m, line in out if m.split(".")[0] in ALLOWED]


@pytest.mark.parametrize("name", sorted(MODULES))
def test_a_module_imports_only_the_layers_below(name):
    own = name.split(".")[0]
    wrong = [(m, line) for m, line in imports_of(name) if m.split(".")[0] not in ALLOWED[own] | {own}]
    assert not wrong, f"{MODULES[name].relative_to(ROOT)} imports {wrong} (allowed: {sorted(ALLOWED[own])})"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_imports_another_packages_private_module(name):
    own = name.split(".")[0]
    wrong = [(m, line) for m, line in imports_of(name)
             if m.split(".")[0] != own and any(part.startswith("_") for part in m.split(".")[1:])]
    assert not wrong, f"{MODULES[name].relative_to(ROOT)} imports private modules {wrong}"


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module, or a module importing itself
    (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle():
    """Among the project's modules, every run-time import counted, late ones too (a late import
    only hides a cycle): a package's ``__init__`` imports its modules, so a module importing its
    own package by name closes a cycle as well."""
    graph = {name: {m for m, _ in imports_of(name) if m in MODULES and m != name} for name in MODULES}
    assert not _cycles(graph), _cycles(graph)


def test_the_checker_sees_a_cycle_and_a_forbidden_arrow():
    """The checks above can fail: a made-up cycle is found, and so is a private module's name."""
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
    assert "mps._fishway" in MODULES and any(part.startswith("_") for part in "mps._fishway".split(".")[1:])
