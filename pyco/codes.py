"""The legend of the coded columns of ``timeseries.csv``: what each number of a code means.

Every value of ``timeseries.csv`` is a float, so a state (the supervisor's phase) or a flag
(a detection, a valid estimate) is a number.  Each part declares the codes of its coded
outputs (:attr:`pyco.parts.PartSpec.codes`, :class:`pyco.parts.Codes`); this module collects
them.  :func:`legend` gives, for the columns of a result that hold codes, the meaning of each
code; :meth:`pyco.results.Result.summary` writes it as ``codes`` into ``summary.json`` and
:func:`markdown_lines` into ``docs/scenarios.md``.
"""

from __future__ import annotations

from .parts import Codes, all_parts


def declared(parts=None) -> list[Codes]:
    """The codes the parts declare (every part by default), in the order of the parts, each once."""
    out: list[Codes] = []
    for p in all_parts() if parts is None else parts:
        out += [c for c in p.codes if c not in out]
    return out


def legend(columns) -> dict[str, dict[str, str]]:
    """``{column: {code: meaning}}`` for the columns of ``columns`` that hold codes."""
    codes = declared()
    out = {}
    for column in columns:
        first = next((c for c in codes if c.matches(column)), None)
        if first is not None:
            out[column] = first.legend()
    return out


def markdown_lines(parts=None) -> list[str]:
    """The legend of the codes of ``parts`` (default: every part) as Markdown bullet lines."""
    lines = []
    for c in declared(parts):
        ends = f"`_{c.name}` or `.{c.name}`" if c.suffix else f"`.{c.name}`"
        where = f"`{c.name}` and every column ending in {ends}"
        meanings = ", ".join(f"{code} {meaning}" for code, meaning in c.legend().items())
        lines.append(f"  * {where}: {c.doc + ', ' if c.doc else ''}{meanings};")
    if lines:
        lines[-1] = lines[-1][:-1] + "."
    return lines
