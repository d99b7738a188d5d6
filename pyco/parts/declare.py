"""The declaration of a part: :class:`PartSpec`, and what it contributes to a run's summary.

A part is one module that defines ``PART = PartSpec(...)``: its scenario table, where it
sits in the data flow, how it is wired, the events it emits, the summary fields and
``sweep.csv`` columns it contributes and the plot panels it draws.  :mod:`pyco.parts` finds the modules (the package
itself, the ``pyco.parts`` entry points, ``PYCO_PARTS``); the schema, the wiring, the
results, the plots, the sweeps and the CLI read the declarations.  ``docs/adding-a-part.md``
walks through a new one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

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
    theirs.  ``lines(summary)`` gives the lines ``pyco run`` prints for it.
    """

    compute: Callable[[Any, dict], dict]
    fields: tuple[SummaryField, ...] = ()
    rank: float = 80.0
    lines: Callable[[dict], list[str]] | None = None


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
        The kinds of event its components emit (:class:`pyco.events.Event`).
    summary : tuple of Summary
        What it adds to ``summary.json``, ``sweep.csv`` and the printout of ``pyco run``.
    panels : tuple of Panel
        The plot panels it draws (:class:`pyco.panels.Panel`; a result draws those it has the
        signals of).  A panel of the name of an earlier part's (or of the plant's ``height``)
        adds its lines and reference lines to that panel (:func:`pyco.plots.declared_panels`).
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
    panels: tuple[Panel, ...] = ()
    fmu_component: str | None = None
    fmu_slots: tuple[FmuSlot, ...] = ()

    def __post_init__(self):
        if not self.name.isidentifier():
            raise ValueError(f"part {self.name!r}: expected an identifier (the name of its table)")
        if self.name != self.table.NAME:
            raise ValueError(f"part {self.name}: its table's NAME is {self.table.NAME!r}, expected {self.name!r}")
        for kind in self.events:
            if not isinstance(kind, Event):
                raise ValueError(f"part {self.name}: event {kind!r} is not a pyco.events.Event")

    @property
    def all_fmu_slots(self) -> tuple[FmuSlot, ...]:
        """Every component of the part a user's FMU can replace (``fmu_component`` first)."""
        return ((FmuSlot(self.fmu_component),) if self.fmu_component else ()) + self.fmu_slots

    @property
    def fields(self) -> tuple[SummaryField, ...]:
        """Every summary field of the part, in the order of its declarations."""
        return tuple(f for s in self.summary for f in s.fields)
