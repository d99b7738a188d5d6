"""Observers of a run: recording, stop conditions, progress, behind one protocol.

The hot loop (:mod:`pyco.master.loop`) knows observers only through two hooks,
called with the tick and the list of slot values (never to be kept: it changes):

* ``sampled(tick, values)`` -- a row of the run: after the components fired and
  the plant inputs were set (``exchange = "pyco"``), or at a communication
  point (``"jacobi"``); and once more for the state a stop was found in.
* ``stepped(tick, values)`` -- after each plant step, the plant outputs fresh;
  may return a stop reason (a string) to end the run.

``start(names, ticks_per_second)`` comes before the first row, ``finish()``
after the last (also on an error stop); ``abort()`` instead when the run
raised.  :class:`Observer` is the base with no-op hooks; the loop calls only
the hooks a class overrides.  A
:class:`~pyco.recorder.Recorder` is an observer.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence


class Observer:
    """The observer protocol (every hook optional)."""

    def start(self, names: Sequence[str], ticks_per_second: int) -> None:
        """Before the first row: the slot names and the tick."""

    def sampled(self, tick: int, values: list) -> None:
        """A row of the run (copy what you keep)."""

    def stepped(self, tick: int, values: list) -> str | None:
        """After a plant step: ``None``, or a stop reason."""
        return None

    def finish(self) -> None:
        """After the last row of a run that ended (by a stop, the end time or an error stop)."""

    def abort(self) -> None:
        """The run raised (an interrupt, a failure outside the loop): release what was made."""


def hooks(observers: Sequence, name: str) -> list[Callable]:
    """The bound ``name`` hooks of the observers that define one (not the no-op base)."""
    out = []
    for o in observers:
        fn = getattr(type(o), name, None)
        if fn is not None and fn is not getattr(Observer, name):
            out.append(getattr(o, name))
    return out


class StopConditions(Observer):
    """The stop conditions of a schedule (``signal <= threshold``) checked after each plant step."""

    def __init__(self, stops: Sequence[tuple[int, float, str]]):
        self.stops = list(stops)

    def stepped(self, tick, values):
        for i, threshold, reason in self.stops:
            if values[i] <= threshold:
                return reason
        return None


class Progress(Observer):
    """Calls ``callback(t)`` about every simulated second."""

    def __init__(self, callback: Callable[[float], object]):
        self.callback = callback
        self._n = 1
        self._next = 1

    def start(self, names, ticks_per_second):
        self._n = ticks_per_second
        self._next = ticks_per_second

    def stepped(self, tick, values):
        if tick >= self._next:
            self.callback(tick / self._n)
            self._next = (tick // self._n + 1) * self._n
        return None
