"""Parameter sweeps: a grid over scenario keys, run in parallel, resumable.

A scenario's ``[sweep]`` table defines the grid::

    [sweep]
    "controller.gain" = [10, 30, 50]
    "plant.parameters.wind_mean" = {start = -3, stop = 3, step = 0.5}
    seeds = [1, 2]                       # optional: run.seed values
    fit = {x = "detection_gain", y = "detection_height"}   # optional: y = a x + b
    timeseries = false                   # optional: also keep each run's timeseries.csv

The runs are the Cartesian product in the order the keys are written (the
last key varies fastest).  Each run is independent and deterministic, so the
same grid gives the same ``sweep.csv`` whether it runs in one process, in a
pool of ``--jobs`` processes or on a Dask cluster (``--scheduler``).  Every run
writes ``runs/<id>/summary.json`` atomically when it finishes; a sweep that is
started again skips the runs whose summary exists (and whose settings match),
so an interrupted sweep resumes without redoing finished work.  A run that
fails is recorded with its error and does not stop the others.

Before the first run every grid point is validated, and every bad point is
reported at once.  The output folder is locked while the sweep runs.  On an
interrupt (SIGINT, SIGTERM or SIGHUP) the workers are stopped and ``sweep.csv``
is written with every run that finished; a second interrupt ends at once.  A
resume reruns the points whose summary cannot be read (with a warning) and,
with ``retry_failed``, the points that failed.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import shutil
import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import PycoError, ScenarioError, printable
from .parts import all_parts
from .results import final_values, write_atomic
from .safeio import UnreadableFile, kind_of, read_json
from .scenario.schema import MAX_POINTS, MIN_FIT_POINTS

#: pyco's own summary fields in sweep.csv: the first columns ...
_HEAD = ("stop_reason", "end_time")
#: ... and the final values declared as columns (:class:`pyco.parts.FinalValue`) and the error, placed
#: before the columns of the parts of order >= TAIL_ORDER (the envelope's runaway), where they have always been
TAIL_ORDER = 85
_FINAL_COLUMNS = tuple(f for f in final_values() if f.column)
_TAIL = (*(f.name for f in _FINAL_COLUMNS), "error")
_CORE_NUMERIC = ("end_time", *(f.name for f in _FINAL_COLUMNS))


def _columns() -> tuple[tuple[str, str], ...]:
    """``(name, kind)`` of every column of sweep.csv after the swept keys (:class:`pyco.parts.SummaryField`)."""

    def own(names):
        return [(n, "number" if n in _CORE_NUMERIC else "message" if n == "error" else "value") for n in names]

    cols = own(_HEAD)
    parts = all_parts()
    for p in [p for p in parts if p.order < TAIL_ORDER]:
        cols += [(f.name, f.kind) for f in p.fields if f.column]
    cols += own(_TAIL)
    for p in [p for p in parts if p.order >= TAIL_ORDER]:
        cols += [(f.name, f.kind) for f in p.fields if f.column]
    return tuple(cols)


def _required_by_stop() -> tuple[tuple[str, str], ...]:
    """``(stop reason, field)``: a summary with that stop reason has that field."""
    return tuple((f.stop_reason, f.name) for p in all_parts() for f in p.fields if f.stop_reason)


#: summary fields written to sweep.csv (beside the swept values): pyco's and the parts'
SUMMARY_FIELDS = tuple(name for name, _ in _columns())
_SPECIAL = ("seeds", "fit", "timeseries")
#: the main signal whose unit a numeric summary field has (the field is that signal's value at an
#: event or at the end; its unit is read from each run's ``summary.json`` ``units``)
FIELD_SIGNALS = {
    "end_time": "time",
    **{f.name: f.signal for f in _FINAL_COLUMNS},
    **{f.name: f.unit_of for p in all_parts() for f in p.fields if f.unit_of and f.column},
}
#: a row's units while the sweep runs (taken out before the row is shown or returned)
_UNITS = "_units"


@dataclass(frozen=True)
class RunSpec:
    """One point of the grid: its id, the overrides and where its results go."""

    index: int
    run_id: str
    values: tuple  # ((key, value), ...)

    @property
    def overrides(self):
        return [(k.split("."), v) for k, v in self.values]


#: numeric summary fields (a number or null in a summary; what a fit may use beside the swept keys)
NUMERIC_FIELDS = tuple(name for name, kind in _columns() if kind == "number")
#: true/false summary fields (or null)
BOOL_FIELDS = tuple(name for name, kind in _columns() if kind == "bool")


def _scalar_problem(value, depth=0) -> str | None:
    """Why ``value`` cannot be a swept value (a date, a time, a non-finite number, deep nesting), or None."""
    if isinstance(value, (bool, str, int)):
        return None
    if isinstance(value, float):
        return None if math.isfinite(value) else f"got {value!r}, expected a finite number"
    if isinstance(value, (list, dict)) and depth < 4:
        for v in value.values() if isinstance(value, dict) else value:
            why = _scalar_problem(v, depth + 1)
            if why:
                return why
        return None
    if isinstance(value, (list, dict)):
        return "got values nested deeper than 4 levels"
    return f"got a {type(value).__name__} ({printable(str(value))}), expected a number, string, boolean or list"


def _grid_values(key, spec, where):
    name = printable(repr(key))
    if isinstance(spec, list):
        if not spec:
            raise ScenarioError(f"{where} {name}: expected a non-empty list")
        if len(spec) > MAX_POINTS:
            raise ScenarioError(f"{where} {name}: {len(spec)} values, expected at most {MAX_POINTS} grid points")
        for v in spec:
            why = _scalar_problem(v)
            if why:
                raise ScenarioError(f"{where} {name}: {why}")
        return list(spec)
    if isinstance(spec, dict):
        unknown = set(spec) - {"start", "stop", "step"}
        if unknown or not {"start", "stop", "step"} <= set(spec):
            shown = ", ".join(printable(repr(k)) for k in sorted(map(str, spec)))
            raise ScenarioError(f"{where} {name}: expected {{start, stop, step}}, got {{{shown}}}")
        start, stop, step = spec["start"], spec["stop"], spec["step"]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (start, stop, step)):
            got = ", ".join(f"{k} = {printable(repr(spec[k]))}" for k in ("start", "stop", "step"))
            raise ScenarioError(f"{where} {name}: expected numbers start, stop, step, got {got}")
        if not all(math.isfinite(v) for v in (start, stop, step)) or not step > 0 or stop < start:
            raise ScenarioError(
                f"{where} {name}: got start = {start!r}, stop = {stop!r}, step = {step!r}, "
                "expected finite numbers with step > 0 and stop >= start"
            )
        span = (float(stop) - float(start)) / float(step)  # finite: a float difference of finite floats / step > 0
        if not math.isfinite(span) or span + 1 > MAX_POINTS:
            count = "more than 1e308" if not math.isfinite(span) else f"{math.floor(span + 1e-9) + 1:.0f}"
            raise ScenarioError(f"{where} {name}: {count} grid points, expected at most {MAX_POINTS}")
        n = int(math.floor(span + 1e-9)) + 1
        values = [round(start + k * step, 12) for k in range(n)]
        if any(not math.isfinite(v) for v in values):  # pragma: no cover - the span check above prevents it
            raise ScenarioError(f"{where} {name}: the grid leaves the finite numbers")
        return values
    why = _scalar_problem(spec)
    if why:
        raise ScenarioError(f"{where} {name}: {why}")
    return [spec]


def parse_sweep(raw: dict, path=None) -> tuple[list[str], list[RunSpec], dict]:
    """The swept keys, the runs and the options of a scenario's ``[sweep]`` table.

    Everything is checked before any run is made: each axis (finite numbers, a positive
    step, values of a swept value's type), the number of grid points (at most
    :data:`MAX_POINTS`), ``seeds``, ``timeseries`` (a boolean) and ``fit`` (two
    numeric columns of ``sweep.csv``).
    """
    where = f"{printable(str(path or '<scenario>'))}: [sweep]"
    table = raw.get("sweep")
    if not isinstance(table, dict) or not table:
        raise ScenarioError(f"{where}: missing or empty (a sweep needs at least one key)")
    keys, axes = [], []
    for key, spec in table.items():
        if key in _SPECIAL:
            continue
        if key.count(".") < 1:
            raise ScenarioError(f"{where} {printable(repr(key))}: expected a scenario key TABLE.KEY")
        keys.append(key)
        axes.append(_grid_values(key, spec, where))
    timeseries = table.get("timeseries", False)
    if not isinstance(timeseries, bool):
        raise ScenarioError(f"{where} timeseries: got {printable(repr(timeseries))}, expected true or false")
    options = {"fit": table.get("fit"), "timeseries": timeseries}
    if "seeds" in table:
        seeds = table["seeds"]
        if not (
            isinstance(seeds, list)
            and seeds
            and len(seeds) <= MAX_POINTS
            and all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**63 for s in seeds)
        ):
            raise ScenarioError(f"{where} seeds: expected a list of integers from 0 to 2**63 - 1")
        keys.append("run.seed")
        axes.append(seeds)
    if not keys:
        raise ScenarioError(f"{where}: no swept key (a sweep needs at least one TABLE.KEY or seeds)")
    points = 1
    for axis in axes:
        points *= len(axis)
    if points > MAX_POINTS:
        raise ScenarioError(
            f"{where}: {points} grid points ({' x '.join(str(len(a)) for a in axes)}), expected at most {MAX_POINTS}"
        )
    _check_fit(options["fit"], keys, axes, where)
    runs = []
    for i, combo in enumerate(itertools.product(*axes)):
        values = tuple(zip(keys, combo, strict=True))
        h = hashlib.sha1(json.dumps(values, sort_keys=True).encode()).hexdigest()[:8]
        runs.append(RunSpec(i, f"{i:04d}-{h}", values))
    return keys, runs, options


def _check_fit(fit, keys, axes, where) -> None:
    """``fit = {x, y}`` names two numeric columns of ``sweep.csv``: a numeric summary field or swept key."""
    if fit is None:
        return
    if not (isinstance(fit, dict) and set(fit) == {"x", "y"} and all(isinstance(v, str) for v in fit.values())):
        raise ScenarioError(f'{where} fit: expected {{x = "COLUMN", y = "COLUMN"}}')
    numeric_keys = [
        k
        for k, axis in zip(keys, axes, strict=True)
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in axis)
    ]
    allowed = list(NUMERIC_FIELDS) + numeric_keys
    for axis_name in ("x", "y"):
        col = fit[axis_name]
        if col not in allowed:
            kind = "not numeric" if col in ("run_id", *SUMMARY_FIELDS, *keys) else "not a column of sweep.csv"
            raise ScenarioError(
                f"{where} fit.{axis_name}: {printable(repr(col))} is {kind}, expected one of {', '.join(allowed)}"
            )


class SweepError(PycoError):
    """The sweep ran but could not finish (a lost Dask scheduler): exit 1, finished runs kept."""

    exit_code = 1


def _describe(spec: RunSpec) -> str:
    return f"{spec.run_id} ({', '.join(f'{k}={v!r}' for k, v in spec.values)})"


def check_points(raw: dict, runs, path=None) -> None:
    """Validate every grid point before anything runs; one error that lists every problem.

    Each problem (a swept key, a value out of its bounds, an FMU parameter the
    plant does not have) is reported once, with the points it concerns.
    """
    from . import scenario as sc

    problems: dict[str, list[RunSpec]] = {}
    for spec in runs:
        try:
            sc.from_dict(raw, spec.overrides, path=path)
        except PycoError as exc:
            for line in str(exc).splitlines() or [type(exc).__name__]:
                problems.setdefault(line, []).append(spec)
    if not problems:
        return
    bad = {s.run_id for specs in problems.values() for s in specs}
    lines = [f"{path or '<scenario>'}: [sweep]: {len(bad)} of {len(runs)} grid points are invalid (nothing was run):"]
    for line, specs in problems.items():
        if len(specs) == len(runs):
            which = "every point"
        else:
            which = f"{len(specs)} point{'s' if len(specs) > 1 else ''}: " + "; ".join(map(_describe, specs[:3]))
            which += " ..." if len(specs) > 3 else ""
        lines.append(f"  {line} [{which}]")
    raise ScenarioError("\n".join(lines))


@dataclass
class SweepPlan:
    """A validated sweep: the scenario (overrides applied), its swept keys, runs and options."""

    path: str
    raw: dict
    keys: list
    runs: list
    options: dict


def plan_sweep(scenario_path, overrides=(), *, raw=None) -> SweepPlan:
    """Read a scenario, apply ``overrides`` and validate every point of its ``[sweep]`` grid."""
    from . import scenario as sc
    from .scenario.load import name_set_keys

    raw = sc.apply_overrides(raw if raw is not None else sc.read_toml(scenario_path), overrides)
    keys, runs, options = parse_sweep(raw, scenario_path)
    try:
        check_points(raw, runs, scenario_path)
    except ScenarioError as exc:  # a key a --set gave is named --set, not the file that never held it
        raise ScenarioError(name_set_keys(str(exc), scenario_path, overrides)) from None
    return SweepPlan(str(scenario_path), raw, keys, runs, options)


def run_one(scenario_path: str, raw: dict, spec: RunSpec, out_dir: str, keep_timeseries: bool) -> dict:
    """Run one grid point and write ``runs/<id>/summary.json``; never raises for a failed run."""
    from . import scenario as sc

    run_dir = Path(out_dir) / "runs" / spec.run_id
    row = {"run_id": spec.run_id, **{k: v for k, v in spec.values}}
    try:
        scn = sc.from_dict(raw, spec.overrides, path=scenario_path)
        result = sc.run(scn)
        summary = result.summary()
        if keep_timeseries:
            result.to_csv(run_dir / "timeseries.csv")
    except Exception as exc:  # a failed run is recorded, not fatal
        summary = {"stop_reason": "error", "error": {"message": f"{type(exc).__name__}: {exc}"}}
    summary["sweep"] = {"run_id": spec.run_id, "values": dict(spec.values)}
    try:
        write_atomic(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    except OSError as exc:  # a full or read-only disk: the run is lost, the sweep goes on and says why
        where = f"runs/{spec.run_id}/summary.json"
        summary = {"stop_reason": "error", "error": {"message": f"{where} not written: {exc.strerror or exc}"}}
    return _row(row, summary)


#: summary fields that are objects with a ``message``: the table shows the message
MESSAGE_FIELDS = tuple(name for name, kind in _columns() if kind == "message")


def _row(row, summary):
    for f in SUMMARY_FIELDS:
        v = summary.get(f)
        if f in MESSAGE_FIELDS and isinstance(v, dict):
            v = v.get("message")
        row[f] = v
    row[_UNITS] = _field_units(summary)
    return row


def _field_units(summary: dict) -> dict[str, str]:
    """The units of the numeric summary fields, from the summary's ``units`` (none for a failed run)."""
    units = summary.get("units")
    if not isinstance(units, dict):
        return {}
    return {f: u for f, sig in FIELD_SIGNALS.items() if isinstance(u := units.get(sig), str)}


def key_units(plan: SweepPlan) -> dict[str, str]:
    """The unit of each swept key: its scenario table's (:mod:`pyco.scenario.schema`), a plant
    parameter's the FMU's (read for the first grid point), ``""`` for none."""
    from .scenario.schema import TABLES

    out = {}
    params = None
    for k in plan.keys:
        table, _, name = k.partition(".")
        specs = TABLES[table].specs() if table in TABLES else {}
        if name in specs:
            out[k] = specs[name].unit
        elif table == "plant" and name.startswith("parameters."):
            params = _fmu_parameters(plan) if params is None else params
            var = params.get(name.removeprefix("parameters."))
            unit = var and (var.unit or (var.declaredType.unit if var.declaredType else None))
            out[k] = unit or ""
        else:
            out[k] = ""
    return out


def _fmu_parameters(plan: SweepPlan) -> dict:
    from . import scenario as sc
    from .scenario.load import plant_parameters

    try:  # by the names [plant] parameters takes (pyco's where [plant] fmu_parameters maps them)
        return plant_parameters(sc.from_dict(plan.raw, plan.runs[0].overrides, path=plan.path))
    except (PycoError, OSError):  # no FMU to read (every run then fails and says why): no unit
        return {}


def table_units(plan: SweepPlan, run_units) -> tuple[dict, dict]:
    """The unit of every column of ``sweep.csv`` and, for a column the runs disagree on, how many
    runs gave each unit (its unit is then None): ``(units, mixed)``."""
    seen: dict[str, dict[str, int]] = {}
    for given in run_units:
        for f, u in given.items():
            seen.setdefault(f, {}).setdefault(u, 0)
            seen[f][u] += 1
    units: dict[str, str | None] = {"run_id": "", **key_units(plan)}
    mixed = {}
    for f in SUMMARY_FIELDS:
        got = seen.get(f, {})
        units[f] = next(iter(got)) if len(got) == 1 else None if got else ""
        if len(got) > 1:
            mixed[f] = got
    return units, mixed


def ratio_unit(num: str, den: str) -> str:
    """The unit of ``num / den`` for units written as ``a``, ``a/b``, ``1/b``, factors joined by
    ``*`` (a denominator of several in parentheses) and powers as digits (``m/s2``); common
    factors cancel (``ratio_unit("m", "m/s") == "s"``)."""

    def powers(unit: str) -> dict[str, int]:
        top, _, bottom = unit.partition("/")
        out: dict[str, int] = {}
        for part, sign in ((top, 1), (bottom, -1)):
            for f in part.strip("()").split("*") if part else ():
                base = f.rstrip("0123456789")
                if base and base != "1":
                    out[base] = out.get(base, 0) + sign * int(f[len(base) :] or 1)
        return out

    p = powers(num)
    for base, n in powers(den).items():
        p[base] = p.get(base, 0) - n

    def text(items) -> str:
        return "*".join(b + (str(n) if n > 1 else "") for b, n in items)

    top = text((b, n) for b, n in p.items() if n > 0)
    bottom = text((b, -n) for b, n in p.items() if n < 0)
    if "*" in bottom:
        bottom = f"({bottom})"
    return (top or "1") + (f"/{bottom}" if bottom else "")


#: a run's summary.json is at most this large (a few kB in practice)
MAX_SUMMARY_BYTES = 4 * 1024 * 1024
#: JSON nested deeper than this is not a summary (pyco writes at most 5 levels)
MAX_SUMMARY_DEPTH = 32


def _field_problem(summary: dict) -> str | None:
    """Why a summary's fields are not those of a finished run, or None."""
    reason = summary.get("stop_reason")
    if "stop_reason" not in summary:
        return "has no stop_reason"
    if not (isinstance(reason, str) and reason.isidentifier()):
        return f"has stop_reason {printable(repr(reason))}, expected the name of a stop reason"
    end = summary.get("end_time")
    if not (isinstance(end, (int, float)) and not isinstance(end, bool) and math.isfinite(end)):
        return f"has end_time {printable(repr(end))}, expected a finite number"
    for f in NUMERIC_FIELDS:
        v = summary.get(f)
        if v is not None and not (isinstance(v, (int, float)) and not isinstance(v, bool)):
            return f"has {f} {printable(repr(v))[:80]}, expected a number or null"
    for f in SUMMARY_FIELDS:  # any other field of the table: a plain value (a table cell), not a list or object
        v = summary.get(f)
        if f not in NUMERIC_FIELDS and f not in MESSAGE_FIELDS and isinstance(v, (list, dict)):
            return f"has {f} {printable(repr(v))[:80]}, expected a plain value"
    for f in BOOL_FIELDS:
        v = summary.get(f)
        if v is not None and not isinstance(v, bool):
            return f"has {f} {printable(repr(v))[:80]}, expected true, false or null"
    for f in MESSAGE_FIELDS:
        v = summary.get(f)
        if v is not None and not (isinstance(v, dict) and isinstance(v.get("message"), str)):
            return f"has {'an' if f[0] in 'aeiou' else 'a'} {f} that is not {{message = TEXT, ...}}"
    for why, f in _required_by_stop():
        if reason == why and summary.get(f) is None:
            return f'has stop_reason "{why}" without its {f} entry'
    err = summary.get("error")
    if reason == "error" and err is None:
        return 'has stop_reason "error" without an error'
    return None


def _load_done(out_dir: Path, spec: RunSpec):
    """``(row, None)`` for a finished point, ``(None, None)`` for one not run, ``(None, why)`` if unreadable.

    The summary is read bounded (a regular file of at most :data:`MAX_SUMMARY_BYTES`, JSON
    nested at most :data:`MAX_SUMMARY_DEPTH` levels) and its fields are checked by type; a
    FIFO, a device, a folder or a summary of other fields is unreadable, never waited on.
    """
    where = f"runs/{spec.run_id}/summary.json"
    run_dir = out_dir / "runs" / spec.run_id
    kind = kind_of(run_dir)
    if kind is None:
        return None, None
    if kind != "folder":
        return None, f"runs/{spec.run_id} is a {kind}, not a folder"
    p = run_dir / "summary.json"
    if kind_of(p) is None:
        return None, None
    try:
        summary = read_json(p, limit=MAX_SUMMARY_BYTES, max_depth=MAX_SUMMARY_DEPTH, what="summary")
    except UnreadableFile as exc:
        return None, f"{where} {_why(exc.why)}"
    if not isinstance(summary, dict):
        return None, f"{where} holds a JSON {type(summary).__name__}, not an object"
    sweep = summary.get("sweep")
    if not isinstance(sweep, dict) or sweep.get("values") != dict(spec.values):
        return None, f"{where} belongs to another point"
    problem = _field_problem(summary)
    if problem:
        return None, f"{where} {problem}"
    return _row({"run_id": spec.run_id, **dict(spec.values)}, summary), None


def _why(text: str) -> str:
    return text if text.startswith(("is ", "has ", "holds ")) else f"is unreadable: {text}"


def _set_aside(path: Path) -> Path | None:
    """Rename ``path`` (a damaged file, folder or link) to ``<name>.unreadable-<k>`` beside it; return that."""
    if kind_of(path) is None:
        return None
    k = 1
    while kind_of(path.parent / f"{path.name}.unreadable-{k}") is not None:
        k += 1
    target = path.parent / f"{path.name}.unreadable-{k}"
    try:
        os.rename(path, target)
    except OSError as exc:
        raise SweepError(
            f"{printable(str(path))}: damaged and cannot be moved aside ({exc.strerror or exc}); remove it"
        ) from None
    return target


class _Lock:
    """``<out>/.sweep.lock`` held (``flock``) while a sweep runs: one sweep per folder."""

    def __init__(self, out: Path):
        self.path = out / ".sweep.lock"
        self.fd: int | None = None

    def __enter__(self):
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX: no lock
            return self
        kind = kind_of(self.path)
        if kind not in (None, "file") or os.path.islink(self.path):
            raise PycoError(
                f"--out {printable(str(self.path.parent))}: .sweep.lock is a {kind or 'link'}, expected a regular "
                "file; remove it (no sweep runs on this folder while it is one)"
            )
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0), 0o644)
        except OSError as exc:
            raise PycoError(
                f"--out {printable(str(self.path.parent))}: cannot open .sweep.lock ({exc.strerror or exc})"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.read(fd, 32).decode(errors="replace").strip()
            except OSError:
                holder = ""
            os.close(fd)
            holder = holder if holder.isdigit() else ""
            raise PycoError(
                f"--out {printable(str(self.path.parent))}: another sweep{f' (pid {holder})' if holder else ''} "
                f"is running on this folder; wait for it to end or give another --out"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd = fd
        return self

    def __exit__(self, *exc):
        if self.fd is not None:
            os.close(self.fd)  # releases the lock
            self.fd = None


# --------------------------------------------------------------------------- the sweep folder
#: ``sweep.json``: which sweep a folder holds (written when a sweep starts in it)
MANIFEST = "sweep.json"
#: what a sweep writes into its folder (what --overwrite replaces)
SWEEP_FILES = ("sweep.csv", "fit.json", MANIFEST, "runs")


def manifest(plan: SweepPlan) -> dict:
    """The identity of a sweep: its scenario file, the settings besides the grid, the grid."""
    settings = {k: v for k, v in plan.raw.items() if k != "sweep"}
    # the fit reads the table and may change; whether runs keep their time series may not
    options = {"timeseries": bool(plan.options.get("timeseries"))}

    def digest(value) -> str:
        return hashlib.sha1(json.dumps(value, sort_keys=True, default=str).encode()).hexdigest()[:16]

    return {
        "scenario_file": os.path.abspath(plan.path),
        "settings": digest(settings),
        "keys": list(plan.keys),
        "points": len(plan.runs),
        "grid": digest([r.run_id for r in plan.runs]),
        "options": digest(options),
    }


def _refusal(out: Path, what: str) -> PycoError:
    return PycoError(
        f"--out {printable(str(out))}: holds {what}; nothing was changed "
        "(give another --out, or add --overwrite to replace it)"
    )


def check_sweep_folder(out, plan: SweepPlan, *, overwrite: bool = False, warn=None) -> None:
    """Refuse ``out`` if it holds another scenario's or another grid's sweep, or another result.

    Reads only (bounded): nothing is created or changed, so a refused start leaves the folder
    as it was.  With ``overwrite`` nothing is refused (:func:`run_sweep` then replaces the
    other sweep's files).  A sweep folder of an older pyco (no ``sweep.json``) or one whose
    ``sweep.json`` is damaged is judged by its ``runs/`` names, which encode each point.
    """
    from .runfolder import OTHER_RESULTS, RUN_FILES

    out = Path(out)
    if overwrite or kind_of(out) != "folder":
        return
    for name, what in OTHER_RESULTS.items():
        if what != "a sweep" and name != "calibration.json" and kind_of(out / name) is not None:
            raise _refusal(out, f"{what} ({name})")
    if kind_of(out / "summary.json") is not None and kind_of(out / "runs") is None:
        raise _refusal(out, "a run (summary.json)" if kind_of(out / "timeseries.csv") else "a summary.json")
    mine = manifest(plan)
    m = out / MANIFEST
    if kind_of(m) is not None:
        try:
            theirs = read_json(m, limit=1 << 20, max_depth=8, what="sweep manifest")
        except UnreadableFile as exc:
            theirs = None
            if warn:
                warn(f"{MANIFEST} {_why(exc.why)}; judging the folder by its runs/")
        if isinstance(theirs, dict):
            if theirs.get("scenario_file") != mine["scenario_file"]:
                raise _refusal(out, f"the sweep of another scenario ({printable(str(theirs.get('scenario_file')))})")
            for field, what in (
                ("settings", "other settings"),
                ("grid", "another grid"),
                ("options", "another [sweep] timeseries setting"),
            ):
                if theirs.get(field) != mine[field]:
                    raise _refusal(out, f"a sweep of this scenario with {what} ({MANIFEST})")
            return
        if theirs is not None and warn:
            warn(f"{MANIFEST} holds a JSON {type(theirs).__name__}, not an object; judging the folder by its runs/")
    if kind_of(out / "runs") == "folder":
        ids = {r.run_id for r in plan.runs}
        try:
            names = [e.name for e in os.scandir(out / "runs")]
        except OSError as exc:
            raise PycoError(f"--out {printable(str(out))}: cannot list runs/ ({exc.strerror or exc})") from None
        foreign = [n for n in names if n.split(".unreadable-")[0] not in ids and not n.startswith(".")]
        if foreign:
            raise _refusal(out, f"a sweep of another grid (runs/{printable(sorted(foreign)[0])}, ...)")
    elif kind_of(out / "runs") is None and [n for n in RUN_FILES if kind_of(out / n)]:
        raise _refusal(out, "a run")
    elif kind_of(out / "runs") is None and kind_of(m) is None:
        lone = [n for n in ("sweep.csv", "fit.json") if kind_of(out / n) is not None]
        if lone:  # not written by a sweep (a sweep's folder has runs/): someone else's file of that name
            raise _refusal(out, f"{' and '.join(lone)} without runs/ or {MANIFEST} (not a pyco sweep)")


def _prepare_folder(out: Path, plan: SweepPlan, overwrite: bool, warn) -> None:
    """With the lock held: replace another sweep (``overwrite``), move damaged pieces aside, write the manifest."""
    from .leftovers import remove_stale_tree

    if overwrite:
        try:  # what a start without --overwrite would refuse is another sweep: replace it
            check_sweep_folder(out, plan)
            other = False
        except PycoError:
            other = True
        if other:
            for name in SWEEP_FILES:
                p = out / name
                if kind_of(p) == "folder" and not p.is_symlink():
                    shutil.rmtree(p)
                elif kind_of(p) is not None or p.is_symlink():
                    p.unlink()
    remove_stale_tree(out)  # temp files of killed writers (their pid is in the name)
    for name, want in (("runs", "folder"), ("sweep.csv", "file"), ("fit.json", "file"), (MANIFEST, "file")):
        p = out / name
        kind = kind_of(p)
        if kind is not None and (kind != want or p.is_symlink()):
            moved = _set_aside(p)
            warn(
                f"{name} was a {kind if not p.is_symlink() or kind == 'link' else 'link to a ' + kind}, "
                f"not a {'regular file' if want == 'file' else want}; moved aside to {moved.name if moved else '?'}"
                + ("; every point runs again" if name == "runs" else "")
            )
    write_atomic(out / MANIFEST, json.dumps(manifest(plan), indent=2) + "\n")


def run_sweep(
    scenario_path,
    out_dir,
    *,
    jobs=None,
    scheduler=None,
    overrides=(),
    progress=None,
    raw=None,
    plan: SweepPlan | None = None,
    retry_failed=False,
    warn=None,
    timeout: float = 30.0,
    overwrite: bool = False,
) -> dict:
    """Run (or resume) the sweep of a scenario file.

    Parameters
    ----------
    scenario_path, overrides, raw
        The scenario (``raw``, a parsed scenario, replaces reading the file, which then
        only names it and anchors its relative paths); ignored when ``plan`` is given.
    out_dir
        Output folder; a folder of an earlier sweep of the same scenario, settings and grid
        is resumed.  Locked while the sweep runs.  A folder that holds another sweep or
        another result is refused (:class:`~pyco.errors.PycoError`, nothing changed).
    jobs, scheduler
        Local processes (default: number of cores) or a Dask scheduler address.
    progress : callable, optional
        Called as ``progress(done, total)`` after every run.
    retry_failed : bool
        Run again the points whose earlier run failed.
    warn : callable, optional
        Called with the text of each warning (unreadable summaries that are rerun, damaged
        pieces of the folder moved aside).
    timeout : float
        Dask only: seconds to wait for the scheduler, for a first worker, and without any worker.
    overwrite : bool
        Replace the other sweep ``out_dir`` holds (its ``sweep.csv``, ``fit.json``,
        ``sweep.json`` and ``runs/``) instead of refusing it.

    Returns
    -------
    dict
        ``{"rows", "fit", "skipped", "failed", "warnings"}``; ``sweep.csv`` holds the rows, also
        when the sweep is interrupted (then with every run that finished).
    """
    plan = plan or plan_sweep(scenario_path, overrides, raw=raw)
    out = Path(out_dir)
    warnings: list[str] = []

    def _warn(text):
        warnings.append(text)
        if warn is not None:
            warn(text)

    check_sweep_folder(out, plan, overwrite=overwrite, warn=_warn)
    client = _connect_dask(scheduler, timeout) if scheduler else None  # refused: nothing created yet
    try:
        return _run_in(out, plan, client, scheduler, jobs, progress, retry_failed, _warn, warnings, timeout, overwrite)
    finally:
        if client is not None:
            _close_quietly(client)


def _run_in(out, plan, client, scheduler, jobs, progress, retry_failed, _warn, warnings, timeout, overwrite) -> dict:
    created = [p for p in (out, *out.parents) if not p.exists()]
    out.mkdir(parents=True, exist_ok=True)
    try:
        lock = _Lock(out).__enter__()
    except BaseException:
        for p in created:  # deepest first: a refused start leaves no folder
            try:
                p.rmdir()
            except OSError:
                pass
        raise
    try:
        _prepare_folder(out, plan, overwrite, _warn)
        rows: dict[str, dict] = {}
        run_units: dict[str, dict] = {}
        todo = []

        def take(row):  # the row, its units apart
            run_units[row["run_id"]] = row.pop(_UNITS, {})
            rows[row["run_id"]] = row

        for spec in plan.runs:
            done, why = _load_done(out, spec)
            if why:
                _warn(f"{why}; running the point again")
                run_dir = out / "runs" / spec.run_id
                _set_aside(run_dir if kind_of(run_dir) != "folder" else run_dir / "summary.json")
            if done is not None and not (retry_failed and done["stop_reason"] == "error"):
                take(done)
            else:
                todo.append(spec)
        skipped = len(rows)
        total = len(plan.runs)

        def report(row):
            take(row)
            if callable(progress):
                progress(len(rows), total)

        def finish():  # the table of every run that finished, also on interrupt
            for spec in todo:
                if spec.run_id not in rows:
                    done, _ = _load_done(out, spec)
                    if done is not None:
                        take(done)
            if rows or (out / "sweep.csv").exists():  # nothing ran in a new folder: no empty table
                write_table(out / "sweep.csv", plan.keys, rows.values())
                units, mixed = table_units(plan, (run_units[i] for i in rows))
                described = {**manifest(plan), "units": units, **({"units_mixed": mixed} if mixed else {})}
                write_atomic(out / MANIFEST, json.dumps(described, indent=2) + "\n")

        args = (plan.path, plan.raw)
        keep = plan.options["timeseries"]
        if callable(progress):
            progress(skipped, total)
        try:
            if client is not None:
                _run_dask(client, scheduler, args, todo, str(out), keep, report, timeout)
            elif (jobs or os.cpu_count() or 1) == 1 or len(todo) <= 1:
                for spec in todo:
                    report(run_one(*args, spec, str(out), keep))
            else:
                _run_pool(jobs or os.cpu_count() or 1, args, todo, str(out), keep, report, finish)
        finally:
            finish()
        result: dict[str, Any] = {
            "rows": sorted(rows.values(), key=lambda r: r["run_id"]),
            "skipped": skipped,
            "fit": None,
            "warnings": warnings,
        }
        result["failed"] = [r for r in result["rows"] if r["stop_reason"] == "error"]
        if plan.options["fit"]:
            units, _ = table_units(plan, run_units.values())
            result["fit"] = fit_rows(result["rows"], plan.options["fit"], units)
            write_atomic(out / "fit.json", json.dumps(result["fit"], indent=2) + "\n")
        return result
    finally:
        lock.__exit__(None, None, None)


# --------------------------------------------------------------------------- local worker processes
# Each worker is a spawned process with its own pipe (no queue or lock shared between
# processes, so stopping them can never deadlock).  Workers ignore SIGINT (a Ctrl-C
# reaches the whole process group; the parent decides), turn SIGTERM/SIGHUP into
# SystemExit (the run unwinds: FMU freed, temporary files removed) and get SIGTERM
# when their parent dies (Linux PR_SET_PDEATHSIG), also when it is SIGKILLed.

_STOP_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


def _exit_on_signal(signum, frame):
    raise SystemExit(128 + signum)


def _die_with_parent(parent: int) -> None:
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() != parent:  # the parent died before the line above
        raise SystemExit(0)


def _worker_main(conn, parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _exit_on_signal)
    _die_with_parent(parent)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            break
        if task is None:
            break
        conn.send(run_one(*task))
    # done: a SIGTERM from here on is the default action (an exception raised into the
    # interpreter's shutdown would print "Exception ignored in: <module 'threading'>")
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)


class _Worker:
    def __init__(self, ctx):
        parent_conn, child_conn = ctx.Pipe()
        self.conn = parent_conn
        self.proc = ctx.Process(target=_worker_main, args=(child_conn, os.getpid()), daemon=True)
        self.spec: RunSpec | None = None
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited: ignored from its first instruction
        try:
            self.proc.start()
        finally:
            signal.signal(signal.SIGINT, previous)
        child_conn.close()


def _stop(workers, grace: float = 3.0) -> None:
    """SIGTERM every worker, wait up to ``grace`` s, then SIGKILL what is left."""
    import time

    for w in workers:
        if w.proc.is_alive():
            w.proc.terminate()
    deadline = time.monotonic() + grace
    for w in workers:
        w.proc.join(max(0.0, deadline - time.monotonic()))
    for w in workers:
        if w.proc.is_alive():
            w.proc.kill()
            w.proc.join()
        w.conn.close()


def _run_pool(jobs, args, todo, out, keep, report, finish):
    import multiprocessing
    from multiprocessing.connection import wait

    ctx = multiprocessing.get_context("spawn")
    pending = list(reversed(todo))
    workers: list[_Worker] = []

    def assign(w):
        if pending:
            w.spec = pending.pop()
            w.conn.send((*args, w.spec, out, keep))
        else:
            w.spec = None

    def at_once(signum, frame):  # a second interrupt: stop now
        for w in workers:
            if w.proc.is_alive():
                w.proc.kill()
        try:
            finish()
        finally:
            os._exit(130)

    try:
        for _ in range(min(jobs, len(todo))):
            w = _Worker(ctx)
            workers.append(w)
            assign(w)
        while any(w.spec is not None for w in workers):
            busy = {w.conn: w for w in workers if w.spec is not None}
            for conn in wait(list(busy)):
                w = busy[conn]
                spec = w.spec
                assert spec is not None  # busy
                try:
                    row = w.conn.recv()
                except (EOFError, OSError):  # the worker died (a crash in native code, killed)
                    w.proc.join(1.0)
                    row = _row(
                        {"run_id": spec.run_id, **dict(spec.values)},
                        {
                            "stop_reason": "error",
                            "error": {"message": f"worker process died (exit code {w.proc.exitcode})"},
                        },
                    )
                    workers.remove(w)
                    w.conn.close()
                    report(row)
                    w = _Worker(ctx)
                    workers.append(w)
                    assign(w)
                    continue
                report(row)
                assign(w)
    except BaseException:
        previous = {s: signal.signal(s, at_once) for s in _STOP_SIGNALS}
        try:
            finish()  # first, so that even a second interrupt leaves the table
            _stop(workers)
        finally:
            for s, h in previous.items():
                signal.signal(s, h)
        raise
    for w in workers:
        try:
            w.conn.send(None)
        except OSError:
            pass
    import time

    deadline = time.monotonic() + 5.0  # they leave by themselves; SIGTERM only those that hang
    for w in workers:
        w.proc.join(max(0.0, deadline - time.monotonic()))
    _stop(workers)


# --------------------------------------------------------------------------- Dask
# Every Dask fault ends in one line within about ``timeout`` s: an address that refuses at
# once (checked with a plain TCP connect before Dask retries it for ``timeout``), one that
# never answers, no worker, the last worker lost mid-sweep (the futures would wait for a new
# one for ever), the scheduler lost or silent.  Dask's own loggers are silenced while pyco talks
# to the cluster: their tracebacks (an asyncio CancelledError when the scheduler goes) are noise
# beside pyco's line, and every finished run is in sweep.csv whatever ended the sweep.
#
# While the sweep waits for results, no call to Dask may block without a bound: each runs in a
# daemon thread joined with a timeout (:func:`_within`).  Dask itself waits for ever in places:
# a future reported finished whose worker dies before its result is gathered is reset to pending
# and ``result()`` (or, once the scheduler reports the data lost, ``exception()``) waits for a
# recompute that no worker will run; an ``identity`` query to a scheduler that stops answering
# (stopped, swapped out, its host gone) never returns.  The "no worker for ``timeout``" rule is a
# monotonic deadline that only an answer with a worker, or a result, moves on.

#: how often the sweep looks for workers while it waits for results, in s
_POLL = 0.5

#: the longest one call to Dask may take while the sweep waits for results, in s
_CALL = 5.0


class _NoAnswer(Exception):
    """A call to Dask did not return within its bound."""


def _within(seconds: float, call, *args, **kwargs):
    """``call(*args, **kwargs)`` in a daemon thread: its value or exception, or :class:`_NoAnswer` after ``seconds``."""
    import threading

    box: dict[str, Any] = {}

    def target():
        try:
            box["value"] = call(*args, **kwargs)
        except BaseException as exc:  # handed to the caller (a thread's own traceback would be noise)
            box["error"] = exc

    t = threading.Thread(target=target, daemon=True, name="pyco-dask-call")
    t.start()
    t.join(max(0.0, seconds))
    if t.is_alive():
        raise _NoAnswer(f"no answer within {seconds:g} s")
    if "error" in box:
        raise box["error"]
    return box.get("value")


def _quiet_dask_logs() -> None:
    import logging

    silent = logging.CRITICAL + 1
    roots = ("distributed", "tornado", "asyncio")
    names = [n for n in list(logging.root.manager.loggerDict) if n.split(".")[0] in roots]
    for name in (*roots, *names):
        logger = logging.getLogger(name)
        logger.setLevel(silent)
        for handler in logger.handlers:
            handler.setLevel(silent)


def _refused_at_once(address: str, timeout: float) -> str | None:
    """Why a ``tcp://HOST:PORT`` address refuses a plain connection at once, or None (it may be a scheduler)."""
    import socket
    from urllib.parse import urlsplit

    if not address.startswith("tcp://"):
        return None
    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port
    except ValueError:
        return None
    if not host or port is None:
        return None
    try:
        with socket.create_connection((host, port), timeout=min(timeout, 5.0)):
            return None
    except ConnectionRefusedError:
        return "connection refused"
    except socket.gaierror as exc:
        return f"unknown host ({exc.strerror or exc})"
    except OSError:  # a timeout, an unreachable network: let Dask try for the whole timeout
        return None


def _connect_dask(address, timeout):
    """A Dask client with at least one worker, or one line (exit 2) -- before the sweep makes anything."""
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        raise PycoError("--scheduler needs dask.distributed: pip install 'pyco[distributed]'") from None
    _quiet_dask_logs()
    why = _refused_at_once(str(address), timeout)
    if why:
        raise PycoError(f"--scheduler {printable(str(address))}: cannot connect ({why})")
    client = _connect(address, timeout)
    try:
        client.wait_for_workers(1, timeout=timeout)
    except Exception:
        _close_quietly(client)
        raise PycoError(f"--scheduler {printable(str(address))}: no worker joined within {timeout:g} s") from None
    except BaseException:
        _close_quietly(client)
        raise
    return client


def _workers(client, seconds: float) -> int | None:
    """The number of workers the scheduler knows, or None if it does not answer within ``seconds``."""
    try:
        info = _within(seconds, client.scheduler_info)
    except Exception:
        return None
    workers = info.get("workers") if isinstance(info, dict) else None
    return len(workers) if isinstance(workers, dict) else None


def _run_dask(client, address, args, todo, out, keep, report, timeout):
    import time

    from dask.distributed import wait

    where = f"--scheduler {printable(str(address))}"
    resume = "the finished runs are in sweep.csv, run the sweep again to resume"
    futs = [client.submit(run_one, *args, spec, out, keep, pure=False) for spec in todo]
    pending = set(futs)
    # the sweep ends when this passes: only an answer naming a worker, or a result, moves it on
    alone_until = time.monotonic() + timeout
    none_left = False  # the scheduler said "no worker" since the last worker or result

    def budget() -> float:  # one call's bound: at most _CALL, and short once the deadline is near
        return min(_CALL, max(_POLL, alone_until - time.monotonic()))

    try:
        while pending:
            try:
                done, pending = _within(budget() + _POLL, wait, pending, timeout=_POLL, return_when="FIRST_COMPLETED")
            except (KeyboardInterrupt, PycoError):
                raise
            except Exception as exc:
                if not isinstance(exc, _NoAnswer) and "Timeout" not in type(exc).__name__:
                    raise
                done = set()
            for f in done:
                status = f.status
                if status == "cancelled":  # the client cancels every future when it loses the scheduler
                    gone = f"the connection to the scheduler was lost (client {client.status})"
                    raise SweepError(f"{where}: {gone}; {resume}")
                try:
                    if status == "finished":
                        row = _within(budget() + 1.0, f.result, timeout=budget())
                    elif status == "error":  # the task failed on the cluster (KilledWorker: the run killed its workers)
                        failure = _within(budget() + 1.0, f.exception, timeout=budget())
                        raise SweepError(
                            f"{where}: the sweep stopped ({type(failure).__name__}: "
                            f"{printable(_one_line(failure))[:200]}); {resume}"
                        )
                    else:  # reset since wait() saw it done (its data lost with its worker): wait again
                        pending.add(f)
                        continue
                except (_NoAnswer, TimeoutError):  # the result went with its worker: the summary is on disk
                    pending.add(f)
                    continue
                report(row)
                alone_until, none_left = time.monotonic() + timeout, False
            if client.status not in ("running", "connecting"):
                raise SweepError(f"{where}: the scheduler was lost (client {client.status}); {resume}")
            if pending:
                n = _workers(client, budget())
                if n:
                    alone_until, none_left = time.monotonic() + timeout, False
                none_left = none_left or n == 0
                if time.monotonic() > alone_until:
                    what = "no worker left" if none_left else "no answer from the scheduler"
                    raise SweepError(f"{where}: {what} for {timeout:g} s with {len(pending)} runs to do; {resume}")
    except (KeyboardInterrupt, PycoError):
        raise
    except Exception as exc:
        lost = client.status not in ("running",) or "cancelled" in type(exc).__name__.lower()
        why = (
            f"the connection to the scheduler was lost (client {client.status})"
            if lost
            else f"the sweep stopped ({type(exc).__name__}: {printable(_one_line(exc))[:200]})"
        )
        raise SweepError(f"{where}: {why}; {resume}") from None
    finally:
        try:
            _within(_CALL, client.cancel, [f for f in futs if not f.done()])
        except Exception:
            pass


def _connect(address, timeout):
    """A Dask client, or one line within about ``timeout`` s (an address that is not a scheduler)."""
    import threading

    from dask.distributed import Client

    box: dict[str, Any] = {}

    def connect():
        try:
            box["client"] = Client(address, timeout=f"{timeout}s")
        except Exception as exc:  # malformed address, refused, not a scheduler, timeout
            box["error"] = exc

    t = threading.Thread(target=connect, daemon=True, name="pyco-dask-connect")
    t.start()
    t.join(timeout + 2.0)
    where = f"--scheduler {printable(str(address))}"
    if "client" in box:
        return box["client"]
    if t.is_alive():
        raise PycoError(f"{where}: no answer as a Dask scheduler within {timeout:g} s")
    exc = box.get("error")
    raise PycoError(f"{where}: cannot connect ({type(exc).__name__}: {printable(_one_line(exc))[:300]})")


def _one_line(exc) -> str:
    return " ".join(str(exc).split())


def _close_quietly(client) -> None:
    try:
        _within(_CALL + 1.0, client.close, timeout=_CALL)
    except Exception:
        pass


def write_table(path: Path, keys, rows) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    header = ["run_id"] + list(keys) + list(SUMMARY_FIELDS)
    w.writerow(header)
    for r in sorted(rows, key=lambda r: r["run_id"]):
        w.writerow(["" if r.get(h) is None else (repr(r[h]) if isinstance(r[h], float) else r[h]) for h in header])
    write_atomic(path, buf.getvalue())


def linear_fit(x, y) -> dict:
    """Least-squares ``y = a x + b`` with the mean and median absolute errors.

    Points with a non-finite x or y are left out.  With fewer than 2 usable points (or one x
    for all) there is no line: ``a`` and ``b`` are None; with fewer than
    :data:`MIN_FIT_POINTS` the line passes through every point and its errors are None.
    ``note`` says why, whenever the fit is absent or weak (else it is None).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    left_out = int((~ok).sum())
    x, y = x[ok], y[ok]
    n = int(len(x))
    usable = f"{n} usable point{'s' if n != 1 else ''}" + (f" ({left_out} without both values)" if left_out else "")
    empty = {"a": None, "b": None, "mae": None, "median_ae": None, "n": n}
    if n < 2:
        return {**empty, "note": f"no fit: {usable}, a line needs at least 2 and an error estimate {MIN_FIT_POINTS}"}
    if np.ptp(x) == 0:
        return {**empty, "note": f"no fit: the {usable} share one x = {x[0]:g}"}
    a, b = np.polyfit(x, y, 1)
    res = np.abs(y - (a * x + b))
    weak = n < MIN_FIT_POINTS
    return {
        "a": float(a),
        "b": float(b),
        "mae": None if weak else float(res.mean()),
        "median_ae": None if weak else float(np.median(res)),
        "n": n,
        "note": f"weak fit: {usable}, the line passes through them (no error estimate below {MIN_FIT_POINTS} points)"
        if weak
        else None,
    }


def fit_rows(rows, fit, units=None) -> dict:
    """The fit ``y = a x + b`` of two columns of the rows (:func:`linear_fit`), with the columns'
    names and, given the table's ``units``, the units of ``x``, ``y``, ``a``, ``b`` and the errors."""

    def col(name):
        return [r.get(name) if r.get(name) is not None else float("nan") for r in rows]

    out = linear_fit(col(fit["x"]), col(fit["y"]))
    out.update({"x": fit["x"], "y": fit["y"]})
    if units is not None:
        ux, uy = units.get(fit["x"]), units.get(fit["y"])
        known = ux is not None and uy is not None
        out["units"] = {
            "x": ux,
            "y": uy,
            "a": ratio_unit(uy, ux) if known else None,
            "b": uy,
            "mae": uy,
            "median_ae": uy,
            "n": "1",
        }
    return out


#: a kept timeseries.csv is at most this large (a run of 1e6 s at 100 ticks/s is about 2 GB: far beyond)
MAX_TIMESERIES_BYTES = 1 << 30


def run_timeseries(out_dir, run_id: str, names=None) -> dict:
    """The time series a sweep kept for one run (``[sweep] timeseries = true``).

    Returns ``{"time": array, name: array, ...}`` for ``names`` (default: every column);
    raises :class:`~pyco.errors.PycoError` if the run kept none.
    """
    from .safeio import read_text

    path = Path(out_dir) / "runs" / run_id / "timeseries.csv"
    if kind_of(path) is None:
        raise PycoError(f"{path}: no time series kept for run {run_id} (set [sweep] timeseries = true)")
    text = read_text(path, limit=MAX_TIMESERIES_BYTES, what="time series")  # a regular file, bounded
    try:
        data = np.genfromtxt(io.StringIO(text), delimiter=",", names=True, dtype=float, deletechars="")
    except ValueError as exc:
        raise PycoError(f"{path}: not a time series of pyco ({printable(_one_line(exc))[:200]})") from None
    cols: tuple[str, ...] = data.dtype.names or ()
    want = cols if names is None else ("time", *names)
    missing = [n for n in want if n not in cols]
    if missing:
        raise PycoError(f"{path}: no column {', '.join(missing)}")
    return {n: np.atleast_1d(data[n]) for n in want}
