"""The package's import graph: no cycles, no private names imported across modules.

Every ``import`` and ``from ... import`` of a roadvib module is collected from the source
(with ast, imports inside functions included); ``from package import name`` counts as an
import of the submodule ``package.name`` where there is one, else of the package. A private
module (``roadvib._checks``) may be imported; a private name (``_foo``) from another module
may not, nor reached as an attribute of an imported roadvib module.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def _modules() -> dict[str, Path]:
    out = {}
    for path in (SRC / "roadvib").rglob("*.py"):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _graph():
    modules = _modules()
    edges = {name: set() for name in modules}
    private = []
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name in modules:
                        edges[name].add(alias.name)
                        aliases[alias.asname or alias.name] = alias.name
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package[: len(package) - node.level + 1]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module
                if source not in modules:
                    continue
                for alias in node.names:
                    sub = f"{source}.{alias.name}"
                    if sub in modules:
                        edges[name].add(sub)
                        aliases[alias.asname or alias.name] = sub
                    else:
                        edges[name].add(source)
                        if alias.name.startswith("_") and not alias.name.startswith("__"):
                            private.append(f"{name}: from {source} import {alias.name}")
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
                target = aliases.get(node.value.id)
                attr = node.attr
                if target and target != name and attr.startswith("_") and attr[1] != "_":
                    private.append(f"{name}: {node.value.id}.{attr}")
    return edges, private


def _cycles(edges) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in edges[v]:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_graph_sees_the_package():
    edges, _ = _graph()
    assert "roadvib.fem.box3d.model" in edges
    assert "roadvib.fem.box3d.hexcore" in edges["roadvib.fem.box3d.model"]
    assert "roadvib.fem.integrate" in edges["roadvib.fem.axisymmetric.propagator"]


def test_no_import_cycles():
    edges, _ = _graph()
    assert _cycles(edges) == []


def test_no_private_names_across_modules():
    _, private = _graph()
    assert private == []


def test_3d_model_does_not_import_the_axisymmetric_one():
    edges, _ = _graph()
    box3d = [m for m in edges if m.startswith("roadvib.fem.box3d")]
    assert box3d
    for module in box3d:
        assert not any(e.startswith("roadvib.fem.axisymmetric") for e in edges[module]), module
