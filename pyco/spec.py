"""Typed option specs: the machinery below the scenario schema and the components.

A :class:`Table` is a dataclass whose fields carry a :class:`Spec` (type,
unit, bounds, description) made with :func:`key`; :func:`check_options` checks
a component's options against a table and names every problem.  The parts'
tables are declared in :mod:`pyco.components.options` and the scenario schema
(:mod:`pyco.scenario.schema`) collects them, so a default or a constraint has
one definition and the components need nothing from :mod:`pyco.scenario`.

Why dataclasses and a small validator rather than pydantic or msgspec: the
tables are flat, the checks are a handful of bounds and cross-key rules, and
the messages must follow the project's one-line format
(``FILE: [table] key: what was wrong, what is expected``); a hand-written
validator of 200 lines does that without a dependency that would itself need
its errors rewritten.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

#: marks a key that has no default
REQUIRED: Any = dataclasses.MISSING

#: every number in a scenario is at most this large in magnitude unless its key says otherwise
MAX_MAGNITUDE = 1e6
#: strings (names, paths) are at most this long
MAX_STRING = 1000
#: the finest tick a system may use (integer ticks of 1/N s)
MAX_TICKS_PER_SECOND = 10**7
#: the longest simulation: end_time * MAX_TICKS_PER_SECOND stays far below 2**53 (exact float ticks)
MAX_END_TIME = 1e6
#: integers such as a covariance window are at most this large
MAX_INT = 10**6


@dataclass(frozen=True)
class Spec:
    """Type and constraint of one key.

    ``kind``: ``float``, ``int``, ``bool``, ``choice``, ``str``, ``path``,
    ``numbers`` (a table name -> number), ``names`` (a table name -> string), ``mapping``
    (a table name -> string or number) or ``resolution`` ([width, height]).
    Bounds: ``lo``/``hi`` (inclusive unless ``lo_open``/``hi_open``).
    ``optional``: the key may be absent (default ``None``: "not set").
    """

    kind: str
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = ()
    optional: bool = False

    def expected(self) -> str:
        """What a value must be, in words."""
        return _EXPECTED.get(self.kind, _expected_number)(self)

    def check(self, value: Any) -> tuple[Any, str | None]:
        """``(converted value, None)`` or ``(None, problem)``."""
        return _CHECKS.get(self.kind, _check_number)(self, value)

    def bounds(self) -> tuple[float, float]:
        """``(lo, hi)`` of a number: the key's, else the magnitude limit of its kind."""
        hi = self.hi if self.hi is not None else (MAX_INT if self.kind == "int" else MAX_MAGNITUDE)
        return (self.lo if self.lo is not None else -hi), hi


# --------------------------------------------------------------------------- what a kind expects
def _expected_numbers(spec: Spec) -> str:
    bound = "" if spec.hi is None else f" of magnitude at most {_fmt(spec.hi)}"
    return f"a table of numbers{bound}, e.g. {{z0 = 10.0}}"


def _expected_number(spec: Spec) -> str:
    what = "an integer" if spec.kind == "int" else "a number"
    lo, hi = spec.bounds()
    left = f"> {_fmt(lo)}" if spec.lo_open else f">= {_fmt(lo)}"
    right = f"< {_fmt(hi)}" if spec.hi_open else f"<= {_fmt(hi)}"
    unit = f" {spec.unit}" if spec.unit and spec.unit != "1" else ""
    return f"{what} {left} and {right}{unit}"


_EXPECTED = {
    "bool": lambda spec: "true or false",
    "choice": lambda spec: "one of " + ", ".join(f'"{c}"' for c in spec.choices),
    "str": lambda spec: f"a string of at most {MAX_STRING} characters",
    "path": lambda spec: "the path of an existing file",
    "numbers": _expected_numbers,
    "names": lambda spec: 'a table of names, e.g. {theta = "e"}',
    "mapping": lambda spec: 'a table of names or numbers, e.g. {m = "mass", A = 0.04}',
    "resolution": lambda spec: "[width, height] in pixels, each 16 to 4096",
}


# --------------------------------------------------------------------------- the check of a kind
def _check_bool(spec: Spec, value: Any) -> tuple[Any, str | None]:
    return (value, None) if isinstance(value, bool) else (None, _got(value))


def _check_choice(spec: Spec, value: Any) -> tuple[Any, str | None]:
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)
    return (value, None) if isinstance(value, str) and value in spec.choices else (None, _got(value))


def _check_str(spec: Spec, value: Any) -> tuple[Any, str | None]:
    if not isinstance(value, str):
        return None, _got(value)
    if len(value) > MAX_STRING:
        return None, f"got a string of {len(value)} characters"
    if any(ord(ch) < 32 for ch in value):
        return None, "got a string with control characters"
    return value, None


def _check_each(value: Any, item: Spec) -> tuple[Any, str | None]:
    """A table whose every value passes ``item``: the converted table, or the first problem by its key."""
    if not isinstance(value, dict):
        return None, _got(value)
    out = {}
    for k, v in value.items():
        conv, problem = item.check(v)
        if problem:
            return None, f"{k}: {problem}"
        out[str(k)] = conv
    return out, None


def _check_numbers(spec: Spec, value: Any) -> tuple[Any, str | None]:
    return _check_each(value, Spec("float", "", lo=spec.lo, hi=spec.hi))  # each number within the key's bounds


def _check_names(spec: Spec, value: Any) -> tuple[Any, str | None]:
    return _check_each(value, Spec("str", ""))


def _check_mapping(spec: Spec, value: Any) -> tuple[Any, str | None]:
    """A table of names (strings) or numbers (within ``hi``)."""
    if not isinstance(value, dict):
        return None, _got(value)
    out: dict[str, str | float] = {}
    for k, v in value.items():
        item = Spec("str", "") if isinstance(v, str) else Spec("float", "", hi=spec.hi)
        conv, problem = item.check(v)
        if problem:
            return None, f"{k}: {problem}"
        out[str(k)] = conv
    return out, None


def _check_resolution(spec: Spec, value: Any) -> tuple[Any, str | None]:
    ok = (
        isinstance(value, list)
        and len(value) == 2
        and all(isinstance(v, int) and not isinstance(v, bool) and 16 <= v <= 4096 for v in value)
    )
    return (list(value), None) if ok else (None, _got(value))


def _check_int(spec: Spec, value: Any) -> tuple[Any, str | None]:
    if not isinstance(value, int) or isinstance(value, bool):
        return None, _got(value)
    return _within(spec, value, value)


def _check_number(spec: Spec, value: Any) -> tuple[Any, str | None]:
    """``float`` (and any kind not in ``_CHECKS``): a finite number within the bounds."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return None, _got(value)
    try:
        conv = float(value)
    except OverflowError:
        return None, "got an integer too large for a number"
    if not math.isfinite(conv):
        return None, f"got {value!r}"
    return _within(spec, value, conv)


def _within(spec: Spec, value: Any, conv: float) -> tuple[Any, str | None]:
    """``conv`` (the number ``value`` converted) if it is within the key's bounds, else the problem."""
    lo, hi = spec.bounds()
    if conv < lo or (spec.lo_open and conv == lo) or conv > hi or (spec.hi_open and conv == hi):
        return None, f"got {_short(value)}"
    return conv, None


_CHECKS = {
    "bool": _check_bool,
    "choice": _check_choice,
    "str": _check_str,
    "path": _check_str,
    "numbers": _check_numbers,
    "names": _check_names,
    "mapping": _check_mapping,
    "resolution": _check_resolution,
    "int": _check_int,
}


def _fmt(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:20] + "..." + f" ({len(text)} characters)"


def _got(value) -> str:
    kind = {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "an array",
        dict: "a table",
    }.get(type(value), type(value).__name__)
    if isinstance(value, (bool, int, float)) or (isinstance(value, str) and len(value) <= 40):
        return f"got {_short(value)}"
    return f"got {kind}"


def key(default, kind, doc, unit="", **spec):
    """A dataclass field with its :class:`Spec`; ``default=None`` makes the key optional."""
    s = Spec(kind, doc, unit, optional=default is None, **spec)
    if isinstance(default, (dict, list)):
        return field(default_factory=lambda: type(default)(default), metadata={"spec": s})
    return field(default=default, metadata={"spec": s})


class Table:
    """Base of the table classes: their specs, defaults and cross-key checks."""

    NAME: ClassVar[str] = ""
    DOC: ClassVar[str] = ""

    @classmethod
    def specs(cls) -> dict[str, Spec]:
        return {f.name: f.metadata["spec"] for f in dataclasses.fields(cls)}  # type: ignore[arg-type]

    @classmethod
    def default(cls, name: str):
        """The default of key ``name`` (``REQUIRED`` when it has none)."""
        f = {f.name: f for f in dataclasses.fields(cls)}[name]  # type: ignore[arg-type]
        if f.default is not dataclasses.MISSING:
            return f.default
        if f.default_factory is not dataclasses.MISSING:
            return f.default_factory()
        return REQUIRED

    def problems(self) -> list[tuple[str, str]]:
        """Cross-key problems as ``(key, message)``; each table adds its rules."""
        return []


# --- the tables ----------------------------------------------------------------------


def check_options(table: type[Table], owner: str, **values) -> None:
    """Check component options against a table's specs; raise ``ValueError`` naming every problem.

    ``None`` is accepted for optional keys.  Keys that are not in the table are not checked.
    """
    specs = table.specs()
    problems = []
    for name, value in values.items():
        spec = specs.get(name)
        if spec is None or (value is None and spec.optional):
            continue
        _, problem = spec.check(value)
        if problem:
            problems.append(f"{name}: {problem}, expected {spec.expected()}")
    if problems:
        raise ValueError(f"{owner}: " + "; ".join(problems))
