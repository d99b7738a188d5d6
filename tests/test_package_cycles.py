"""No two modules inside a package of pyco import each other, even inside functions.

``tests/test_layers.py`` folds the imports onto the top-level units of ``pyco/``; this reads them
module by module within each package (the same ``ast`` reading), so that a cycle such as
``analysis/plots.py`` -> ``analysis/rootlocus.py`` -> ``analysis/plots.py`` is seen.
"""

from __future__ import annotations

import pytest
from test_layers import PYCO, _cycle, _imports, _module

PACKAGES = sorted(p.parent.name for p in PYCO.glob("*/__init__.py"))


def _unit(dotted: str) -> str:
    """The module or package a dotted name (``pyco.analysis.plots.plot_root_locus``) is or lies in."""
    parts = dotted.split(".")
    while parts:
        path = PYCO.parent.joinpath(*parts)
        if path.with_suffix(".py").is_file() or (path / "__init__.py").is_file():
            break
        parts.pop()
    return ".".join(parts)


def module_graph(package: str) -> dict[str, dict[str, list[str]]]:
    """Module of ``pyco.<package>`` -> the modules of the same package it imports -> where (``file:line``)."""
    inside = f"pyco.{package}"
    graph: dict[str, dict[str, list[str]]] = {}
    for path in sorted((PYCO / package).rglob("*.py")):
        src = _module(path)[0]
        for name, line in _imports(path):
            dst = _unit(name)
            if (dst == inside or dst.startswith(inside + ".")) and dst != src:
                graph.setdefault(src, {}).setdefault(dst, []).append(f"{path.relative_to(PYCO.parent)}:{line}")
    return graph


def test_the_module_graph_sees_imports_inside_functions_and_relative_ones():
    graph = module_graph("analysis")
    # rootlocus.py's ``from .loops import FeedbackLoop`` (module level), ``from .plots import ...`` (in a function)
    assert {"pyco.analysis.loops", "pyco.analysis.plots"} <= set(graph["pyco.analysis.rootlocus"])
    assert _unit("pyco.analysis.plots.plot_root_locus") == "pyco.analysis.plots"
    assert _unit("pyco.analysis") == "pyco.analysis"


EXPORT_CYCLE = pytest.mark.xfail(
    strict=True, reason="export: codegen -> modelica -> description -> codegen, issue 24's item of the export"
)


@pytest.mark.parametrize("package", [pytest.param(p, marks=EXPORT_CYCLE) if p == "export" else p for p in PACKAGES])
def test_no_two_modules_of_a_package_import_each_other(package):
    graph = module_graph(package)
    cycle = _cycle(graph)
    where = [f"{a} -> {b}: {graph[a][b][:3]}" for a, b in zip(cycle, cycle[1:], strict=False)] if cycle else []
    assert cycle is None, "import cycle " + " -> ".join(cycle) + "\n" + "\n".join(where)
