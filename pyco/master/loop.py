"""The hot loops: execute a compiled :class:`~pyco.master.schedule.Schedule`.

Each loop knows the schedule, the plant and the observers' hooks (see
:mod:`pyco.master.observers`) and nothing else: no names are looked up, nothing
is built, and nothing is recorded except through ``sampled``.  All return the
stop reason; a :class:`~pyco.errors.SimulationError` (an FMU status above
warning, a component returning the wrong number of values, NaN or inf in any
signal) propagates to the caller with its time, component and signal.

* :func:`run_table` -- ``exchange = "pyco"`` through the schedule's event table
  (the events known in advance: no search for the next one, only the parts due
  fire, only the delay lines due release);
* :func:`run_pyco` -- the same semantics finding each next event as it goes (a
  system whose event table would be too long);
* :func:`run_jacobi` -- ``exchange = "jacobi"``.

A finiteness check costs one ``sum``: a sum of finite values that is not
finite (an overflow) sends the values to :func:`_not_finite`, which checks each.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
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
    """Raise for the first NaN or inf in ``values[lo:hi]``."""
    for i in range(lo, hi):
        v = values[i]
        if not (v - v == 0.0):  # false for nan and +-inf
            raise SimulationError(
                f"{names[i]} = {v} at t = {t:.6g} s (from {component})", time=t, component=component, signal=names[i]
            )


def _wrong_length(comp, n: int, out, t) -> SimulationError:
    return SimulationError(f"{comp.name}.step returned {len(out)} values for {n} outputs", time=t, component=comp.name)


def _prepare(schedule: Schedule):
    """Reset the firings and delay lines; return the plant-input getter."""
    for f in schedule.fires:
        f.next_tick = f.first_tick
        f.get = _getter(f.inputs)
    for line in schedule.lines:
        line.queue = deque()
    return _getter(schedule.plant_inputs, schedule.plant_defaults)


def _advance_of(plant):
    """``advance(u, t, h) -> outputs at t + h``: the plant's own, or set, step and get."""
    advance = getattr(plant, "advance", None)
    if advance is not None:
        return advance
    set_inputs, do_step, get_outputs = plant.set_inputs, plant.do_step, plant.get_outputs

    def advance_by_parts(u, t, h):
        set_inputs(u, t)
        do_step(t, h)
        return get_outputs(t + h)

    return advance_by_parts


def _read_plant(values, y, n_plant, names, t) -> None:
    values[:n_plant] = y
    s = sum(y)
    if s - s != 0.0:
        _not_finite(values, 0, n_plant, names, t, PLANT)


def _start_inputs(plant, u, values, n_plant, names) -> None:
    """t = 0: set the inputs of the plant's first step and read its outputs again.

    The outputs read at start come from the FMU's initialization with its start
    inputs; the row of t = 0 must show those of the inputs the plant steps
    with from t = 0 (the effective thrust, the acceleration: a direct feedthrough),
    from the same state.  Later rows show the outputs at the end of each step.
    """
    plant.set_inputs(u, 0.0)
    _read_plant(values, plant.get_outputs(0.0), n_plant, names, 0.0)


def _stop_after_step(stepped, sampled, tick, values) -> str | None:
    """The first stop reason of the ``stepped`` hooks; its state is recorded as a last row."""
    for fn in stepped:
        reason = fn(tick, values)
        if reason is not None:
            for record in sampled:
                record(tick, values)
            return reason
    return None


# --------------------------------------------------------------------------- the table loop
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
                    tuple(f.inputs),
                )
                for f in ev_fires
            )
        )
        releases.append(tuple((line.slot, line.queue.popleft) for line in ev_lines))
    return fires, releases


def _fire_event(fires, values, t, names) -> str | None:
    """Fire the components due at an event, in dependency order; the first stop request."""
    stop = None
    for step, get, n, base, end, delayed, comp, _ in fires:
        out = step(t, get(values))
        if len(out) != n:
            raise _wrong_length(comp, n, out, t)
        values[base:end] = out
        s = sum(out)
        if s - s != 0.0:
            _not_finite(values, base, end, names, t, comp.name)
        for k, appends in delayed:
            v = out[k]
            for append in appends:
                append(v)
        if comp.stop_request and stop is None:
            stop = comp.stop_request
    return stop


def _no_event(values, t) -> None:
    return None


def _compile_event(fires, releases, names) -> Callable[[list, float], str | None]:
    """One event of the table as a function ``(values, t) -> stop request or None``.

    The releases, then each firing in dependency order, written out with the
    slots as literals: the inputs read, the outputs unpacked (a wrong number of
    values raises), each output checked finite, written to its slot and handed
    to the delay lines it feeds, the stop request read.  It does what
    :func:`_fire_event` does, without the loops and lookups.
    """
    if not fires and not releases:
        return _no_event
    env: dict = {"_wrong_length": _wrong_length, "_not_finite": _not_finite, "names": names}
    lines = ["def event(values, t):"]
    for r, (slot, popleft) in enumerate(releases):
        env[f"pop{r}"] = popleft
        lines.append(f"    values[{slot}] = pop{r}()")
    lines.append("    stop = None")
    for i, (step, _, n, base, end, delayed, comp, inputs) in enumerate(fires):
        env[f"step{i}"], env[f"comp{i}"] = step, comp
        ins = ", ".join(f"values[{j}]" for j in inputs)
        outs = [f"o{i}_{k}" for k in range(n)]
        lines.append(f"    out = step{i}(t, ({ins}{',' if ins else ''}))")
        lines.append("    try:")
        # unpacked: a wrong count raises ValueError (``() = out`` for a part without outputs, also under -O)
        lines.append(f"        {', '.join(outs)}, = out" if n else "        () = out")
        lines.append("    except (TypeError, ValueError):")
        lines.append(f"        raise _wrong_length(comp{i}, {n}, out, t) from None")
        if n:
            lines.append("    if " + " or ".join(f"{o} - {o} != 0.0" for o in outs) + ":")
            lines.append(f"        values[{base}:{end}] = out")
            lines.append(f"        _not_finite(values, {base}, {end}, names, t, comp{i}.name)")
        lines += [f"    values[{base + k}] = {o}" for k, o in enumerate(outs)]
        for k, appends in delayed:
            for a_, append in enumerate(appends):
                env[f"app{i}_{k}_{a_}"] = append
                lines.append(f"    app{i}_{k}_{a_}({outs[k]})")
        lines.append(f"    r = comp{i}.stop_request")
        lines.append("    if r and stop is None:")
        lines.append("        stop = r")
    lines.append("    return stop")
    exec(compile("\n".join(lines), f"<pyco event of {len(fires)} firings>", "exec"), env)
    return env["event"]


def _first_event(fires, values, names, lines) -> str | None:
    """Tick 0 of the table loop: a delayed receiver sees its source's t = 0 value as soon as the source fires."""
    slot_of = {id(line.queue): line.slot for line in lines}
    stop = None
    for fire in fires:
        request = _fire_event((fire,), values, 0.0, names)
        stop = request if stop is None else stop
        for _, appends in fire[5]:  # (k, appends) of the delayed outputs
            for append in appends:
                queue = append.__self__
                values[slot_of[id(queue)]] = queue[-1]
    return stop


def run_table(schedule: Schedule, plant, values: list, sampled, stepped) -> str:
    """Event-driven exchange (``"pyco"``) through the schedule's event table (the semantics of :func:`run_pyco`)."""
    N, end_tick, n_plant, names = schedule.ticks_per_second, schedule.end_tick, schedule.n_plant, schedule.names
    table = schedule.table
    assert table is not None
    plant_u = _prepare(schedule)
    ev_ticks, n_all, n_prefix, length = table.ticks, len(table.ticks), table.n_prefix, table.length
    ev_fires, ev_releases = _fast_events(table)
    events = [_compile_event(f, r, names) for f, r in zip(ev_fires, ev_releases, strict=True)]
    advance = _advance_of(plant)
    _read_plant(values, plant.get_outputs(0.0), n_plant, names, 0.0)
    stop_reason = _first_event(ev_fires[0], values, names, schedule.lines)
    _start_inputs(plant, plant_u(values), values, n_plant, names)
    tick = j = shift = 0
    t = 0.0
    while True:
        for record in sampled:
            record(tick, values)
        if stop_reason is not None:
            return stop_reason
        if tick >= end_tick:
            return "end_time"
        j += 1  # the next event; the plant steps exactly to it with the inputs held
        if j == n_all:
            j, shift = n_prefix, shift + length
        nxt, event = ev_ticks[j] + shift, events[j]
        if nxt >= end_tick:
            nxt, event = (nxt, event) if nxt == end_tick else (end_tick, _no_event)
        y = advance(plant_u(values), t, (nxt - tick) / N)
        tick = nxt
        t = tick / N
        values[:n_plant] = y
        s = sum(y)
        if s - s != 0.0:
            _not_finite(values, 0, n_plant, names, t, PLANT)
        if stepped and (reason := _stop_after_step(stepped, sampled, tick, values)) is not None:
            return reason
        stop_reason = event(values, t)  # the delayed values due now, then the components due


# --------------------------------------------------------------------------- the search loop
def _release_due(lines, values, tick) -> None:
    for line in lines:
        q = line.queue
        while q and q[0][0] <= tick:
            values[line.slot] = q.popleft()[1]


def _fire_due(fires: list[Fire], values, tick, t, names) -> str | None:
    """Fire the components due at ``tick`` in dependency order; the first stop request."""
    stop = None
    for f in fires:
        if f.next_tick != tick:
            continue
        out = f.step(t, f.get(values))
        if len(out) != f.n:
            raise _wrong_length(f.comp, f.n, out, t)
        values[f.base : f.end] = out
        s = sum(out)
        if s - s != 0.0:
            _not_finite(values, f.base, f.end, names, t, f.comp.name)
        for k, delayed in f.delayed:
            for line in delayed:
                line.queue.append((tick + line.ticks, out[k]))
                if tick == 0:  # the source's value at t = 0 until the first release
                    values[line.slot] = out[k]
        f.next_tick = tick + f.period
        if f.comp.stop_request and stop is None:
            stop = f.comp.stop_request
    return stop


def _next_event(fires, lines, end_tick) -> int:
    nxt = end_tick
    for f in fires:
        nxt = min(nxt, f.next_tick)
    for line in lines:
        if line.queue:
            nxt = min(nxt, line.queue[0][0])
    return nxt


def run_pyco(schedule: Schedule, plant, values: list, sampled, stepped) -> str:
    """Event-driven exchange (``"pyco"``): the plant stepped from event to event, each found as the loop goes.

    At an event: the delayed values due are released, the due components fire
    in dependency order, the row is recorded; the plant then steps to the next
    event (a firing, a release or the end) with its inputs held.
    """
    N, end_tick, n_plant, names = schedule.ticks_per_second, schedule.end_tick, schedule.n_plant, schedule.names
    fires, lines = schedule.fires, schedule.lines
    plant_u = _prepare(schedule)
    advance = _advance_of(plant)
    _read_plant(values, plant.get_outputs(0.0), n_plant, names, 0.0)
    _release_due(lines, values, 0)
    stop_reason = _fire_due(fires, values, 0, 0.0, names)
    _start_inputs(plant, plant_u(values), values, n_plant, names)
    tick = 0
    while True:
        for record in sampled:
            record(tick, values)
        if stop_reason is not None:
            return stop_reason
        if tick >= end_tick:
            return "end_time"
        nxt = _next_event(fires, lines, end_tick)
        y = advance(plant_u(values), tick / N, (nxt - tick) / N)
        tick = nxt
        t = tick / N
        _read_plant(values, y, n_plant, names, t)
        if stepped and (reason := _stop_after_step(stepped, sampled, tick, values)) is not None:
            return reason
        _release_due(lines, values, tick)
        stop_reason = _fire_due(fires, values, tick, t, names)


# --------------------------------------------------------------------------- Jacobi
def _fire_jacobi(due: list[Fire], values: list, t: float, names) -> str | None:
    """Fire ``due`` from the same values (all inputs read before any output is written)."""
    inputs = [f.get(values) for f in due]
    outs = [f.step(t, u) for f, u in zip(due, inputs, strict=True)]
    stop = None
    for f, out in zip(due, outs, strict=True):
        if len(out) != f.n:
            raise _wrong_length(f.comp, f.n, out, t)
        values[f.base : f.end] = out
        s = sum(out)
        if s - s != 0.0:
            _not_finite(values, f.base, f.end, names, t, f.comp.name)
        f.next_tick += f.period
        if f.comp.stop_request and stop is None:
            stop = f.comp.stop_request
    return stop


def _shift_lines(lines, values) -> None:
    """A communication point of the Jacobi exchange: each delay line takes its source's value and
    its slot shows the value of ``ticks`` points before (the oldest in its window)."""
    for line in lines:
        line.queue.append(values[line.source])
        values[line.slot] = line.queue[0]


def run_jacobi(schedule: Schedule, plant, values: list, sampled, stepped) -> str:
    """Fixed-step Jacobi exchange (``"jacobi"``): every part steps from the same communication point.

    At tick k the values are those of the communication point t_k (the plant's
    state after its step to t_k, the parts' outputs of their firings before k,
    the delayed slots the source's value at t_k - d); the row is recorded, the
    plant's inputs are set from them, the due parts fire from them, and the
    plant steps one tick, from t_k to exactly t_{k+1} (``h = t_{k+1} - t_k``).
    """
    N, end_tick, n_plant, names = schedule.ticks_per_second, schedule.end_tick, schedule.n_plant, schedule.names
    fires, lines = schedule.fires, schedule.lines
    plant_u = _prepare(schedule)
    advance = _advance_of(plant)
    for line in lines:  # the source's communication-point values t_k - d .. t_k
        line.queue = deque(maxlen=line.ticks + 1)
    _read_plant(values, plant.get_outputs(0.0), n_plant, names, 0.0)
    _shift_lines(lines, values)
    u = plant_u(values)
    _start_inputs(plant, u, values, n_plant, names)
    tick = 0
    while True:
        t = tick / N
        for record in sampled:
            record(tick, values)
        if tick >= end_tick:
            return "end_time"
        due = [f for f in fires if f.next_tick == tick]
        if due and (stop := _fire_jacobi(due, values, t, names)) is not None:
            return stop
        # the step ends on the next communication point: h = t_{k+1} - t_k in floating point, as
        # libcosim steps (1/N from t_k can miss t_{k+1} by an ulp; the loop amplifies it)
        y = advance(u, t, (tick + 1) / N - t)
        tick += 1
        _read_plant(values, y, n_plant, names, tick / N)
        for fn in stepped:
            reason = fn(tick, values)
            if reason is not None:
                _shift_lines(lines, values)
                for record in sampled:
                    record(tick, values)
                return reason
        _shift_lines(lines, values)
        u = plant_u(values)
