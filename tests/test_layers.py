"""The structure of the package: layers that only look down, and small functions where it matters.

The imports are read from the source with ``ast`` (module level, inside
functions and under ``TYPE_CHECKING`` alike) and folded onto the top-level
packages and modules of ``pyco/``; that graph must have no cycle.  Function
size and cyclomatic complexity come from radon.
"""

import ast
from pathlib import Path

PYCO = Path(__file__).resolve().parent.parent / "pyco"
#: where the size and complexity bars hold
SMALL = ["master", "recorder.py", "scenario", "components", "reproduce"]
MAX_LINES, MAX_CC = 60, 15


def _module(path: Path) -> tuple[str, str]:
    """``(dotted module, dotted package)`` of a file of pyco."""
    parts = list(path.relative_to(PYCO.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
        return ".".join(parts), ".".join(parts)
    return ".".join(parts), ".".join(parts[:-1])


def _imports(path: Path):
    """Every ``pyco.*`` module a file imports, with the line."""
    _, package = _module(path)
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            names = [mod] if node.module else [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            if name == "pyco" or name.startswith("pyco."):
                yield name, node.lineno


def _top(dotted: str) -> str | None:
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 else None


def import_graph() -> dict[str, dict[str, list[str]]]:
    """Top-level unit -> units it imports -> where (``file:line``)."""
    graph: dict[str, dict[str, list[str]]] = {}
    for path in sorted(PYCO.rglob("*.py")):
        src = _top(_module(path)[0])
        if src is None:
            continue
        for name, line in _imports(path):
            dst = _top(name)
            if dst and dst != src:
                graph.setdefault(src, {}).setdefault(dst, []).append(f"{path.relative_to(PYCO.parent)}:{line}")
    return graph


def _cycle(graph) -> list[str] | None:
    """One cycle of the graph, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, {})):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_import_graph_finds_a_cycle_when_there_is_one():
    assert _cycle({"a": {"b": []}, "b": {"c": []}, "c": {"a": []}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b": []}, "b": {}}) is None
    # the parser sees imports inside functions and relative ones
    graph = import_graph()
    assert "scenario" in graph["sweep"] and "components" in graph["master"]


def test_no_two_top_level_modules_of_pyco_import_each_other_even_inside_functions():
    graph = import_graph()
    cycle = _cycle(graph)
    where = [f"{a} -> {b}: {graph[a][b][:3]}" for a, b in zip(cycle, cycle[1:], strict=False)] if cycle else []
    assert cycle is None, "import cycle " + " -> ".join(cycle) + "\n" + "\n".join(where)


def test_the_components_import_nothing_from_the_scenarios():
    bad = []
    for path in sorted((PYCO / "components").rglob("*.py")):
        bad += [f"{path.name}:{line} {name}" for name, line in _imports(path) if name.startswith("pyco.scenario")]
    assert bad == []


def _blocks():
    from radon import complexity as radon  # declared in the test extra: missing, the test fails

    for where in SMALL:
        paths = [PYCO / where] if where.endswith(".py") else sorted((PYCO / where).rglob("*.py"))
        for path in paths:
            for block in radon.cc_visit(path.read_text(encoding="utf-8")):  # functions and methods
                yield path, block


def test_no_long_or_complex_function_in_the_master_recorder_scenarios_components_and_reproduce():
    seen, bad = 0, []
    for path, b in _blocks():
        if type(b).__name__ == "Class":
            continue
        seen += 1
        lines = b.endline - b.lineno + 1
        if lines > MAX_LINES or b.complexity > MAX_CC:
            bad.append(f"{path.relative_to(PYCO.parent)}:{b.lineno} {b.fullname}: {lines} lines, CC {b.complexity}")
    assert seen > 100  # radon read the files
    assert bad == [], f"over {MAX_LINES} lines or CC {MAX_CC}:\n" + "\n".join(bad)


def test_no_private_attribute_of_fmpy_is_used():
    # FMPy's public API serves: FmuSession.function reads the typed C functions from the loaded library (``dll``)
    bad = []
    for path in sorted(PYCO.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and node.attr in ("_functions", "_call"):
                bad.append(f"{path.relative_to(PYCO.parent)}:{node.lineno} .{node.attr}")
    assert bad == []


def test_the_python_gravity_is_the_plants():
    from pyco.constants import G
    from pyco.fmu import read_description
    from pyco.paths import fmu_path

    for model in ("VerticalQuadrotor", "PlanarQuadrotor", "VelocityQuadrotor"):
        g = next(v for v in read_description(fmu_path(model, 2)).modelVariables if v.name == "g")
        assert float(g.start) == G, model
    literal = [
        p.name for p in PYCO.rglob("*.py") if "9.81" in p.read_text(encoding="utf-8") and p.name != "constants.py"
    ]
    assert literal == []
