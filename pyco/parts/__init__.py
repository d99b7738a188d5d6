"""The parts of a system, one module each, and the registry that finds them.

A part module defines ``PART = PartSpec(...)`` (:class:`~pyco.parts.declare.PartSpec`): its
scenario table, its place in the data flow, its wiring, its events (and how a plot draws
them), its summary fields, final values and ``sweep.csv`` columns, its warnings, the codes
of its coded outputs and its plot panels.  The
registry (:func:`all_parts`) finds the modules in three places, and nothing else names them:

* the modules of this package (the built-in parts: ``observer``, ``controller``,
  ``horizontal``, ``covariance``, ``adaptive``, ``detector``, ``supervisor``,
  ``estimators``, ``envelope``), found by scanning it;
* the entry points of the group ``pyco.parts`` of the installed distributions (a package
  declares ``[project.entry-points."pyco.parts"] my_part = "mypkg.my_part"`` in its
  ``pyproject.toml``);
* the modules named in the environment variable ``PYCO_PARTS`` (comma-separated, importable
  from ``sys.path``): a part tried out without a package.

The parts are sorted by their ``order``.  Two parts of one name, a part named like a table of
pyco's own (``run``, ``plant``, ``sweep``), a ``needs`` that names no part or a part wired
later, or a module that cannot be imported are errors (:class:`~pyco.errors.PycoError`, one
line naming the module).  ``docs/adding-a-part.md`` walks through adding a part.
"""

from __future__ import annotations

import functools
import importlib
import os
import pkgutil
from importlib import metadata

from ..errors import PycoError, printable
from .board import Board, Link, stream_seed
from .declare import (
    FIELD_KINDS,
    VALID,
    Codes,
    FinalValue,
    FmuSlot,
    PartSpec,
    Summary,
    SummaryField,
    TitleSetting,
    never_valid,
)

#: the entry-point group of the parts of other distributions
ENTRY_POINTS = "pyco.parts"
#: the environment variable naming part modules to load beside them
ENV = "PYCO_PARTS"
#: tables that are pyco's own (not parts)
RESERVED = ("run", "plant", "sweep")
#: modules of this package that are not parts
_MACHINERY = ("board", "declare")

__all__ = [
    "ENTRY_POINTS",
    "ENV",
    "FIELD_KINDS",
    "VALID",
    "Board",
    "FmuSlot",
    "Codes",
    "FinalValue",
    "Link",
    "PartSpec",
    "Summary",
    "SummaryField",
    "TitleSetting",
    "all_parts",
    "builtin_parts",
    "never_valid",
    "part",
    "stream_seed",
]


class PartError(PycoError):
    """A part module that cannot be used (not importable, no PART, clashing with another)."""


def _spec_of(obj, where: str) -> PartSpec:
    """The PartSpec of a loaded module (its ``PART``) or entry point (a module or a PartSpec)."""
    spec = obj if isinstance(obj, PartSpec) else getattr(obj, "PART", None)
    if not isinstance(spec, PartSpec):
        raise PartError(f"{where}: defines no PART = PartSpec(...), expected a part module (docs/adding-a-part.md)")
    return spec


def _import(name: str, where: str):
    try:
        return importlib.import_module(name)
    except PartError:
        raise
    except Exception as exc:  # a broken plugin is named, not a traceback
        raise PartError(
            f"{where}: cannot import {printable(name)} ({type(exc).__name__}: {printable(str(exc))})"
        ) from None


def _builtin() -> list[tuple[PartSpec, str]]:
    found = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_") or info.name in _MACHINERY:
            continue
        name = f"{__name__}.{info.name}"
        found.append((_spec_of(_import(name, name), name), name))
    return found


def _plugins() -> list[tuple[PartSpec, str]]:
    found = []
    for ep in sorted(metadata.entry_points(group=ENTRY_POINTS), key=lambda e: e.name):
        where = f"entry point {ENTRY_POINTS} {ep.name} = {ep.value}"
        try:
            obj = ep.load()
        except Exception as exc:
            raise PartError(f"{where}: cannot import it ({type(exc).__name__}: {printable(str(exc))})") from None
        found.append((_spec_of(obj, where), where))
    for name in (n.strip() for n in os.environ.get(ENV, "").split(",")):
        if name:
            where = f"{ENV}: {name}"
            found.append((_spec_of(_import(name, where), where), where))
    return found


def _check(found: list[tuple[PartSpec, str]]) -> None:
    seen: dict[str, str] = {}
    for spec, where in found:
        if spec.name in RESERVED:
            raise PartError(f"{where}: part {spec.name!r}: the name of a table of pyco's own, expected another name")
        if spec.name in seen and seen[spec.name] != where:
            raise PartError(f"{where}: part {spec.name!r} is already defined by {seen[spec.name]}")
        seen[spec.name] = where
    order = {spec.name: spec.order for spec, _ in found}
    for spec, where in found:
        for need in spec.needs:
            if need not in order:
                raise PartError(f"{where}: part {spec.name!r} needs [{need}], which no part defines")
            if order[need] >= spec.order:
                raise PartError(
                    f"{where}: part {spec.name!r} (order {spec.order:g}) needs [{need}] "
                    f"(order {order[need]:g}), expected a larger order than the part it needs"
                )


@functools.cache
def all_parts() -> tuple[PartSpec, ...]:
    """Every part: the built-in ones, the entry points' and ``PYCO_PARTS``'s, by ``order``."""
    found = _builtin() + _plugins()
    unique = list({id(spec): (spec, where) for spec, where in found}.values())  # a module named twice
    _check(unique)
    return tuple(sorted((spec for spec, _ in unique), key=lambda s: s.order))


@functools.cache
def builtin_parts() -> tuple[PartSpec, ...]:
    """The parts of this package only, by ``order``: what ``docs/scenarios.md`` documents (an
    installed plugin or ``PYCO_PARTS`` does not change the repository's documentation)."""
    found = _builtin()
    _check(found)
    return tuple(sorted((spec for spec, _ in found), key=lambda s: s.order))


def part(name: str) -> PartSpec:
    """The part of table ``name`` (``KeyError`` if none)."""
    for spec in all_parts():
        if spec.name == name:
            return spec
    raise KeyError(name)
