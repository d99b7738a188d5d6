"""The co-simulation master: a plant FMU stepped with sampled components.

A :class:`System` is a plant (an :class:`~pyco.fmu.FmuPlant` or any object with
the same small interface), a list of :class:`~pyco.components.base.Component`
and the :class:`Connection` s between their signals.  :class:`Master` runs it:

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
  it is rejected when the system is built.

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

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from .components.base import Component
from .errors import SimulationError, SystemBuildError
from .recorder import Recorder
from .results import Result
from .timebase import check_all, choose_ticks_per_second, to_ticks

PLANT = "plant"


@dataclass(frozen=True)
class Connection:
    """``target`` (``"comp.input"`` or ``"plant.input"``) reads ``source``
    (``"comp.output"`` or ``"plant.output"``), optionally ``delay`` seconds late."""

    target: str
    source: str
    delay: float = 0.0


@dataclass(frozen=True)
class StopBelow:
    """Stop the run after a plant step when ``signal <= threshold``, with ``reason``."""

    signal: str
    threshold: float = 0.0
    reason: str = "touchdown"


def touchdown(signal: str = "plant.z") -> StopBelow:
    """The touchdown stop: the height ``signal`` reaches 0."""
    return StopBelow(signal, 0.0, "touchdown")


def _split(ref: str, what: str) -> tuple[str, str]:
    if not isinstance(ref, str) or ref.count(".") != 1:
        raise SystemBuildError(f"{what} {ref!r}: expected 'component.signal'")
    a, b = ref.split(".")
    return a, b


class System:
    """A plant, its sampled components and their connections, checked when built.

    Parameters
    ----------
    plant : FmuPlant-like
        Has ``inputs``, ``outputs``, ``units``, ``start()``, ``set_inputs(values, t)``,
        ``do_step(t, h)``, ``get_outputs(t)``, ``close()``.
    components : sequence of Component
    connections : sequence of Connection
        Every component input must be connected exactly once; a plant input that
        is not connected keeps its start value.
    ticks_per_second : int, optional
        The tick; by default the coarsest one that represents every period,
        offset and delay exactly.
    main : dict, optional
        Short names of the main signals, e.g. ``{"z": "plant.z", "thrust":
        "controller.thrust"}``; by default the plant outputs under their own names.
    parameters : dict, optional
        The main settings of the system (``{"gain": 20.0, ...}``), kept in the result.
    """

    def __init__(
        self,
        plant,
        components: Sequence[Component],
        connections: Sequence[Connection],
        ticks_per_second: int | None = None,
        *,
        main: dict | None = None,
        parameters: dict | None = None,
    ):
        self.plant = plant
        self.components = list(components)
        self.connections = list(connections)
        names = [c.name for c in self.components]
        for n in names:
            if n == PLANT or "." in n or not n:
                raise SystemBuildError(f"component name {n!r} is reserved or invalid")
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise SystemBuildError(f"duplicate component names: {sorted(dup)}")
        self.by_name = {c.name: c for c in self.components}

        # signals: plant outputs, then every component's outputs
        self.signals: list[str] = [f"{PLANT}.{o}" for o in plant.outputs]
        self.units: dict[str, str] = {f"{PLANT}.{o}": plant.units.get(o, "") for o in plant.outputs}
        for c in self.components:
            if len(set(c.outputs)) != len(c.outputs):
                raise SystemBuildError(f"{c.name}: duplicate output names {c.outputs}")
            for o in c.outputs:
                self.signals.append(f"{c.name}.{o}")
                self.units[f"{c.name}.{o}"] = c.units.get(o, "")
        index = {s: i for i, s in enumerate(self.signals)}

        # connections
        targets: dict[str, Connection] = {}
        for con in self.connections:
            tc, ti = _split(con.target, "connection target")
            sc, so = _split(con.source, "connection source")
            if con.target in targets:
                raise SystemBuildError(f"{con.target} is connected twice")
            if tc == PLANT:
                if ti not in plant.inputs:
                    raise SystemBuildError(
                        f"connection target {con.target!r}: the plant has no input {ti!r} "
                        f"(inputs: {', '.join(plant.inputs)})"
                    )
            elif tc not in self.by_name:
                raise SystemBuildError(f"connection target {con.target!r}: no component {tc!r}")
            elif ti not in self.by_name[tc].inputs:
                raise SystemBuildError(
                    f"connection target {con.target!r}: {tc} has no input {ti!r} "
                    f"(inputs: {', '.join(self.by_name[tc].inputs)})"
                )
            if con.source not in index:
                raise SystemBuildError(f"connection source {con.source!r} is not a signal of the system")
            if not (isinstance(con.delay, (int, float)) and math.isfinite(con.delay) and con.delay >= 0):
                raise SystemBuildError(f"{con.target}: delay must be >= 0 s, got {con.delay!r}")
            if con.delay > 0 and sc == PLANT:
                raise SystemBuildError(
                    f"{con.target}: a delay on a continuous plant output is not "
                    f"defined; sample it with a component first"
                )
            targets[con.target] = con
        #: unconnected inputs wired to their declared default value
        self.input_constants: dict[str, float] = {}
        for c in self.components:
            defaults = getattr(c, "input_defaults", {}) or {}
            for i in c.inputs:
                tgt = f"{c.name}.{i}"
                if tgt not in targets:
                    if i not in defaults:
                        raise SystemBuildError(f"input {tgt} is not connected")
                    self.input_constants[tgt] = float(defaults[i])
        for tgt in list(targets) + list(self.input_constants):
            if tgt in index:
                raise SystemBuildError(f"{tgt} is both an input and an output name; rename one")
        self.targets = targets
        #: every connection target -> the signal it reads (itself when delayed)
        self.target_source = {t: (t if con.delay > 0 else con.source) for t, con in targets.items()}
        self.parameters = dict(parameters or {})
        known = set(self.signals) | set(self.targets) | set(self.input_constants)
        if main is None:
            main = {o: f"{PLANT}.{o}" for o in plant.outputs}
        for alias, sig in main.items():
            if sig not in known:
                raise SystemBuildError(f"main signal {alias!r}: {sig!r} is not a signal of the system")
        self.main = dict(main)

        # ticks
        times = {}
        for c in self.components:
            times[f"{c.name}.period"] = c.period
            if c.offset:
                times[f"{c.name}.offset"] = c.offset
        for con in self.connections:
            if con.delay:
                times[f"{con.target} delay"] = con.delay
        if ticks_per_second is None:
            ticks_per_second = choose_ticks_per_second(times)
        elif not (isinstance(ticks_per_second, int) and ticks_per_second > 0):
            raise SystemBuildError(f"ticks_per_second must be a positive integer, got {ticks_per_second!r}")
        self.ticks_per_second = ticks_per_second
        self.ticks = check_all(times, ticks_per_second)
        self.order = self._firing_order()

    def _firing_order(self) -> list[Component]:
        """Topological order of the zero-delay graph; delayed edges are honoured
        where they do not conflict (so receivers see a source's t = 0 value)."""
        hard: dict[str, set[str]] = {c.name: set() for c in self.components}
        soft: dict[str, set[str]] = {c.name: set() for c in self.components}
        for con in self.connections:
            tc, _ = con.target.split(".")
            sc, _ = con.source.split(".")
            if tc == PLANT or sc == PLANT or (tc == sc and con.delay > 0):
                continue
            if tc == sc:
                raise SystemBuildError(f"algebraic loop: {con.source} -> {con.target} without delay")
            (soft if con.delay > 0 else hard)[tc].add(sc)
        done: list[str] = []
        remaining = [c.name for c in self.components]
        while remaining:
            ready = [n for n in remaining if hard[n] <= set(done)]
            if not ready:
                raise SystemBuildError(
                    "algebraic loop without delay or sampling between " + " -> ".join(self._cycle(hard, remaining))
                )
            best = next((n for n in ready if soft[n] <= set(done)), ready[0])
            done.append(best)
            remaining.remove(best)
        return [self.by_name[n] for n in done]

    @staticmethod
    def _cycle(hard, remaining):
        # walk predecessors inside the remaining set until a node repeats
        node, path = remaining[0], []
        while node not in path:
            path.append(node)
            node = next(p for p in sorted(hard[node]) if p in remaining)
        return path[path.index(node) :] + [node]


class _Fire:
    """A component's schedule and wiring in the hot loop."""

    __slots__ = ("comp", "next_tick", "period", "inputs", "base", "n", "delayed")

    def __init__(self, comp, next_tick, period, inputs, base, n, delayed):
        self.comp = comp
        self.next_tick = next_tick
        self.period = period
        self.inputs = inputs  # value indices of the inputs, in order
        self.base = base  # value index of the first output
        self.n = n  # number of outputs
        self.delayed = delayed  # [(output k, [_DelayLine, ...]), ...]


class _DelayLine:
    """A delayed connection: values in flight and the slot the receiver reads."""

    __slots__ = ("queue", "slot", "ticks", "source")

    def __init__(self, slot, ticks, source):
        self.queue: deque = deque()  # (release tick, value)
        self.slot = slot
        self.ticks = ticks
        self.source = source


class Master:
    """Runs a :class:`System` (see the module docstring for the semantics)."""

    def __init__(self, system: System):
        self.system = system

    def run(
        self,
        end_time: float,
        *,
        stops: Sequence[StopBelow] = (),
        recorder: Recorder | None = None,
        metadata: dict | None = None,
        progress=None,
    ) -> Result:
        """Simulate from 0 to ``end_time`` seconds (or an earlier stop).

        Parameters
        ----------
        end_time : float
            Seconds; must be a whole number of ticks.
        stops : sequence of StopBelow
            Stop conditions checked after every plant step (e.g. ``[touchdown()]``).
        recorder : Recorder, optional
            Where the values at every event go (default: a new :class:`~pyco.recorder.Recorder`).
        metadata : dict, optional
            Stored in the result (scenario, seed, ...).
        progress : callable, optional
            Called as ``progress(t)`` about every simulated second.

        Returns
        -------
        Result
            Every signal at every event, the main signals, ``stop_reason`` and, on error, ``error``.
        """
        sysm = self.system
        plant = sysm.plant
        N = sysm.ticks_per_second
        if not (isinstance(end_time, (int, float)) and math.isfinite(end_time) and end_time > 0):
            raise SystemBuildError(f"end_time must be a positive number of seconds, got {end_time!r}")
        end_tick = to_ticks(end_time, N, "end_time")
        recorder = Recorder() if recorder is None else recorder

        n_plant = len(plant.outputs)
        vals = [0.0] * len(sysm.signals)
        names = list(sysm.signals)
        units = dict(sysm.units)
        index = {s: i for i, s in enumerate(names)}

        # delayed connections and unconnected inputs with defaults get their own slots
        lines: list[_DelayLine] = []
        slot_of_target = {}
        for con in sysm.connections:
            if con.delay > 0:
                slot = len(vals)
                vals.append(0.0)
                names.append(con.target)
                units[con.target] = units.get(con.source, "")
                lines.append(_DelayLine(slot, to_ticks(con.delay, N, con.target), index[con.source]))
                slot_of_target[con.target] = slot
            else:
                slot_of_target[con.target] = index[con.source]
        for tgt, value in sysm.input_constants.items():
            slot_of_target[tgt] = len(vals)
            vals.append(value)
            names.append(tgt)
            comp, inp = tgt.split(".")
            units[tgt] = getattr(sysm.by_name[comp], "input_units", {}).get(inp, "")
        out_lines: dict[int, list] = {}
        for line in lines:
            out_lines.setdefault(line.source, []).append(line)

        fires: list[_Fire] = []
        for c in sysm.order:
            c.reset()
            out0 = list(c.initial_outputs())
            if len(out0) != len(c.outputs):
                raise SystemBuildError(
                    f"{c.name}: initial_outputs() gave {len(out0)} values for {len(c.outputs)} outputs"
                )
            base = index[f"{c.name}.{c.outputs[0]}"] if c.outputs else 0
            vals[base : base + len(out0)] = out0
            in_idx = [slot_of_target[f"{c.name}.{i}"] for i in c.inputs]
            dly = [(k, out_lines[base + k]) for k in range(len(c.outputs)) if base + k in out_lines]
            fires.append(
                _Fire(
                    c,
                    sysm.ticks.get(f"{c.name}.offset", 0),
                    sysm.ticks[f"{c.name}.period"],
                    in_idx,
                    base,
                    len(c.outputs),
                    dly,
                )
            )
        for line in lines:
            vals[line.slot] = vals[line.source]
        plant_in_idx = []
        plant_in_default = []
        for name in plant.inputs:
            plant_in_idx.append(slot_of_target.get(f"{PLANT}.{name}"))
            plant_in_default.append(plant.start_value(name) if hasattr(plant, "start_value") else 0.0)
        stop_checks = []
        for s in stops:
            if s.signal not in index:
                raise SystemBuildError(f"stop condition {s.reason!r}: {s.signal!r} is not a signal of the system")
            if index[s.signal] >= n_plant:
                raise SystemBuildError(f"stop condition {s.reason!r}: {s.signal!r} is not a plant output")
            stop_checks.append((index[s.signal], float(s.threshold), s.reason))

        recorder.start(names)
        record = recorder.record
        stop_reason = None
        error = None
        tick = 0
        next_progress = N
        try:
            try:
                plant.start(0.0)
                vals[:n_plant] = plant.get_outputs(0.0)
                self._check_finite(vals, names, 0, n_plant, 0.0, PLANT)
                while True:
                    t = tick / N
                    # 1. release delayed values due now
                    for line in lines:
                        q = line.queue
                        while q and q[0][0] <= tick:
                            vals[line.slot] = q.popleft()[1]
                    # 2. fire due components in dependency order
                    for f in fires:
                        if f.next_tick != tick:
                            continue
                        c = f.comp
                        out = c.step(t, [vals[i] for i in f.inputs])
                        base, n = f.base, f.n
                        if len(out) != n:
                            raise SimulationError(
                                f"{c.name}.step returned {len(out)} values for {n} outputs", time=t, component=c.name
                            )
                        vals[base : base + n] = out
                        self._check_finite(vals, names, base, base + n, t, c.name)
                        for k, lst in f.delayed:
                            v = out[k]
                            for line in lst:
                                line.queue.append((tick + line.ticks, v))
                                if tick == 0:  # the source's value at t = 0 until the first release
                                    vals[line.slot] = v
                        f.next_tick = tick + f.period
                        if c.stop_request and stop_reason is None:
                            stop_reason = c.stop_request
                    # 3. hold the plant inputs until the next event
                    u = [plant_in_default[i] if j is None else vals[j] for i, j in enumerate(plant_in_idx)]
                    plant.set_inputs(u, t)
                    record(tick, vals)
                    if stop_reason is not None:
                        break
                    if tick >= end_tick:
                        stop_reason = "end_time"
                        break
                    # 4. step the plant exactly to the next event
                    nxt = end_tick
                    for f in fires:
                        if f.next_tick < nxt:
                            nxt = f.next_tick
                    for line in lines:
                        if line.queue and line.queue[0][0] < nxt:
                            nxt = line.queue[0][0]
                    plant.do_step(t, (nxt - tick) / N)
                    tick = nxt
                    t = tick / N
                    vals[:n_plant] = plant.get_outputs(t)
                    self._check_finite(vals, names, 0, n_plant, t, PLANT)
                    if progress is not None and tick >= next_progress:
                        progress(t)
                        next_progress = (tick // N + 1) * N
                    for i, threshold, reason in stop_checks:
                        if vals[i] <= threshold:
                            stop_reason = reason
                            break
                    if stop_reason is not None:
                        record(tick, vals)
                        break
            except SimulationError as exc:
                stop_reason = "error"
                error = {"message": str(exc), "time": exc.time, "component": exc.component, "signal": exc.signal}
        finally:
            plant.close()
        events = sorted(
            ((te, c.name, kind, details) for c in sysm.components for (te, kind, details) in c.events),
            key=lambda e: e[0],
        )
        meta = dict(metadata or {})
        meta.setdefault("ticks_per_second", N)
        if hasattr(plant, "token"):
            meta.setdefault("fmu_token", plant.token)
        if hasattr(plant, "path"):
            meta.setdefault("fmu", str(plant.path))
        ticks, data = recorder.arrays()
        aliases = {t: s for t, s in sysm.target_source.items() if t != s}
        return Result(
            ticks,
            N,
            {n: data[:, i] for i, n in enumerate(names)},
            units,
            events=events,
            stop_reason=stop_reason,
            error=error,
            metadata=meta,
            main=sysm.main,
            aliases=aliases,
            parameters=sysm.parameters,
        )

    @staticmethod
    def _check_finite(vals, names, lo, hi, t, component):
        for i in range(lo, hi):
            v = vals[i]
            if not (v - v == 0.0):  # false for nan and +-inf, fast
                raise SimulationError(
                    f"{names[i]} = {v} at t = {t:.6g} s (from {component})",
                    time=t,
                    component=component,
                    signal=names[i],
                )
