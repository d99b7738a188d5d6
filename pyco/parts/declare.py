"""The declaration of a part: :class:`PartSpec`, and what it contributes to a run's summary.

A part is one module that defines ``PART = PartSpec(...)``: its scenario table, where it
sits in the data flow, how it is wired, the events it emits, the summary fields and
``sweep.csv`` columns it contributes (:class:`Summary`, the final values of its main
signals: :class:`FinalValue`), the warnings of a run it can tell, the meaning of its coded
outputs (:class:`Codes`) and the plot panels it draws.  :mod:`pyco.parts` finds the modules (the package
itself, the ``pyco.parts`` entry points, ``PYCO_PARTS``); the schema, the wiring, the
results, the plots, the sweeps and the CLI read the declarations.  ``docs/adding-a-part.md``
walks through a new one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..events import Event
from ..panels import Panel
from ..spec import Table

#: the kinds of a summary field: a number (or null), true/false (or null), an object with a
#: ``message`` (shown as its message in ``sweep.csv``), or any other JSON value (not a column)
FIELD_KINDS = ("number", "bool", "message", "value")


@dataclass(frozen=True)
class SummaryField:
    """One field a part writes into ``summary.json``.

    ``unit_of``: the signal whose unit a number has (``"time"``, a main signal such as ``"z"``
    or ``"gain"``; read from the run's ``units``, so a gain in m/s or m is labelled as the run's).
    ``column``: it is also a column of ``sweep.csv`` (a ``number`` column can be a
    ``[sweep] fit`` axis; its unit goes beside ``sweep.csv``).  ``stop_reason``: a run that
    stops for this reason always has this field (a sweep's resume checks it).
    """

    name: str
    doc: str
    kind: str = "number"
    unit_of: str = ""
    column: bool = True
    stop_reason: str | None = None

    def __post_init__(self):
        if self.kind not in FIELD_KINDS:
            raise ValueError(f"summary field {self.name}: kind {self.kind!r}, expected one of {', '.join(FIELD_KINDS)}")
        if self.column and self.kind == "value":
            raise ValueError(f"summary field {self.name}: a column of sweep.csv is a number, bool or message")


@dataclass(frozen=True)
class Summary:
    """A part's contribution to a run's summary.

    ``compute(result, summary)`` returns the fields to add (it sees the summary built so
    far, e.g. ``end_time``); it is called for every run, so it returns ``{}`` when the
    run has nothing of it (no such event, the part absent).  The contributions are
    added in the order of ``rank`` (pyco's own fields: ``stop_reason``, ``end_time``,
    ``error`` at 0, the final values at 30, ``warnings`` and what follows at 100); the
    built-in parts use 20 to 70, a new part's default of 80 puts its fields after
    theirs.  ``lines(summary)`` gives the lines ``pyco run`` prints for it;
    ``title(result, summary)`` the text it adds to the last line of a plot's title (``""``:
    none; the detector's height and gain there).
    """

    compute: Callable[[Any, dict], dict]
    fields: tuple[SummaryField, ...] = ()
    rank: float = 80.0
    lines: Callable[[dict], list[str]] | None = None
    title: Callable[[Any, dict], str] | None = None


@dataclass(frozen=True)
class FinalValue:
    """The last value of a main signal, a field of ``summary.json`` (``final_gain``).

    Declared by whoever provides the main signal ``signal`` (the controller its ``gain`` and
    ``thrust``, the covariance its ``cov``; the plant's own in :data:`pyco.results.PLANT_FINALS`);
    written when the result has that signal.  ``rank`` orders the final values among
    themselves (the plant's height 10, vz 20, the gain 30, the covariance 40, the thrust 50,
    theta_z 60, x 70, vx 80); ``column``: also a column of ``sweep.csv`` (a number, with the
    signal's unit beside it); ``printed``: in the ``final:`` line of ``pyco run``, as
    ``name without final_ = value``.
    """

    signal: str
    name: str
    doc: str
    rank: float = 100.0
    column: bool = False
    printed: bool = False

    def field(self) -> SummaryField:
        """The summary field it is (a number in the unit of its signal)."""
        return SummaryField(self.name, self.doc, unit_of=self.signal, column=self.column)


@dataclass(frozen=True)
class Codes:
    """What each number of a coded column of ``timeseries.csv`` means (a state, a flag).

    A column holds these codes when the last part of its name is ``name`` (``phase``,
    ``supervisor.phase``) or, with ``suffix``, ends in ``_<name>`` (``flow_valid``,
    ``z_hat_thrust_valid`` for ``valid``).  ``meanings``: code -> what it means; ``doc``: what
    the column holds, for ``docs/scenarios.md``.  :mod:`pyco.codes` collects the parts'
    declarations into ``summary.json`` (``codes``) and the documentation; the first part
    (by order) whose declaration matches a column explains it.
    """

    name: str
    meanings: Mapping[int, str]
    doc: str = ""
    suffix: bool = True

    def matches(self, column: str) -> bool:
        last = column.rsplit(".", 1)[-1]
        return last == self.name or (self.suffix and last.endswith(f"_{self.name}"))

    def legend(self) -> dict[str, str]:
        """``{code: meaning}`` with the codes as strings (as ``summary.json`` has them)."""
        return {str(code): meaning for code, meaning in sorted(self.meanings.items())}


#: a flag of a valid estimate (the camera's flow, the thrust-based height): the built-in parts' legend
VALID = Codes(
    "valid",
    {0: "no valid estimate at this sample (the value is not to be used)", 1: "a valid estimate"},
)


def never_valid(signal: str, message: str) -> Callable[[Any], list[str]]:
    """A warning (:attr:`PartSpec.warnings`): ``message`` when the result's main ``signal`` never exceeds 0.5."""

    def warn(result) -> list[str]:
        if signal not in result.main:
            return []
        if any(np.any(chunk > 0.5) for chunk in result.chunks(signal)):
            return []
        return [message]

    warn.__doc__ = f"{message} (from {signal})"
    return warn


@dataclass(frozen=True)
class TitleSetting:
    """A setting a plot's title shows: ``result.settings[key]`` (when the run has it) formatted
    by ``text``, a format string (``"K = {:g}"``) or a function of the result giving one; the
    title lists them by ``rank``."""

    key: str
    text: str | Callable[[Any], str]
    rank: float = 50.0

    def format(self, result) -> str | None:
        value = result.settings.get(self.key)
        if value is None:
            return None
        text = self.text(result) if callable(self.text) else self.text
        return text.format(value)


@dataclass(frozen=True)
class FmuSlot:
    """A component of a part that a user's FMU can replace (``PartSpec.fmu_slots``).

    ``prefix``: the table's keys are ``<prefix>fmu``, ``<prefix>fmu_variables``,
    ``<prefix>fmu_parameters`` (a table of several components: ``[estimators] thrust_fmu``).
    ``adapter``: ``adapter(replaced)`` gives the
    :class:`~pyco.components.fmu_part.FmuAdapter` that turns the FMU's outputs into the events
    and stop requests of the Python part (a part that reports none needs none).  ``check``:
    ``check(board)`` raises a one-line :class:`~pyco.errors.ScenarioError` for a scenario whose
    component cannot be replaced (e.g. the camera observer).
    """

    component: str
    prefix: str = ""
    adapter: Callable[[Any], Any] | None = None
    check: Callable[[Any], None] | None = None

    def key(self, name: str = "fmu") -> str:
        """The table key ``name`` of this slot (``fmu``, ``fmu_variables``, ``fmu_parameters``)."""
        return f"{self.prefix}{name}"


@dataclass(frozen=True)
class PartSpec:
    """A part of a system, declared in its own module as ``PART = PartSpec(...)``.

    Attributes
    ----------
    name : str
        The name of its scenario table (``[detector]``); the part is in a system when the
        scenario has the table (or always, with ``always``).
    table : type[Table]
        The table's keys with their specs (:mod:`pyco.spec`); the schema collects it,
        validates it and documents it in ``docs/scenarios.md``.
    order : float
        Where the part is wired in the data flow: after every part of a smaller order
        (observer 10, controller 20, horizontal 30, covariance 40, adaptive 50, detector 60,
        supervisor 70, estimators 80, envelope 90).  A part that reads a signal another part
        provides (:meth:`~pyco.parts.board.Board.signal`) or connects to its outputs comes
        after it; the order of the components and main signals, and so of the columns of
        ``timeseries.csv``, follows it.
    wire : callable
        ``wire(board)`` adds the part's components, connections, main signals and settings
        to the :class:`~pyco.parts.board.Board`; a ``ValueError`` it raises (a component's
        own check) becomes ``FILE: [name] message``.
    needs : tuple of str
        Tables this one needs (``[adaptive]`` needs ``[covariance]``); each has a smaller order.
    required, always : bool
        The table must be in every scenario / the part is wired with its defaults when the
        table is absent.
    events : tuple of Event
        The kinds of event its components emit (:class:`pyco.events.Event`; how a plot draws
        them is theirs: :class:`pyco.events.EventLine`).
    summary : tuple of Summary
        What it adds to ``summary.json``, ``sweep.csv``, the printout of ``pyco run`` and the
        title of a plot.
    finals : tuple of FinalValue
        The final values of the main signals it provides (``final_gain``).
    warnings : tuple of callables
        ``warning(result)`` returns the conditions, in words, that make a run meaningless or
        suspect as far as the part can tell (``[]``: none, also when the part is absent);
        :meth:`pyco.results.Result.warnings` collects them in the order of the parts.
    codes : tuple of Codes
        The meaning of the numbers of its coded outputs (a phase, a flag).
    panels : tuple of Panel
        The plot panels it draws (:class:`pyco.panels.Panel`; a result draws those it has the
        signals of).  A panel of the name of an earlier part's (or of the plant's ``height``)
        adds its lines and reference lines to that panel (:func:`pyco.plots.declared_panels`).
    title : tuple of TitleSetting
        The settings it puts into a plot's title (the controller's gain and set point).
    fmu_component : str or None
        The component that ``fmu = "my_part.fmu"`` in its table replaces by a user's FMU
        (the table then has the keys ``fmu``, ``fmu_variables``, ``fmu_parameters``).
    fmu_slots : tuple of FmuSlot
        The components a user's FMU can replace, with the adapter of their events and stops
        (:class:`FmuSlot`; ``fmu_component`` is the slot of one component without adapter).
    """

    name: str
    table: type[Table]
    order: float
    wire: Callable[[Any], None]
    needs: tuple[str, ...] = ()
    required: bool = False
    always: bool = False
    events: tuple[Event, ...] = ()
    summary: tuple[Summary, ...] = ()
    finals: tuple[FinalValue, ...] = ()
    warnings: tuple[Callable[[Any], list[str]], ...] = ()
    codes: tuple[Codes, ...] = ()
    panels: tuple[Panel, ...] = ()
    fmu_component: str | None = None
    title: tuple[TitleSetting, ...] = ()
    fmu_slots: tuple[FmuSlot, ...] = ()

    def __post_init__(self):
        if not self.name.isidentifier():
            raise ValueError(f"part {self.name!r}: expected an identifier (the name of its table)")
        if self.name != self.table.NAME:
            raise ValueError(f"part {self.name}: its table's NAME is {self.table.NAME!r}, expected {self.name!r}")
        for kind in self.events:
            if not isinstance(kind, Event):
                raise ValueError(f"part {self.name}: event {kind!r} is not a pyco.events.Event")

        for code in self.codes:
            if not isinstance(code, Codes):
                raise ValueError(f"part {self.name}: codes {code!r} is not a pyco.parts.Codes")

    @property
    def all_fmu_slots(self) -> tuple[FmuSlot, ...]:
        """Every component of the part a user's FMU can replace (``fmu_component`` first)."""
        return ((FmuSlot(self.fmu_component),) if self.fmu_component else ()) + self.fmu_slots

    @property
    def fields(self) -> tuple[SummaryField, ...]:
        """Every summary field of the part (its final values' are :attr:`finals`), in the order of its declarations."""
        return tuple(f for s in self.summary for f in s.fields)
