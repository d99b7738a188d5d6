"""The hot loops: execute a compiled :class:`~pyco.master.schedule.Schedule`.

Each loop knows the schedule, the plant and the observers' hooks (see
:mod:`pyco.master.observers`) and nothing else: no names are looked up, nothing
is built, and nothing is recorded except through ``sampled``.  Both return the
stop reason; a :class:`~pyco.errors.SimulationError` (an FMU status above
warning, a component returning the wrong number of values, NaN or inf in any
signal) propagates to the caller with its time, component and signal.
"""

from __future__ import annotations

from collections import deque
from operator import itemgetter

from ..errors import SimulationError
from .schedule import Fire, Schedule
from .system import PLANT


def _getter(slots, defaults=None):
    """A function ``values -> tuple`` of the values at ``slots`` (``None``: the default there)."""
    if defaults is not None and any(j is None for j in slots):
        pairs = list(zip(slots, defaults, strict=True))
        return lambda v: [d if j is None else v[j] for j, d in pairs]
    if not slots:
        return lambda v: ()
    if len(slots) == 1:
        i = slots[0]
        return lambda v: (v[i],)
    return itemgetter(*slots)


def _not_finite(values, lo, hi, names, t, component) -> None:
    """Raise for the first NaN or inf in ``values[lo:hi]`` (the loops call it only when the sum is not finite)."""
    for i in range(lo, hi):
        v = values[i]
        if not (v - v == 0.0):  # false for nan and +-inf
            raise SimulationError(
                f"{names[i]} = {v} at t = {t:.6g} s (from {component})", time=t, component=component, signal=names[i]
            )


def _wrong_length(f: Fire, out, t) -> SimulationError:
    c = f.comp
    return SimulationError(f"{c.name}.step returned {len(out)} values for {f.n} outputs", time=t, component=c.name)


def _prepare(schedule: Schedule):
    for f in schedule.fires:
        f.next_tick = f.first_tick
        f.get = _getter(f.inputs)
    for line in schedule.lines:
        line.queue = deque()
    return _getter(schedule.plant_inputs, schedule.plant_defaults)


def run_pyco(schedule: Schedule, plant, values: list, sampled, stepped) -> str:
    """Event-driven exchange (``"pyco"``): the plant stepped from event to event."""
    N, end_tick, n_plant, names = schedule.ticks_per_second, schedule.end_tick, schedule.n_plant, schedule.names
    fires, lines = schedule.fires, schedule.lines
    plant_u = _prepare(schedule)
    set_inputs, do_step, get_outputs = plant.set_inputs, plant.do_step, plant.get_outputs
    stop_reason = None
    tick = 0
    values[:n_plant] = get_outputs(0.0)
    s = sum(values[:n_plant])
    if s - s != 0.0:
        _not_finite(values, 0, n_plant, names, 0.0, PLANT)
    while True:
        t = tick / N
        for line in lines:  # 1. release the delayed values due now
            q = line.queue
            while q and q[0][0] <= tick:
                values[line.slot] = q.popleft()[1]
        for f in fires:  # 2. fire the due components in dependency order
            if f.next_tick != tick:
                continue
            out = f.step(t, f.get(values))
            if len(out) != f.n:
                raise _wrong_length(f, out, t)
            values[f.base : f.end] = out
            s = sum(out)
            if s - s != 0.0:
                _not_finite(values, f.base, f.end, names, t, f.comp.name)
            for k, delayed in f.delayed:
                v = out[k]
                for line in delayed:
                    line.queue.append((tick + line.ticks, v))
                    if tick == 0:  # the source's value at t = 0 until the first release
                        values[line.slot] = v
            f.next_tick = tick + f.period
            if f.comp.stop_request and stop_reason is None:
                stop_reason = f.comp.stop_request
        set_inputs(plant_u(values), t)  # 3. hold the plant inputs until the next event
        for fn in sampled:
            fn(tick, values)
        if stop_reason is not None:
            return stop_reason
        if tick >= end_tick:
            return "end_time"
        nxt = end_tick  # 4. step the plant exactly to the next event
        for f in fires:
            if f.next_tick < nxt:
                nxt = f.next_tick
        for line in lines:
            if line.queue and line.queue[0][0] < nxt:
                nxt = line.queue[0][0]
        do_step(t, (nxt - tick) / N)
        tick = nxt
        t = tick / N
        values[:n_plant] = get_outputs(t)
        s = sum(values[:n_plant])
        if s - s != 0.0:
            _not_finite(values, 0, n_plant, names, t, PLANT)
        for fn in stepped:
            reason = fn(tick, values)
            if reason is not None:
                for fn2 in sampled:
                    fn2(tick, values)
                return reason


def _fast_events(table) -> tuple[list, list]:
    """Per event: the firings as plain tuples and the releases as ``(slot, popleft)``.

    In the table loop each delay line holds bare values: the table knows when
    they are due (exactly one at each release tick of the line).
    """
    fires, releases = [], []
    for ev_fires, ev_lines in zip(table.fires, table.lines, strict=True):
        fires.append(
            tuple(
                (
                    f.step,
                    f.get,
                    f.n,
                    f.base,
                    f.end,
                    tuple((k, tuple(line.queue.append for line in ls)) for k, ls in f.delayed),
                    f.comp,
                )
                for f in ev_fires
            )
        )
        releases.append(tuple((line.slot, line.queue.popleft) for line in ev_lines))
    return fires, releases


def _first_event(fires, values, names, lines) -> str | None:
    """Tick 0 of the table loop: a delayed receiver sees its source's t = 0 value at once."""
    stop_reason = None
    slot_of = {id(line.queue): line.slot for line in lines}
    for step, get, n, base, end, delayed, comp in fires:
        out = step(0.0, get(values))
        if len(out) != n:
            raise SimulationError(
                f"{comp.name}.step returned {len(out)} values for {n} outputs", time=0.0, component=comp.name
            )
        values[base:end] = out
        s = sum(out)
        if s - s != 0.0:
            _not_finite(values, base, end, names, 0.0, comp.name)
        for k, appends in delayed:
            for append in appends:
                append(out[k])
                values[slot_of[id(append.__self__)]] = out[k]
        if comp.stop_request and stop_reason is None:
            stop_reason = comp.stop_request
    return stop_reason


def run_table(schedule: Schedule, plant, values: list, sampled, stepped) -> str:
    """Event-driven exchange (``"pyco"``) through the schedule's event table (same semantics as :func:`run_pyco`).

    The events come from the table (no search for the next one); at each, only
    the components due fire and only the delay lines due release.
    """
    N, end_tick, n_plant, names = schedule.ticks_per_second, schedule.end_tick, schedule.n_plant, schedule.names
    table = schedule.table
    assert table is not None
    plant_u = _prepare(schedule)
    ev_ticks, n_all, n_prefix, length = table.ticks, len(table.ticks), table.n_prefix, table.length
    ev_fires, ev_releases = _fast_events(table)
    set_inputs, do_step, get_outputs = plant.set_inputs, plant.do_step, plant.get_outputs
    values[:n_plant] = get_outputs(0.0)
    s = sum(values[:n_plant])
    if s - s != 0.0:
        _not_finite(values, 0, n_plant, names, 0.0, PLANT)
    stop_reason = _first_event(ev_fires[0], values, names, schedule.lines)
    advance = getattr(plant, "advance", None)
    tick = j = shift = 0
    t = 0.0
    while True:
        for fn in sampled:
            fn(tick, values)
        if stop_reason is not None:
            return stop_reason
        if tick >= end_tick:
            return "end_time"
        j += 1  # 4. step the plant exactly to the next event
        if j == n_all:
            j, shift = n_prefix, shift + length
        nxt = ev_ticks[j] + shift
        fires, releases = ev_fires[j], ev_releases[j]
        if nxt >= end_tick:
            if nxt > end_tick:
                fires = releases = ()
            nxt = end_tick
        # 3. the plant inputs held from this event to the next
        if advance is not None:
            y = advance(plant_u(values), t, (nxt - tick) / N)
            tick = nxt
            t = tick / N
        else:
            set_inputs(plant_u(values), t)
            do_step(t, (nxt - tick) / N)
            tick = nxt
            t = tick / N
            y = get_outputs(t)
        values[:n_plant] = y
        s = sum(y)
        if s - s != 0.0:
            _not_finite(values, 0, n_plant, names, t, PLANT)
        for fn in stepped:
            reason = fn(tick, values)
            if reason is not None:
                for fn2 in sampled:
                    fn2(tick, values)
                return reason
        for slot, popleft in releases:  # 1. release the delayed values due now
            values[slot] = popleft()
        for step, get, n, base, end, delayed, comp in fires:  # 2. fire the due components in dependency order
            out = step(t, get(values))
            if len(out) != n:
                raise SimulationError(
                    f"{comp.name}.step returned {len(out)} values for {n} outputs", time=t, component=comp.name
                )
            values[base:end] = out
            s = sum(out)
            if s - s != 0.0:
                _not_finite(values, base, end, names, t, comp.name)
            for k, appends in delayed:
                v = out[k]
                for append in appends:
                    append(v)
            if comp.stop_request and stop_reason is None:
                stop_reason = comp.stop_request


def _fire_jacobi(due: list[Fire], values: list, t: float, names) -> str | None:
    """Fire ``due`` from the same values (all inputs read before any output is written)."""
    inputs = [f.get(values) for f in due]
    outs = [f.step(t, u) for f, u in zip(due, inputs, strict=True)]
    stop = None
    for f, out in zip(due, outs, strict=True):
        if len(out) != f.n:
            raise _wrong_length(f, out, t)
        values[f.base : f.end] = out
        s = sum(out)
        if s - s != 0.0:
            _not_finite(values, f.base, f.end, names, t, f.comp.name)
        f.next_tick += f.period
        if f.comp.stop_request and stop is None:
            stop = f.comp.stop_request
    return stop


def run_jacobi(schedule: Schedule, plant, values: list, sampled, stepped) -> str:
    """Fixed-step Jacobi exchange (``"jacobi"``): every part steps from the same communication point."""
    N, end_tick, n_plant, names = schedule.ticks_per_second, schedule.end_tick, schedule.n_plant, schedule.names
    fires, lines = schedule.fires, schedule.lines
    plant_u = _prepare(schedule)
    for line in lines:  # the source's communication-point values t_k - d .. t_k
        line.queue = deque(maxlen=line.ticks + 1)
    h = 1.0 / N
    stop_reason = None
    tick = 0
    values[:n_plant] = plant.get_outputs(0.0)
    s = sum(values[:n_plant])
    if s - s != 0.0:
        _not_finite(values, 0, n_plant, names, 0.0, PLANT)
    while True:
        t = tick / N
        for line in lines:
            line.queue.append(values[line.source])
            values[line.slot] = line.queue[0]
        for fn in sampled:
            fn(tick, values)
        if stop_reason is not None:
            return stop_reason
        if tick >= end_tick:
            return "end_time"
        plant.set_inputs(plant_u(values), t)
        due = [f for f in fires if f.next_tick == tick]
        if due:
            stop_reason = _fire_jacobi(due, values, t, names)
            if stop_reason is not None:
                return stop_reason
        plant.do_step(t, h)
        tick += 1
        t = tick / N
        values[:n_plant] = plant.get_outputs(t)
        s = sum(values[:n_plant])
        if s - s != 0.0:
            _not_finite(values, 0, n_plant, names, t, PLANT)
        for fn in stepped:
            reason = fn(tick, values)
            if reason is not None:
                stop_reason = reason
                break
