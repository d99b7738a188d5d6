"""The kinds of discrete events a component reports (``Component.events``): typed, one definition each.

An event is ``(time, kind, details)``; the result, its summary, the plots and the
sweeps read them by kind.  A kind is an :class:`Event`: a string (so that an event
compares, prints and serialises as its name) that carries what it means, the
keys of its details and how a plot draws it (:class:`EventLine`: a vertical line
of its colour, labelled from its details; ``zoom``: the plot adds a column zooming
on its first occurrence when that is short against the run).  A part lists the kinds it emits in its declaration
(``PartSpec.events``, :mod:`pyco.parts`); the kinds below are those of the
built-in components, defined here because the components emit them and may not
import the parts above them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Final


@dataclass(frozen=True)
class EventLine:
    """How a plot draws an event: a vertical line in every panel, named once per label in the legend.

    ``text`` is the label's text, a format over the event's details (``"phase {phase}"``;
    empty: the kind's name), followed by ``at t = ... s``; ``styles`` gives the line style
    of a label text (default ``"-"``).  Plain data, so an event pickles with it.
    """

    color: str
    text: str = ""
    styles: Mapping[str, str] = field(default_factory=dict)

    def label(self, kind: str, details: Mapping) -> str:
        """The label text of an event of ``kind`` with ``details`` (without its time)."""
        return self.text.format_map(_Details(details)) if self.text else str(kind)

    def style(self, label: str) -> str:
        """The line style of a label text."""
        return self.styles.get(label, "-")


class _Details(dict):
    """An event's details in a label: a key the event lacks reads ``None``."""

    def __missing__(self, key):
        return None


class Event(str):
    """An event kind: its name (the string), what it means (``doc``), its details' keys, and how
    a plot draws it (``line``: an :class:`EventLine`, or None: not drawn; ``zoom``: a zoom column
    on its first occurrence, when short against the run)."""

    doc: str
    details: tuple[str, ...]
    line: EventLine | None
    zoom: bool

    def __new__(
        cls, kind: str, doc: str, details: tuple[str, ...] = (), line: EventLine | None = None, zoom: bool = False
    ) -> Event:
        if not kind.isidentifier():
            raise ValueError(f"event kind {kind!r}: expected an identifier")
        if line is not None and not isinstance(line, EventLine):
            raise ValueError(f"event kind {kind}: line {line!r} is not a pyco.events.EventLine")
        self = super().__new__(cls, kind)
        self.doc = doc
        self.details = tuple(details)
        self.line = line
        self.zoom = bool(zoom)
        return self

    def __reduce__(self):  # pickled with its meaning and its drawing (sweep workers)
        return (Event, (str(self), self.doc, self.details, self.line, self.zoom))


#: the oscillation detector fired
#: (a red line; the plot zooms on it: the self-induced oscillation grows within a few periods)
DETECTION: Final = Event(
    "detection",
    "the oscillation detector fired",
    ("height", "gain", "cov", "theta"),
    line=EventLine("r"),
    zoom=True,
)
#: the supervisor entered a phase (a green line, dashed for the landing, dotted for the final landing)
PHASE: Final = Event(
    "phase",
    "the supervisor entered a phase",
    ("phase", "height", "gain"),
    line=EventLine("g", "phase {phase}", {"phase landing": "--", "phase final_landing": ":"}),
)
#: the hover converged (a blue line)
CONVERGED: Final = Event("converged", "the hover converged", ("height", "gain", "cov"), line=EventLine("b"))
#: the run left the envelope of the experiment (pyco.components.envelope; not drawn: the run ends there)
RUNAWAY: Final = Event(
    "runaway",
    "the run left the envelope of the experiment",
    ("cause", "message", "height", "vz", "gain", "z_start", "height_limit"),
)
