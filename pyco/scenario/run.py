"""Running a scenario: build its system, declare its stops, run the master, return the result."""

from __future__ import annotations

from ..errors import ScenarioError, SystemBuildError
from ..master import Master, touchdown
from ..recorder import Recorder
from ..results import Result
from ..timebase import to_ticks


def _override_text(ov) -> str:
    if isinstance(ov, str):
        return ov
    keys, value = ov
    return f"{'.'.join(keys)}={value!r}"


def run(scn, progress=None, *, recorder: Recorder | None = None) -> Result:
    """Build and run a scenario; return its :class:`~pyco.results.Result`.

    Parameters
    ----------
    scn : Scenario
    progress : callable, optional
        Called as ``progress(t)`` about every simulated second.
    recorder : Recorder, optional
    """
    from .wiring import build

    system = build(scn)
    try:
        to_ticks(scn.run.end_time, system.ticks_per_second, "end_time")
    except SystemBuildError:
        raise ScenarioError(
            f"{scn.where}: [run] end_time: got {scn.run.end_time!r} s, expected a whole number of "
            f"ticks of 1/{system.ticks_per_second} s"
        ) from None
    stops = [touchdown("plant.z")] if scn.run.stop_on_touchdown else []
    meta = {
        "scenario": scn.name,
        "scenario_file": str(scn.path) if scn.path else None,
        "seed": scn.seed,
        "overrides": [_override_text(o) for o in scn.overrides],
        "parameters": dict(scn.plant.parameters),
    }
    return Master(system).run(
        scn.run.end_time,
        stops=stops,
        recorder=recorder,
        metadata=meta,
        progress=progress,
        exchange=scn.run.exchange,
    )
