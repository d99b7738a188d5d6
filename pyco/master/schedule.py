"""The schedule: a :class:`~pyco.master.system.System` compiled once for the hot loop.

:func:`compile_schedule` resolves every name to an index into one list of
values (the *slots*): the plant outputs, every component output, a slot per
delayed connection (what its receiver sees) and a slot per unconnected input
(its constant).  It records, for each component in firing order, where its
inputs are read and its outputs written (:class:`Fire`); for each delayed
connection its source, its slot and its delay in ticks (:class:`DelayLine`);
the slot of each plant input (or its start value); the stop conditions as
slot indices; and the events of the run as a table (:class:`EventTable`: what
fires and what is released at each event tick, a transient then one cycle of
the periods' least common multiple).  The loops in :mod:`pyco.master.loop`
only execute it; :meth:`Schedule.describe` prints it.

Two exchange semantics (``exchange``):

``"pyco"``
    Event-driven: the plant is stepped from event to event; at an event the
    delayed values due are released, the due components fire in dependency
    order and a zero-delay link delivers within the same instant.
``"jacobi"``
    The fixed-step algorithm of libcosim and FMPy's ``simulate_ssp``: every
    part steps from the same communication point ``t_k`` (one tick apart) with
    its inputs taken from the values at ``t_k``.  The plant's outputs at
    ``t_k`` are its state after its step to ``t_k``; a part's outputs at ``t_k``
    are those of its firings at ticks before ``k`` (a zero-delay link from a part
    arrives one tick late; a chain of parts adds one tick per link); a link with
    delay ``d`` reads the source's value at the communication point ``t_k - d``
    (before ``t = d``: its value at ``t = 0``).  The plant steps from ``t_k = k/N``
    over ``t_{k+1} - t_k`` (in floating point, ending exactly on ``t_{k+1}``, as
    libcosim's integer clock does).  The rows recorded are the values at the
    communication points.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from ..errors import SystemBuildError
from ..timebase import to_ticks
from .system import PLANT, StopBelow, System

#: the exchange semantics a master offers (see the module docstring)
EXCHANGES = ("pyco", "jacobi")
#: an event table longer than this (transient + one hyperperiod) is not built: the loop finds events as it goes
MAX_TABLE_EVENTS = 100_000


def _no_inputs(values) -> tuple:
    return ()


class Fire:
    """A component's firing: when, where its inputs are read and its outputs go."""

    __slots__ = ("comp", "step", "get", "first_tick", "next_tick", "period", "inputs", "base", "end", "n", "delayed")

    def __init__(self, comp, first_tick: int, period: int, inputs: list[int], base: int, n: int):
        self.comp = comp
        self.step = comp.step
        self.get: Callable[[list], Sequence[float]] = _no_inputs  # set by the loop: values -> inputs
        self.first_tick = first_tick
        self.next_tick = first_tick
        self.period = period
        self.inputs = inputs  # slot of each input, in order
        self.base = base  # slot of the first output
        self.end = base + n
        self.n = n
        self.delayed: list[tuple[int, list[DelayLine]]] = []  # (output k, lines fed by it)


class DelayLine:
    """A delayed connection: the values in flight and the slot its receiver reads."""

    __slots__ = ("queue", "slot", "ticks", "source", "target")

    def __init__(self, slot: int, ticks: int, source: int, target: str):
        self.queue: deque = deque()  # (release tick, value)
        self.slot = slot
        self.ticks = ticks
        self.source = source
        self.target = target


@dataclass
class Schedule:
    """Everything the hot loop needs, as indices (see the module docstring)."""

    exchange: str
    ticks_per_second: int
    end_tick: int
    names: list[str]
    units: dict[str, str]
    initial: list[float]
    n_plant: int
    fires: list[Fire]
    lines: list[DelayLine]
    plant_inputs: list[int | None]
    plant_defaults: list[float]
    stops: list[tuple[int, float, str]] = field(default_factory=list)
    plant_input_names: Sequence[str] = ()
    #: the events of the run as a table (``"pyco"`` exchange), or None (too long: found as the loop goes)
    table: EventTable | None = None

    def check(self) -> None:
        """Raise :class:`SystemBuildError` if an index or a tick is out of place."""
        n = len(self.names)
        if len(self.initial) != n or len(set(self.names)) != n:
            raise SystemBuildError("schedule: slot names and initial values do not match")
        for f in self.fires:
            self._check_fire(f, n)
        for line in self.lines:
            if line.ticks <= 0 or not (0 <= line.source < n and 0 <= line.slot < n):
                raise SystemBuildError(f"schedule: delay line {line.target} is out of place")
        if not all(j is None or 0 <= j < n for j in self.plant_inputs):
            raise SystemBuildError("schedule: a plant input reads outside the slots")
        for i, _, reason in self.stops:
            if not 0 <= i < self.n_plant:
                raise SystemBuildError(f"schedule: stop {reason!r} does not read a plant output")

    def _check_fire(self, f: Fire, n: int) -> None:
        if f.period <= 0 or f.first_tick < 0 or not all(0 <= i < n for i in f.inputs):
            raise SystemBuildError(f"schedule: {f.comp.name} has a bad period, offset or input slot")
        if not self.n_plant <= f.base <= f.end <= n:
            raise SystemBuildError(f"schedule: {f.comp.name} writes outside its outputs")

    def describe(self) -> str:
        """The schedule in words: slots, firings, delay lines, plant inputs, stops."""
        N = self.ticks_per_second
        lines = [
            f"exchange {self.exchange}, tick 1/{N} s, end at tick {self.end_tick}",
            f"slots: {len(self.names)} ({self.n_plant} plant outputs)",
        ]
        for f in self.fires:
            ins = ", ".join(self.names[i] for i in f.inputs) or "-"
            lines.append(
                f"  fire {f.comp.name}: every {f.period} ticks from tick {f.first_tick}, reads [{ins}], "
                f"writes slots {f.base}..{f.end - 1}"
            )
        for line in self.lines:
            lines.append(f"  delay {self.names[line.source]} -> {line.target}: {line.ticks} ticks")
        for name, j, d in zip(self.plant_input_names, self.plant_inputs, self.plant_defaults, strict=True):
            lines.append(f"  plant input {name} <- {self.names[j] if j is not None else f'start value {d!r}'}")
        for i, threshold, reason in self.stops:
            lines.append(f"  stop {reason}: {self.names[i]} <= {threshold!r}")
        return "\n".join(lines)


@dataclass
class EventTable:
    """Every event tick of a run, what fires and what is released there: a transient, then a cycle.

    Each component fires at ``first + n period``; each delay line releases at
    ``source first + delay + n source period``.  After the last first tick
    ``start`` the pattern repeats every ``length`` ticks (the lcm of the
    periods): ``ticks[:n_prefix]`` are the events before ``start``,
    ``ticks[n_prefix:]`` one cycle from ``start``.  Tick 0 is always an event.
    """

    ticks: list[int]
    fires: list[tuple[Fire, ...]]
    lines: list[tuple[DelayLine, ...]]
    n_prefix: int
    length: int


def _progressions(fires: Sequence[Fire], lines: Sequence[DelayLine]) -> list[tuple[int, int, object]]:
    """``(first tick, period, who)``: each firing, and each delay line's releases (its source's period)."""
    source = {id(line): f for f in fires for _, ls in f.delayed for line in ls}
    progs: list[tuple[int, int, object]] = [(f.first_tick, f.period, f) for f in fires]
    for line in lines:
        f = source[id(line)]
        progs.append((f.first_tick + line.ticks, f.period, line))
    return progs


def event_table(fires: Sequence[Fire], lines: Sequence[DelayLine], limit: int = MAX_TABLE_EVENTS) -> EventTable | None:
    """The :class:`EventTable` of a schedule, or None when it would have more than ``limit`` events."""
    progs = _progressions(fires, lines)
    start = max([a for a, _, _ in progs], default=0)
    length = math.lcm(*[p for _, p, _ in progs]) if progs else 1
    if sum((start + length - a) // p + 1 for a, p, _ in progs) > 4 * limit:
        return None
    due: dict[int, tuple[list, list]] = {0: ([], [])}
    for first, period, who in progs:  # firings first (in firing order), then lines: the loop's order
        for t in range(first, start + length, period):
            due.setdefault(t, ([], []))[0 if isinstance(who, Fire) else 1].append(who)
    if len(due) > limit:
        return None
    ticks = sorted(due)
    return EventTable(
        ticks=ticks,
        fires=[tuple(due[t][0]) for t in ticks],
        lines=[tuple(due[t][1]) for t in ticks],
        n_prefix=sum(1 for t in ticks if t < start),
        length=length,
    )


def _slots(system: System) -> tuple[list[str], dict[str, str], list[DelayLine], dict[str, int], list[float]]:
    """Slot names, units, delay lines, the slot each connection target reads, initial values."""
    N = system.ticks_per_second
    names = list(system.signals)
    units = dict(system.units)
    index = {s: i for i, s in enumerate(names)}
    values = [0.0] * len(names)
    lines: list[DelayLine] = []
    slot_of: dict[str, int] = {}
    for con in system.connections:
        if con.delay > 0:
            slot_of[con.target] = len(names)
            lines.append(DelayLine(len(names), to_ticks(con.delay, N, con.target), index[con.source], con.target))
            names.append(con.target)
            units[con.target] = units.get(con.source, "")
            values.append(0.0)
        else:
            slot_of[con.target] = index[con.source]
    for tgt, value in system.input_constants.items():
        slot_of[tgt] = len(names)
        names.append(tgt)
        values.append(value)
        comp, inp = tgt.split(".")
        units[tgt] = getattr(system.by_name[comp], "input_units", {}).get(inp, "")
    return names, units, lines, slot_of, values


def _fires(system: System, slot_of: dict[str, int], values: list[float], lines: list[DelayLine]) -> list[Fire]:
    """Reset each component (firing order) and record its firing and wiring."""
    index = {s: i for i, s in enumerate(system.signals)}
    by_source: dict[int, list[DelayLine]] = {}
    for line in lines:
        by_source.setdefault(line.source, []).append(line)
    fires = []
    for c in system.order:
        c.reset()
        out0 = list(c.initial_outputs())
        if len(out0) != len(c.outputs):
            raise SystemBuildError(f"{c.name}: initial_outputs() gave {len(out0)} values for {len(c.outputs)} outputs")
        # a part without outputs (the envelope) writes the empty range at the first part slot
        base = index[f"{c.name}.{c.outputs[0]}"] if c.outputs else len(system.plant.outputs)
        values[base : base + len(out0)] = out0
        f = Fire(
            c,
            system.ticks.get(f"{c.name}.offset", 0),
            system.ticks[f"{c.name}.period"],
            [slot_of[f"{c.name}.{i}"] for i in c.inputs],
            base,
            len(c.outputs),
        )
        f.delayed = [(k, by_source[base + k]) for k in range(len(c.outputs)) if base + k in by_source]
        fires.append(f)
    for line in lines:
        values[line.slot] = values[line.source]
    return fires


def _stops(system: System, stops: Sequence[StopBelow], names: list[str]) -> list[tuple[int, float, str]]:
    index = {s: i for i, s in enumerate(names)}
    n_plant = len(system.plant.outputs)
    out = []
    for s in stops:
        if s.signal not in index:
            raise SystemBuildError(f"stop condition {s.reason!r}: {s.signal!r} is not a signal of the system")
        if index[s.signal] >= n_plant:
            raise SystemBuildError(f"stop condition {s.reason!r}: {s.signal!r} is not a plant output")
        out.append((index[s.signal], float(s.threshold), s.reason))
    return out


def compile_schedule(
    system: System, end_tick: int, *, stops: Sequence[StopBelow] = (), exchange: str = "pyco"
) -> Schedule:
    """Compile ``system`` for a run to ``end_tick`` (resets its components); checked."""
    if exchange not in EXCHANGES:
        raise SystemBuildError(f"exchange {exchange!r}: expected one of {', '.join(EXCHANGES)}")
    plant = system.plant
    names, units, lines, slot_of, values = _slots(system)
    fires = _fires(system, slot_of, values, lines)
    start_value = getattr(plant, "start_value", None)
    schedule = Schedule(
        exchange=exchange,
        ticks_per_second=system.ticks_per_second,
        end_tick=end_tick,
        names=names,
        units=units,
        initial=values,
        n_plant=len(plant.outputs),
        fires=fires,
        lines=lines,
        plant_inputs=[slot_of.get(f"{PLANT}.{name}") for name in plant.inputs],
        plant_defaults=[start_value(name) if start_value is not None else 0.0 for name in plant.inputs],
        stops=_stops(system, stops, names),
        plant_input_names=tuple(plant.inputs),
    )
    if exchange == "pyco":
        schedule.table = event_table(fires, lines, MAX_TABLE_EVENTS)
    schedule.check()
    return schedule
