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

Stops: ``end_time``, ``touchdown`` (plant output ``z <= 0``), a component's
``stop_request`` (e.g. ``detector``, ``final_landing``) or ``error`` (an FMU
status above warning, NaN or inf in any signal), reported with time, component
and signal.  The plant is always terminated and freed.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Sequence

from .components.base import Component
from .errors import SimulationError, SystemBuildError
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
    """

    def __init__(self, plant, components: Sequence[Component], connections: Sequence[Connection],
                 ticks_per_second: int | None = None):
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
                    raise SystemBuildError(f"connection target {con.target!r}: the plant has no input {ti!r} "
                                           f"(inputs: {', '.join(plant.inputs)})")
            elif tc not in self.by_name:
                raise SystemBuildError(f"connection target {con.target!r}: no component {tc!r}")
            elif ti not in self.by_name[tc].inputs:
                raise SystemBuildError(f"connection target {con.target!r}: {tc} has no input {ti!r} "
                                       f"(inputs: {', '.join(self.by_name[tc].inputs)})")
            if con.source not in index:
                raise SystemBuildError(f"connection source {con.source!r} is not a signal of the system")
            if not (isinstance(con.delay, (int, float)) and math.isfinite(con.delay) and con.delay >= 0):
                raise SystemBuildError(f"{con.target}: delay must be >= 0 s, got {con.delay!r}")
            if con.delay > 0 and sc == PLANT:
                raise SystemBuildError(f"{con.target}: a delay on a continuous plant output is not "
                                       f"defined; sample it with a component first")
            targets[con.target] = con
        for c in self.components:
            for i in c.inputs:
                if f"{c.name}.{i}" not in targets:
                    raise SystemBuildError(f"input {c.name}.{i} is not connected")
        self.targets = targets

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
        hard = {c.name: set() for c in self.components}
        soft = {c.name: set() for c in self.components}
        for con in self.connections:
            tc, _ = con.target.split(".")
            sc, _ = con.source.split(".")
            if tc == PLANT or sc == PLANT or tc == sc and con.delay > 0:
                continue
            if tc == sc:
                raise SystemBuildError(f"algebraic loop: {con.source} -> {con.target} without delay")
            (soft if con.delay > 0 else hard)[tc].add(sc)
        done: list[str] = []
        remaining = [c.name for c in self.components]
        while remaining:
            ready = [n for n in remaining if hard[n] <= set(done)]
            if not ready:
                raise SystemBuildError("algebraic loop without delay or sampling between "
                                       + " -> ".join(self._cycle(hard, remaining)))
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
        return path[path.index(node):] + [node]


class Master:
    """Runs a :class:`System` (see the module docstring for the semantics)."""

    def __init__(self, system: System):
        self.system = system

    def run(self, end_time: float, *, stop_on_touchdown: bool = True, metadata: dict | None = None,
            progress=None) -> Result:
        """Simulate from 0 to ``end_time`` seconds (or an earlier stop).

        Parameters
        ----------
        end_time : float
            Seconds; must be a whole number of ticks.
        stop_on_touchdown : bool
            Stop when the plant output ``z`` is <= 0.
        metadata : dict, optional
            Stored in the result (scenario, seed, ...).
        progress : callable, optional
            Called as ``progress(t)`` about every simulated second.

        Returns
        -------
        Result
            Every signal at every event; ``stop_reason`` and, on error, ``error``.
        """
        sysm = self.system
        plant = sysm.plant
        N = sysm.ticks_per_second
        if not (isinstance(end_time, (int, float)) and math.isfinite(end_time) and end_time > 0):
            raise SystemBuildError(f"end_time must be a positive number of seconds, got {end_time!r}")
        end_tick = to_ticks(end_time, N, "end_time")

        n_plant = len(plant.outputs)
        vals = [0.0] * len(sysm.signals)
        names = list(sysm.signals)
        units = dict(sysm.units)
        index = {s: i for i, s in enumerate(names)}

        # delayed connections get their own slot, named after the target
        delayed = []  # [queue, slot, delay_ticks, source_index]
        slot_of_target = {}
        for con in sysm.connections:
            if con.delay > 0:
                slot = len(vals)
                vals.append(0.0)
                names.append(con.target)
                units[con.target] = units.get(con.source, "")
                delayed.append([deque(), slot, to_ticks(con.delay, N, con.target), index[con.source]])
                slot_of_target[con.target] = slot
            else:
                slot_of_target[con.target] = index[con.source]
        # outgoing delayed connections per source signal
        out_delayed: dict[int, list] = {}
        for d in delayed:
            out_delayed.setdefault(d[3], []).append(d)

        comps = []
        for c in sysm.order:
            c.reset()
            out0 = list(c.initial_outputs())
            if len(out0) != len(c.outputs):
                raise SystemBuildError(f"{c.name}: initial_outputs() gave {len(out0)} values "
                                       f"for {len(c.outputs)} outputs")
            base = index[f"{c.name}.{c.outputs[0]}"] if c.outputs else 0
            vals[base:base + len(out0)] = out0
            in_idx = [slot_of_target[f"{c.name}.{i}"] for i in c.inputs]
            period = sysm.ticks[f"{c.name}.period"]
            offset = sysm.ticks.get(f"{c.name}.offset", 0)
            dly = [(k, out_delayed[base + k]) for k in range(len(c.outputs)) if base + k in out_delayed]
            comps.append([c, offset, period, in_idx, base, len(c.outputs), dly])
        for q, slot, _, src in delayed:
            vals[slot] = vals[src]
        plant_in_idx = []
        plant_in_default = []
        for name in plant.inputs:
            tgt = f"{PLANT}.{name}"
            plant_in_idx.append(slot_of_target.get(tgt))
            plant_in_default.append(plant.start_value(name) if hasattr(plant, "start_value") else 0.0)
        z_index = index.get(f"{PLANT}.z") if stop_on_touchdown else None

        rows: list[list] = []
        times: list[int] = []
        events: list[tuple] = []
        stop_reason = None
        error = None
        tick = 0
        next_progress = N
        plant.start(0.0)
        try:
            try:
                vals[:n_plant] = plant.get_outputs(0.0)
                self._check_finite(vals, names, 0, n_plant, 0.0, PLANT)
                while True:
                    t = tick / N
                    # 1. release delayed values due now
                    for q, slot, _, _ in delayed:
                        while q and q[0][0] <= tick:
                            vals[slot] = q.popleft()[1]
                    # 2. fire due components in dependency order
                    for entry in comps:
                        c, nxt = entry[0], entry[1]
                        if nxt != tick:
                            continue
                        out = c.step(t, [vals[i] for i in entry[3]])
                        base, n = entry[4], entry[5]
                        if len(out) != n:
                            raise SimulationError(f"{c.name}.step returned {len(out)} values for {n} outputs",
                                                  time=t, component=c.name)
                        vals[base:base + n] = out
                        self._check_finite(vals, names, base, base + n, t, c.name)
                        for k, lst in entry[6]:
                            v = out[k]
                            for d in lst:
                                d[0].append((tick + d[2], v))
                                if tick == 0:  # the source's value at t = 0 until the first release
                                    vals[d[1]] = v
                        entry[1] = nxt + entry[2]
                        if c.stop_request and stop_reason is None:
                            stop_reason = c.stop_request
                    # 3. hold the plant inputs until the next event
                    u = [plant_in_default[i] if j is None else vals[j] for i, j in enumerate(plant_in_idx)]
                    plant.set_inputs(u, t)
                    rows.append(vals[:])
                    times.append(tick)
                    if stop_reason is not None:
                        break
                    if tick >= end_tick:
                        stop_reason = "end_time"
                        break
                    # 4. step the plant exactly to the next event
                    nxt = end_tick
                    for entry in comps:
                        if entry[1] < nxt:
                            nxt = entry[1]
                    for q, _, _, _ in delayed:
                        if q and q[0][0] < nxt:
                            nxt = q[0][0]
                    plant.do_step(t, (nxt - tick) / N)
                    tick = nxt
                    t = tick / N
                    vals[:n_plant] = plant.get_outputs(t)
                    self._check_finite(vals, names, 0, n_plant, t, PLANT)
                    if progress is not None and tick >= next_progress:
                        progress(t)
                        next_progress = (tick // N + 1) * N
                    if z_index is not None and vals[z_index] <= 0.0:
                        rows.append(vals[:])
                        times.append(tick)
                        stop_reason = "touchdown"
                        break
            except SimulationError as exc:
                stop_reason = "error"
                error = {"message": str(exc), "time": exc.time, "component": exc.component,
                         "signal": exc.signal}
        finally:
            plant.close()
            for c in sysm.components:
                for (te, kind, details) in c.events:
                    events.append((te, c.name, kind, details))
        events.sort(key=lambda e: e[0])
        meta = dict(metadata or {})
        meta.setdefault("ticks_per_second", N)
        if hasattr(plant, "token"):
            meta.setdefault("fmu_token", plant.token)
        if hasattr(plant, "path"):
            meta.setdefault("fmu", str(plant.path))
        return Result.from_rows(times, N, rows, names, units, events=events, stop_reason=stop_reason,
                                error=error, metadata=meta)

    @staticmethod
    def _check_finite(vals, names, lo, hi, t, component):
        for i in range(lo, hi):
            v = vals[i]
            if not (v - v == 0.0):  # false for nan and +-inf, fast
                raise SimulationError(f"{names[i]} = {v} at t = {t:.6g} s (from {component})",
                                      time=t, component=component, signal=names[i])
