"""The co-simulation master: a plant FMU stepped with sampled components.

A :class:`System` is a plant (an :class:`~pyco.fmu.FmuPlant` or any object with
the same small interface), a list of :class:`~pyco.components.base.Component`
and the :class:`Connection` s between their signals.  :class:`Master` runs it
in three pieces, as libcosim separates execution, algorithm and observers:

* :mod:`~pyco.master.schedule` compiles the system once into slots, firings,
  delay lines, the plant's input map and the stop checks, and checks it;
* :mod:`~pyco.master.loop` executes the schedule (the hot loop);
* :mod:`~pyco.master.observers` record, stop and report progress behind one
  protocol (a :class:`~pyco.recorder.Recorder` is one).

Semantics (``exchange = "pyco"``, the default; ``"jacobi"`` is the fixed-step
exchange of libcosim and FMPy's ``simulate_ssp``, see :mod:`~pyco.master.schedule`):

* Time is an integer number of ticks (:mod:`pyco.timebase`).  Every sample
  instant of every component and every release of a delayed value is an event;
  the plant is stepped exactly from event to event, never past one.
* At an event, delayed values due at that instant are released first, then the
  due components fire in data-dependency order (a zero-delay connection
  ``a -> b`` makes ``a`` fire before ``b``); outputs are held until the
  component fires again (zero-order hold); the plant inputs are then set and
  held until the next event.
* A connection with ``delay = d`` shows the receiver a value produced at ``t``
  at exactly ``t + d``; before the first delayed value arrives, the receiver
  sees the source's value at ``t = 0``.
* Plant outputs are read after each step, before the components fire, so the
  plant breaks every feedback loop; a loop among components with no delay on
  it is rejected when the system is built.  A row at ``t_k > 0`` therefore
  shows the plant's outputs at the end of the step to ``t_k`` (a direct
  feedthrough such as the effective thrust: of the inputs held over that
  step); the row of ``t = 0`` shows them for the inputs of the first step,
  set before it is recorded, so every row is one consistent state.

Stops: ``end_time``; the stop conditions passed to :meth:`Master.run` (for
example :func:`touchdown`, the plant output ``z <= 0``, which a scenario
declares); a component's ``stop_request`` (e.g. ``detector``,
``final_landing``); or ``error`` (an FMU status above warning, NaN or inf in
any signal), reported with time, component and signal.  The plant is always
terminated and freed.

Every connection target is a signal of the run: a delayed one has its own
recorded value, a zero-delay one is another name of its source.  An input that
a component declares with a default (:attr:`Component.input_defaults`) and that
is not connected is wired to a constant holding that default.  The system
declares its main signals (``z``, ``theta_measured``, ``thrust`` ...), so a
:class:`~pyco.results.Result` knows what to summarise and plot.
"""

from __future__ import annotations

from .execution import Master
from .observers import Observer
from .schedule import EXCHANGES, Schedule, compile_schedule
from .system import PLANT, Connection, StopBelow, System, touchdown

__all__ = [
    "EXCHANGES",
    "PLANT",
    "Connection",
    "Master",
    "Observer",
    "Schedule",
    "StopBelow",
    "System",
    "compile_schedule",
    "touchdown",
]
