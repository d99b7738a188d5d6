"""Plot panels declared as data: what a panel of :meth:`pyco.results.Result.plot` shows.

A part declares the panels it provides as :class:`Panel` values, each holding
:class:`Line` values; :func:`resolve` turns a list of declarations into what a
given result can fill (:class:`Shown`), in the declared ``order``.  Nothing here
draws, and nothing here imports matplotlib or the rest of pyco: a part module
imports this one and declares, :mod:`pyco.plots` resolves and draws.

Every field that depends on the run is either a plain value or a function of the
result (``Callable[[Result], ...]``), so a declaration stays a constant of its
module:

- :attr:`Line.label`, :attr:`Panel.quantity`: text, or a function of the result
  returning text (the legend of the gain-based height names its calibration);
- :attr:`Line.valid`: a function of the result returning a boolean array, where
  the line is drawn (elsewhere its values are NaN: an estimate is shown only
  where it is valid);
- :attr:`Line.when`, :attr:`Panel.when`: a function of the result returning
  whether the line or the panel is drawn at all.  A line is drawn only if the
  result has its signal (then ``when`` adds a condition); a panel only if it has
  at least one line to draw (then ``when`` adds one);
- :attr:`Panel.hlines`: horizontal reference lines (:class:`HLine`, e.g. the
  detector's threshold from the run's settings);
- :attr:`Panel.ylim`: a function of the result returning the y limits, or None
  to let matplotlib choose.

Example
-------
>>> import numpy as np
>>> from pyco.panels import Line, Panel, resolve
>>> class Run(dict):  # anything with ``in``, ``[]`` and ``unit`` will do
...     time = np.array([0.0, 1.0])
...     def unit(self, name): return {"z": "m"}.get(name, "")
>>> run = Run(z=np.array([2.0, 1.0]))
>>> height = Panel("height", "height z", (Line("z", "true height", {"color": "k"}), Line("vz", "not recorded")))
>>> [(s.name, s.ylabel, [ln.label for ln in s.lines]) for s in resolve([height], run)]
[('height', 'height z [m]', ['true height'])]
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["HLine", "Line", "Panel", "Shown", "ShownLine", "axis_label", "resolve", "select"]

#: a result, as the rules see it (``name in result``, ``result[name]``, ``result.unit(name)``,
#: ``result.time``, ``result.settings``, ``result.events``)
Result = Any
#: text, or the text of a result
Text = str | Callable[[Result], str]


def _text(value: Text, result: Result) -> str:
    return value(result) if callable(value) else value


@dataclass(frozen=True)
class Line:
    """One curve of a panel: a signal over time.

    Parameters
    ----------
    signal : str
        A name the result resolves (short ``"z"``, full ``"plant.z"`` or an alias).
    label : str or callable(result) -> str
        Its legend entry.
    style : mapping
        Keyword arguments of :meth:`matplotlib.axes.Axes.plot` (``color``, ``lw``, ``ls``, ...).
    valid : callable(result) -> bool array, optional
        Where the line is drawn (its values elsewhere are NaN); None: everywhere.
    when : callable(result) -> bool, optional
        Drawn only if this holds (beside the result having ``signal``).
    """

    signal: str
    label: Text
    style: Mapping[str, Any] = field(default_factory=dict)
    valid: Callable[[Result], np.ndarray] | None = None
    when: Callable[[Result], bool] | None = None


@dataclass(frozen=True)
class HLine:
    """A horizontal reference line: ``value(result)`` (None: not drawn), its label and style."""

    value: Callable[[Result], float | None]
    label: Text
    style: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Panel:
    """One panel (one axes) of a result's plot.

    Parameters
    ----------
    name : str
        Its identifier (``Result.plot(panels=["height", "gain"])`` picks panels by it).
    quantity : str or callable(result) -> str
        The y axis' quantity; :func:`axis_label` appends the unit of ``unit_of``.
    lines : sequence of Line
        Its curves, in drawing order.
    order : float
        Panels are drawn top to bottom by increasing order (ties: in declaration order).
    when : callable(result) -> bool, optional
        Drawn only if this holds (beside having at least one line to draw).
    unit_of : str, optional
        The signal whose unit labels the axis (default: the first line's); ``""``: no unit.
    hlines : sequence of HLine
    ylim : callable(result) -> (low, high) or None, optional
    """

    name: str
    quantity: Text
    lines: Sequence[Line]
    order: float = 0.0
    when: Callable[[Result], bool] | None = None
    unit_of: str | None = None
    hlines: Sequence[HLine] = ()
    ylim: Callable[[Result], tuple[float, float] | None] | None = None


@dataclass
class ShownLine:
    """A line as drawn for one result: its signal, legend, style and values (NaN where not valid)."""

    signal: str
    label: str
    style: dict
    y: np.ndarray


@dataclass
class Shown:
    """A panel as drawn for one result: its name, y label, lines, reference lines and y limits."""

    name: str
    ylabel: str
    lines: list[ShownLine]
    hlines: list[tuple[float, str, dict]]
    ylim: tuple[float, float] | None
    panel: Panel


def axis_label(result: Result, signal: str, quantity: str) -> str:
    """``"quantity [unit]"`` with the unit of ``signal`` (the quantity alone for no unit or ``"1"``)."""
    unit = result.unit(signal) if signal else ""
    return f"{quantity} [{unit}]" if unit and unit != "1" else quantity


def _line(line: Line, result: Result) -> ShownLine | None:
    if line.signal not in result or (line.when is not None and not line.when(result)):
        return None
    y = np.array(result[line.signal], dtype=float)
    if line.valid is not None:
        y = np.where(line.valid(result), y, np.nan)
    return ShownLine(line.signal, _text(line.label, result), dict(line.style), y)


def _shown(panel: Panel, result: Result) -> Shown | None:
    lines = [s for s in (_line(ln, result) for ln in panel.lines) if s is not None]
    if not lines or (panel.when is not None and not panel.when(result)):
        return None
    unit_of = panel.unit_of if panel.unit_of is not None else panel.lines[0].signal
    hlines = []
    for h in panel.hlines:
        value = h.value(result)
        if value is not None:
            hlines.append((float(value), _text(h.label, result), dict(h.style)))
    return Shown(
        panel.name,
        axis_label(result, unit_of, _text(panel.quantity, result)),
        lines,
        hlines,
        panel.ylim(result) if panel.ylim is not None else None,
        panel,
    )


def resolve(panels: Sequence[Panel], result: Result) -> list[Shown]:
    """The panels of ``panels`` that ``result`` can fill, by increasing :attr:`Panel.order`."""
    ordered = sorted(enumerate(panels), key=lambda ip: (ip[1].order, ip[0]))
    shown = (_shown(p, result) for _, p in ordered)
    return [s for s in shown if s is not None]


def select(shown: Sequence[Shown], names: Sequence[str]) -> list[Shown]:
    """The panels named ``names``, in that order; a ValueError names one the result cannot fill."""
    by_name = {s.name: s for s in shown}
    missing = [n for n in names if n not in by_name]
    if missing:
        raise ValueError(
            f"no panel {', '.join(map(repr, missing))} for this result; it has {', '.join(by_name) or 'none'}"
        )
    return [by_name[n] for n in names]
