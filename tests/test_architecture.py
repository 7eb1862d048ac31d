"""The folder list is the architecture: layers, no cycles, small modules.

Layers, lowest first: ``errors``/``tolerances``/``limits``/``defaults``/``validation``;
``geometry`` and ``mechanics`` (numerics); ``design``; ``io``; ``app``; ``cli`` (with
``cli_options``, the options commands share).
A module imports only from its own layer or below, so numerics never see click,
file formats or the command line.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "kirigami_cli"

#: Longest module, in lines ("no module over ~600 lines").
MAX_LINES = 650

#: What each layer may import from kirigami_cli (besides itself).
ALLOWED = {
    "base": set(),
    "geometry": {"base"},
    "mechanics": {"base", "geometry"},
    "design": {"base", "geometry", "mechanics"},
    "io": {"base", "geometry", "mechanics", "design"},
    "app": {"base", "geometry", "mechanics", "design", "io"},
    "cli": {"base", "geometry", "mechanics", "design", "io", "app"},
}

#: Third-party packages that only the outer layers may import.
OUTER_ONLY = {"click": {"cli"}, "ezdxf": {"io"}, "svgwrite": {"io"}, "matplotlib": {"io"}}


def modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "base"  # the package itself: its version
    if parts[1] in ("cli", "cli_options", "__main__"):
        return "cli"
    if parts[1] in ("geometry", "mechanics", "design", "io", "app"):
        return parts[1]
    return "base"


def imports(path: Path) -> list[tuple[str, int]]:
    """Every imported module name (absolute), with its line, module level or not."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.module, node.lineno))
            found.extend((f"{node.module}.{a.name}", node.lineno) for a in node.names)
        elif isinstance(node, ast.Import):
            found.extend((a.name, node.lineno) for a in node.names)
    return found


ALL = modules()


@pytest.mark.parametrize("name", sorted(ALL))
def test_module_is_small(name):
    lines = ALL[name].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{name} has {lines} lines"


@pytest.mark.parametrize("name", sorted(ALL))
def test_module_imports_only_from_its_layer_or_below(name):
    own = layer(name)
    for imported, line in imports(ALL[name]):
        top = imported.split(".")[0]
        if top == "kirigami_cli" and imported in ALL:
            assert layer(imported) == own or layer(imported) in ALLOWED[own], (
                f"{name}:{line} imports {imported} ({layer(imported)} is above {own})"
            )
        if top in OUTER_ONLY:
            assert own in OUTER_ONLY[top], f"{name}:{line} imports {top}"


def test_no_relative_imports():
    for name, path in ALL.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                assert node.level == 0, f"{name}:{node.lineno} uses a relative import"


def test_no_import_cycle():
    graph = {
        name: {m for m, _ in imports(path) if m in ALL and m != name} for name, path in ALL.items()
    }
    # a package imports its own modules through __init__ only by re-export: ignore parents
    for name in graph:
        graph[name] = {m for m in graph[name] if not name.startswith(m + ".")}
    assert find_cycles(graph) == []


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every import cycle a depth-first search meets, each as a closed path."""
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt) :] + [nxt])
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])
    return cycles


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycles(graph) == [["a", "b", "c", "a"]]


def test_the_layer_rules_catch_a_violation(tmp_path):
    """The checker itself: a numerics module importing click is caught."""
    bad = tmp_path / "bad.py"
    bad.write_text("import click\nfrom kirigami_cli.app.sources import load_source\n")
    found = [m for m, _ in imports(bad)]
    assert "click" in found and "kirigami_cli.app.sources" in found
    assert layer("kirigami_cli.app.sources") not in ALLOWED["mechanics"]
