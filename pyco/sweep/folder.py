"""The sweep folder: its lock, its manifest, the finished points read back, the sweep run in it."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import PycoError, printable
from ..fitting import linear_fit
from ..outlock import check_unheld, hold
from ..results import write_atomic
from ..safeio import UnreadableFile, kind_of, read_json
from .cluster import _close_quietly, _connect_dask, _one_line, _run_dask
from .plan import (
    _UNITS,
    BOOL_FIELDS,
    CHECKSUM,
    FAULT,
    MESSAGE_FIELDS,
    NUMERIC_FIELDS,
    SUMMARY_FIELDS,
    RunSpec,
    SweepError,
    SweepPlan,
    _required_by_stop,
    _row,
    checksum,
    plan_sweep,
    ratio_unit,
    run_one,
    table_units,
)
from .pool import _run_pool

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
    if reason == "error" and end is None and "end_time" not in summary:  # failed before it ran: no end time
        pass
    elif not (isinstance(end, (int, float)) and not isinstance(end, bool) and math.isfinite(end)):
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
    if CHECKSUM not in summary:
        return None, f"{where} has no checksum (written by an older pyco, or edited)"
    if summary[CHECKSUM] != checksum(summary):
        return None, f"{where} does not match its checksum (edited since its run)"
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
    from ..runfolder import OTHER_RESULTS, RUN_FILES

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
    from ..leftovers import remove_stale_tree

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
            was = _found(p, kind)
            moved = _set_aside(p)
            warn(
                f"{name} was {was}, not a {'regular file' if want == 'file' else want}; moved aside to "
                f"{moved.name if moved else '?'}" + ("; every point runs again" if name == "runs" else "")
            )
    write_atomic(out / MANIFEST, json.dumps(manifest(plan), indent=2) + "\n")


def _found(p: Path, kind: str) -> str:
    """What is at ``p``, as found: ``a symbolic link to a folder``, ``a dangling symbolic link``, ``a FIFO``, ..."""
    if not p.is_symlink():
        return f"a {kind}"
    return "a dangling symbolic link" if kind == "link" else f"a symbolic link to a {kind}"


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

    # another command writing the folder is named, whatever it holds so far
    check_unheld(out, lambda: check_sweep_folder(out, plan, overwrite=overwrite, warn=_warn))
    client = _connect_dask(scheduler, timeout) if scheduler else None  # refused: nothing created yet
    try:
        # links at the sweep's own names are moved aside (with a warning); what another command wrote
        # since the check is refused still
        with hold(out, allow_links=SWEEP_FILES):
            check_sweep_folder(out, plan, overwrite=overwrite)
            return _run_in(
                out, plan, client, scheduler, jobs, progress, retry_failed, _warn, warnings, timeout, overwrite
            )
    finally:
        if client is not None:
            _close_quietly(client)


def _run_in(out, plan, client, scheduler, jobs, progress, retry_failed, _warn, warnings, timeout, overwrite) -> dict:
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
        if FAULT in row:  # the environment failed: every other point would fail alike
            kept = f"the {len(rows)} finished runs are in sweep.csv" if rows else "no run had finished"
            raise SweepError(f"{row[FAULT]}; the sweep stopped ({kept}; run it again to resume)")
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
            recover = lambda spec: _load_done(out, spec)[0]  # noqa: E731 - a point's row from its summary
            _run_dask(client, scheduler, args, todo, str(out), keep, report, timeout, recover, skipped)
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


def write_table(path: Path, keys, rows) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    header = ["run_id"] + list(keys) + list(SUMMARY_FIELDS)
    w.writerow(header)
    for r in sorted(rows, key=lambda r: r["run_id"]):
        w.writerow(["" if r.get(h) is None else (repr(r[h]) if isinstance(r[h], float) else r[h]) for h in header])
    write_atomic(path, buf.getvalue())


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
    from ..safeio import read_text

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
