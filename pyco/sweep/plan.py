"""The plan of a sweep: its grid read and checked, one point run, the table's columns and units."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import PycoError, ScenarioError, printable
from ..faults import environment_fault
from ..parts import all_parts
from ..results import final_values, write_atomic
from ..scenario.schema import MAX_POINTS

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
    from .. import scenario as sc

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
    from .. import scenario as sc
    from ..scenario.load import name_set_keys

    raw = sc.apply_overrides(raw if raw is not None else sc.read_toml(scenario_path), overrides)
    keys, runs, options = parse_sweep(raw, scenario_path)
    try:
        check_points(raw, runs, scenario_path)
    except ScenarioError as exc:  # a key a --set gave is named --set, not the file that never held it
        raise ScenarioError(name_set_keys(str(exc), scenario_path, overrides)) from None
    return SweepPlan(str(scenario_path), raw, keys, runs, options)


def run_one(scenario_path: str, raw: dict, spec: RunSpec, out_dir: str, keep_timeseries: bool) -> dict:
    """Run one grid point and write ``runs/<id>/summary.json``; never raises for a failed run."""
    from .. import scenario as sc

    run_dir = Path(out_dir) / "runs" / spec.run_id
    row = {"run_id": spec.run_id, **{k: v for k, v in spec.values}}
    try:
        try:
            scn = sc.from_dict(raw, spec.overrides, path=scenario_path)
            result = sc.run(scn)
            summary = result.summary()
            if keep_timeseries:
                result.to_csv(run_dir / "timeseries.csv")
        except Exception as exc:  # a failed run is recorded, not fatal -- unless the environment failed
            if environment_fault(exc):
                raise
            summary = {"stop_reason": "error", "error": {"message": f"{type(exc).__name__}: {exc}"}}
        summary["sweep"] = {"run_id": spec.run_id, "values": dict(spec.values)}
        summary[CHECKSUM] = checksum(summary)
        write_atomic(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    except OSError as exc:  # a full or read-only disk, a file size limit: the sweep stops (the point is not done)
        fault = environment_fault(exc)
        if fault is not None:
            return {**row, FAULT: fault}
        where = f"runs/{spec.run_id}/summary.json"  # another write error: this point failed, the sweep goes on
        summary = {"stop_reason": "error", "error": {"message": f"{where} not written: {exc.strerror or exc}"}}
    return _row(row, summary)


#: the field of a point's summary.json that holds the checksum of the rest (:func:`checksum`)
CHECKSUM = "checksum"
#: the field of a row that says the environment failed (a full disk): the sweep stops with it
FAULT = "_environment_fault"


def checksum(summary: dict) -> str:
    """``sha256:<hex>`` of a summary's fields but :data:`CHECKSUM`, as canonical JSON (keys sorted)."""
    body = {k: v for k, v in summary.items() if k != CHECKSUM}
    return "sha256:" + hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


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
    from ..scenario.schema import TABLES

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
    from .. import scenario as sc
    from ..scenario.load import plant_parameters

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
