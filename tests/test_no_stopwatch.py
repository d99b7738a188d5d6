"""No test asserts a wall-clock bound under 10 s: speed is what ``pyco bench`` reports, as ratios.

Every test file is parsed; a value measured with ``time.monotonic``, ``time.perf_counter`` or
``time.time`` (directly, or through a name assigned from such a difference, or an attribute such
as ``r.elapsed``) may be compared in an assert only with a bound of at least 10 s.
"""

from __future__ import annotations

import ast
from pathlib import Path

CLOCKS = {"monotonic", "perf_counter", "time"}
LIMIT = 10.0


def _reads_clock(node) -> bool:
    return any(
        isinstance(n, ast.Call)
        and isinstance(n.func, ast.Attribute)
        and n.func.attr in CLOCKS
        and isinstance(n.func.value, ast.Name)
        and n.func.value.id == "time"
        for n in ast.walk(node)
    )


def _timed_names(tree) -> set[str]:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.BinOp) and _reads_clock(node.value):
            for target in node.targets:
                if isinstance(target, ast.Name):
                    names.add(target.id)
                elif isinstance(target, ast.Attribute):
                    names.add(target.attr)
        derived = isinstance(node, ast.Assign) and isinstance(node.value, ast.BinOp)  # per_step = (...) / n
        if derived and any(isinstance(n, ast.Name) and n.id in names for n in ast.walk(node.value)):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return names


def _measured(node, names) -> bool:
    if isinstance(node, ast.BinOp):
        return _reads_clock(node) or _measured(node.left, names) or _measured(node.right, names)
    if isinstance(node, ast.Name):
        return node.id in names
    if isinstance(node, ast.Attribute):
        return node.attr in names
    return False


def stopwatch_asserts(source: str) -> list[int]:
    """Line numbers of asserts that bound a measured wall-clock time by less than ``LIMIT`` seconds."""
    tree = ast.parse(source)
    names = _timed_names(tree)
    lines = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Assert):
            continue
        for cmp in (n for n in ast.walk(node.test) if isinstance(n, ast.Compare)):
            parts = [cmp.left, *cmp.comparators]
            for (left, right), op in zip(zip(parts, parts[1:], strict=False), cmp.ops, strict=True):
                if isinstance(op, (ast.Lt, ast.LtE)) and _measured(left, names):
                    bound = right
                elif isinstance(op, (ast.Gt, ast.GtE)) and _measured(right, names):
                    bound = left
                else:
                    continue
                if isinstance(bound, ast.Constant) and isinstance(bound.value, (int, float)) and bound.value < LIMIT:
                    lines.append(node.lineno)
    return lines


def _sample(start: str, check: str, bound) -> str:
    """A test body measuring with ``start`` and asserting ``check`` below ``bound`` (made here, not written out)."""
    return f"import time\nt0 = {start}\n{check} < {bound}\n"


def test_the_checker_finds_a_stopwatch():
    elapsed = "el = time.monotonic() - t0\nassert el"
    assert stopwatch_asserts(_sample("time.monotonic()", elapsed, 2.0)) == [4]
    assert stopwatch_asserts(_sample("time.perf_counter()", "assert time.perf_counter() - t0", 5)) == [3]
    assert stopwatch_asserts(_sample("time.monotonic()", elapsed, 30)) == []


def test_no_test_asserts_a_wall_clock_bound_under_10_s():
    found = {
        p.name: stopwatch_asserts(p.read_text(encoding="utf-8"))
        for p in sorted(Path(__file__).parent.glob("test_*.py"))
    }
    assert not {k: v for k, v in found.items() if v}
