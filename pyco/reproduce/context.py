"""What an experiment gets: output folder, ``quick``, ``jobs``, progress meters, sweeps."""

from __future__ import annotations

from collections.abc import Callable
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
        #: every sweep run so far: folder -> (rows, the test of a run that reached its goal)
        self.sweeps: dict[str, tuple[list[dict], Callable[[dict], bool]]] = {}

    def meter(self, desc, total, unit):
        return self._progress(desc, total, unit) if self._progress is not None else _NoMeter()

    def sweep_dir(self, name: str) -> Path:
        return self.out / name / "runs"

    def sweep(self, name, scenario, quick_overrides=(), overrides=(), ok=None) -> dict:
        """Run (or resume) the sweep of ``scenario`` into ``<out>/<name>/runs``.

        ``ok(row)``: whether a run reached its goal (default :func:`reached`); every run that did
        not is listed among its experiment's failed runs (see :func:`unlisted_failures`).  Each row
        carries its folder as ``"sweep"``.
        """
        ov = list(overrides) + (list(quick_overrides) if self.quick else [])
        meter = None

        def progress(done, total):
            nonlocal meter
            if meter is None:
                meter = self.meter(name, total, "runs")
            meter.update(done)

        try:
            res = run_sweep(  # an earlier reproduction's other grid (--quick or not) is replaced
                scenario, self.sweep_dir(name), jobs=self.jobs, overrides=ov, progress=progress, overwrite=True
            )
        finally:
            if meter is not None:
                meter.close()
        for r in res["rows"]:
            r["sweep"] = name
        self.sweeps[name] = (res["rows"], ok or reached)
        return res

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


#: the stops of a run that reached its goal: a hover converged, a landing landed, a detector fired
GOALS = ("converged", "final_landing", "touchdown", "detector")


def reached(row) -> bool:
    """Whether a sweep's run reached its goal (:data:`GOALS`)."""
    return row.get("stop_reason") in GOALS


def detected(row) -> bool:
    """Whether a detection sweep's run detected the oscillation."""
    return row.get("detection_height") is not None


def owns(experiment: str, folder: str) -> bool:
    """Whether a sweep folder is ``experiment``'s: named ``<experiment>`` or ``<experiment>_<variant>``."""
    return folder == experiment or folder.startswith(experiment + "_")


def unlisted_failures(experiment: str, sweeps: dict, listed) -> list[dict]:
    """The failed runs of ``experiment``'s sweeps that its record does not list (by folder and run id)."""
    seen = {(f.get("sweep"), f.get("run_id")) for f in listed}
    out = []
    for folder, (rows, ok) in sweeps.items():
        if not owns(experiment, folder):
            continue
        todo = [r for r in rows if not ok(r) and (folder, r.get("run_id")) not in seen]
        keys = [k for k in todo[0] if "." in k or k == "seed"] if todo else []
        out += failed(todo, lambda r: False, keys, lambda r, f=folder: f"did not reach its goal (sweep {f})")
    return out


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
                "sweep": r.get("sweep"),
                "run_id": r.get("run_id"),
            }
        )
    return out
