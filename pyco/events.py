"""The kinds of discrete events a component reports (``Component.events``): typed, one definition each.

An event is ``(time, kind, details)``; the result, its summary, the plots and the
sweeps read them by kind.  A kind is an :class:`Event`: a string (so that an event
compares, prints and serialises as its name) that carries what it means and the
keys of its details.  A part lists the kinds it emits in its declaration
(``PartSpec.events``, :mod:`pyco.parts`); the kinds below are those of the
built-in components, defined here because the components emit them and may not
import the parts above them.
"""

from __future__ import annotations

from typing import Final


class Event(str):
    """An event kind: its name (the string), what it means (``doc``) and its details' keys."""

    doc: str
    details: tuple[str, ...]

    def __new__(cls, kind: str, doc: str, details: tuple[str, ...] = ()) -> Event:
        if not kind.isidentifier():
            raise ValueError(f"event kind {kind!r}: expected an identifier")
        self = super().__new__(cls, kind)
        self.doc = doc
        self.details = tuple(details)
        return self

    def __reduce__(self):  # pickled with its meaning (sweep workers)
        return (Event, (str(self), self.doc, self.details))


#: the oscillation detector fired
DETECTION: Final = Event("detection", "the oscillation detector fired", ("height", "gain", "cov", "theta"))
#: the supervisor entered a phase
PHASE: Final = Event("phase", "the supervisor entered a phase", ("phase", "height", "gain"))
#: the hover converged
CONVERGED: Final = Event("converged", "the hover converged", ("height", "gain", "cov"))
#: the run left the envelope of the experiment (pyco.components.envelope)
RUNAWAY: Final = Event(
    "runaway",
    "the run left the envelope of the experiment",
    ("cause", "message", "height", "vz", "gain", "z_start", "height_limit"),
)
