"""What an experiment gets: output folder, ``quick``, ``jobs``, progress meters, sweeps."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..paths import scenario_dir
from ..sweep import run_sweep, run_timeseries

SCENARIOS = scenario_dir()
PAPER = SCENARIOS / "paper"


class _NoMeter:
    def update(self, done):
        pass

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        pass


class Context:
    """The output folder, ``quick``, ``jobs`` and progress meters of a reproduction.

    ``progress``, if given, is a factory ``progress(desc, total, unit)`` of objects with
    ``update(done)`` and ``close()`` (the CLI's bar or plain lines); the library prints nothing.
    """

    def __init__(self, out: Path, quick: bool, jobs, progress=None):
        self.out, self.quick, self.jobs = Path(out), quick, jobs
        self._progress = progress

    def meter(self, desc, total, unit):
        return self._progress(desc, total, unit) if self._progress is not None else _NoMeter()

    def sweep_dir(self, name: str) -> Path:
        return self.out / name / "runs"

    def sweep(self, name, scenario, quick_overrides=(), overrides=()) -> dict:
        """Run (or resume) the sweep of ``scenario`` into ``<out>/<name>/runs``."""
        ov = list(overrides) + (list(quick_overrides) if self.quick else [])
        meter = None

        def progress(done, total):
            nonlocal meter
            if meter is None:
                meter = self.meter(name, total, "runs")
            meter.update(done)

        try:
            return run_sweep(  # an earlier reproduction's other grid (--quick or not) is replaced
                scenario, self.sweep_dir(name), jobs=self.jobs, overrides=ov, progress=progress, overwrite=True
            )
        finally:
            if meter is not None:
                meter.close()

    def timeseries(self, name: str, run_id: str, names=None) -> dict:
        """A run's kept time series, through the sweep's API."""
        return run_timeseries(self.sweep_dir(name), run_id, names)


def column(rows, key) -> np.ndarray:
    """The values of ``key`` in sweep rows as floats (missing: nan)."""
    out = []
    for r in rows:
        v = r.get(key)
        try:
            out.append(float(v))
        except (TypeError, ValueError):
            out.append(np.nan)
    return np.array(out)


def failed(rows, ok, keys, why) -> list[dict]:
    """The runs for which ``ok(row)`` is false: their swept values, stop and final state.

    A run stopped as ``runaway`` (it left its experiment's envelope, see
    :mod:`pyco.components.envelope`) is listed as "ran away", with the state that caused it.
    """
    out = []
    for r in rows:
        if ok(r):
            continue
        away = r.get("stop_reason") == "runaway"
        out.append(
            {
                "values": {k.split(".")[-1]: r.get(k) for k in keys if k in r},
                "stop_reason": r.get("stop_reason"),
                "end_time": r.get("end_time"),
                "final_height": r.get("final_height"),
                "final_vz": r.get("final_vz"),
                "final_gain": r.get("final_gain"),
                "why": "ran away" if away else why(r),
                "runaway": (r.get("runaway") or "the run left its envelope") if away else None,
                "error": r.get("error") or None,
            }
        )
    return out
