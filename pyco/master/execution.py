"""The execution of a run: compile the schedule, start the plant, loop, assemble the result."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..errors import SimulationError, SystemBuildError
from ..recorder import Recorder
from ..results import Result
from ..timebase import to_ticks
from .loop import run_jacobi, run_pyco, run_table
from .observers import Observer, Progress, StopConditions, hooks
from .schedule import Schedule, compile_schedule
from .system import StopBelow, System


def _error(exc: SimulationError) -> dict:
    return {"message": str(exc), "time": exc.time, "component": exc.component, "signal": exc.signal}


def _loop_of(schedule: Schedule):
    if schedule.exchange == "jacobi":
        return run_jacobi
    return run_table if schedule.table is not None else run_pyco


class Master:
    """Runs a :class:`~pyco.master.system.System` (the semantics: :mod:`pyco.master`)."""

    def __init__(self, system: System):
        self.system = system

    def schedule(self, end_time: float, *, stops: Sequence[StopBelow] = (), exchange: str = "pyco") -> Schedule:
        """The compiled, checked schedule of a run to ``end_time`` (resets the components)."""
        if not (isinstance(end_time, (int, float)) and math.isfinite(end_time) and end_time > 0):
            raise SystemBuildError(f"end_time must be a positive number of seconds, got {end_time!r}")
        end_tick = to_ticks(end_time, self.system.ticks_per_second, "end_time")
        return compile_schedule(self.system, end_tick, stops=stops, exchange=exchange)

    def run(
        self,
        end_time: float,
        *,
        stops: Sequence[StopBelow] = (),
        recorder: Recorder | None = None,
        metadata: dict | None = None,
        progress=None,
        exchange: str = "pyco",
        observers: Sequence = (),
    ) -> Result:
        """Simulate from 0 to ``end_time`` seconds (or an earlier stop).

        Parameters
        ----------
        end_time : float
            Seconds; must be a whole number of ticks.
        stops : sequence of StopBelow
            Stop conditions checked after every plant step (e.g. ``[touchdown()]``).
        recorder : Recorder, optional
            Where the values at every event go (default: a new in-memory
            :class:`~pyco.recorder.Recorder`; a :class:`~pyco.recorder.Recorder`
            with a ``path`` streams its blocks to that file).
        metadata : dict, optional
            Stored in the result (scenario, seed, ...).
        progress : callable, optional
            Called as ``progress(t)`` about every simulated second.
        exchange : {"pyco", "jacobi"}
            The exchange semantics (:mod:`pyco.master.schedule`).
        observers : sequence of Observer, optional
            More observers (:mod:`pyco.master.observers`), after the recorder.

        Returns
        -------
        Result
            Every signal at every event, the main signals, ``stop_reason`` and, on error, ``error``.
        """
        schedule = self.schedule(end_time, stops=stops, exchange=exchange)
        recorder = Recorder() if recorder is None else recorder
        before = [Progress(progress)] if progress is not None else []
        stop = [StopConditions(schedule.stops)] if schedule.stops else []
        everyone: list[Observer | Recorder] = [*before, *stop, recorder, *observers]
        for o in everyone:
            o.start(schedule.names, schedule.ticks_per_second)
        try:
            stop_reason, error = self._loop(schedule, hooks(everyone, "sampled"), hooks(everyone, "stepped"))
        except BaseException:
            for abort in hooks(everyone, "abort"):
                abort()
            raise
        for o in everyone:
            o.finish()
        return self._result(schedule, recorder, stop_reason, error, metadata)

    def _loop(self, schedule: Schedule, sampled, stepped) -> tuple[str, dict | None]:
        """Start the plant, run the loop, close the plant and the components (always).

        A failure to close is the run's error."""
        plant = self.system.plant
        values = list(schedule.initial)
        stop_reason, error = "error", None
        try:
            plant.start(0.0)
            stop_reason = _loop_of(schedule)(schedule, plant, values, sampled, stepped)
        except SimulationError as exc:
            error = _error(exc)
        finally:
            for close in [plant.close, *(c.close for c in self.system.components if hasattr(c, "close"))]:
                try:
                    close()
                except SimulationError as exc:
                    if error is None:
                        stop_reason, error = "error", _error(exc)
                    else:
                        error["message"] += f"; and then: {exc}"
        return stop_reason, error

    def _result(self, schedule: Schedule, recorder, stop_reason, error, metadata) -> Result:
        sysm, plant = self.system, self.system.plant
        events = sorted(
            ((te, c.name, kind, details) for c in sysm.components for (te, kind, details) in c.events),
            key=lambda e: e[0],
        )
        meta = dict(metadata or {})
        meta.setdefault("ticks_per_second", schedule.ticks_per_second)
        if schedule.exchange != "pyco":
            meta.setdefault("exchange", schedule.exchange)
        if hasattr(plant, "token"):
            meta.setdefault("fmu_token", plant.token)
        if hasattr(plant, "path"):
            meta.setdefault("fmu", str(plant.path))
        return Result(
            recorder.store(),
            schedule.ticks_per_second,
            None,
            schedule.units,
            events=events,
            stop_reason=stop_reason,
            error=error,
            metadata=meta,
            main=sysm.main,
            aliases={t: s for t, s in sysm.target_source.items() if t != s},
            settings=sysm.settings,
        )
