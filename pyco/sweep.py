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
"""
from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import PycoError, ScenarioError
from .results import write_atomic

#: summary fields written to sweep.csv (beside the swept values)
SUMMARY_FIELDS = ("stop_reason", "end_time", "detection_time", "detection_height", "detection_gain",
                  "converged_time", "converged_height", "converged_gain", "final_height", "final_gain",
                  "final_cov", "error")
_SPECIAL = ("seeds", "fit", "timeseries")


@dataclass(frozen=True)
class RunSpec:
    """One point of the grid: its id, the overrides and where its results go."""

    index: int
    run_id: str
    values: tuple  # ((key, value), ...)

    @property
    def overrides(self):
        return [(k.split("."), v) for k, v in self.values]


def _grid_values(key, spec, where):
    if isinstance(spec, list):
        if not spec:
            raise ScenarioError(f"{where} {key!r}: expected a non-empty list")
        return list(spec)
    if isinstance(spec, dict):
        unknown = set(spec) - {"start", "stop", "step"}
        if unknown or not {"start", "stop", "step"} <= set(spec):
            raise ScenarioError(f"{where} {key!r}: expected {{start, stop, step}}, got {sorted(spec)}")
        start, stop, step = spec["start"], spec["stop"], spec["step"]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (start, stop, step)) \
                or not step > 0 or stop < start:
            raise ScenarioError(f"{where} {key!r}: expected numbers with step > 0 and stop >= start")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        return [round(start + k * step, 12) for k in range(n)]
    return [spec]


def parse_sweep(raw: dict, path=None) -> tuple[list[str], list[RunSpec], dict]:
    """The swept keys, the runs and the options of a scenario's ``[sweep]`` table."""
    where = f"{path or '<scenario>'}: [sweep]"
    table = raw.get("sweep")
    if not isinstance(table, dict) or not table:
        raise ScenarioError(f"{where}: missing or empty (a sweep needs at least one key)")
    keys, axes = [], []
    for key, spec in table.items():
        if key in _SPECIAL:
            continue
        if key.count(".") < 1:
            raise ScenarioError(f"{where} {key!r}: expected a scenario key TABLE.KEY")
        keys.append(key)
        axes.append(_grid_values(key, spec, where))
    options = {"fit": table.get("fit"), "timeseries": bool(table.get("timeseries", False))}
    if "seeds" in table:
        seeds = table["seeds"]
        if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) for s in seeds)):
            raise ScenarioError(f"{where} seeds: expected a list of integers")
        keys.append("run.seed")
        axes.append(seeds)
    fit = options["fit"]
    if fit is not None and not (isinstance(fit, dict) and set(fit) == {"x", "y"}):
        raise ScenarioError(f"{where} fit: expected {{x = ..., y = ...}}")
    runs = []
    for i, combo in enumerate(itertools.product(*axes)):
        values = tuple(zip(keys, combo))
        h = hashlib.sha1(json.dumps(values, sort_keys=True).encode()).hexdigest()[:8]
        runs.append(RunSpec(i, f"{i:04d}-{h}", values))
    return keys, runs, options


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
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # a failed run is recorded, not fatal
        summary = {"stop_reason": "error", "error": {"message": f"{type(exc).__name__}: {exc}"}}
    summary["sweep"] = {"run_id": spec.run_id, "values": dict(spec.values)}
    write_atomic(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return _row(row, summary)


def _row(row, summary):
    for f in SUMMARY_FIELDS:
        v = summary.get(f)
        if f == "error" and isinstance(v, dict):
            v = v.get("message")
        row[f] = v
    return row


def _load_done(out_dir: Path, spec: RunSpec):
    p = out_dir / "runs" / spec.run_id / "summary.json"
    if not p.is_file():
        return None
    try:
        summary = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    if summary.get("sweep", {}).get("values") != dict(spec.values):
        return None
    return _row({"run_id": spec.run_id, **dict(spec.values)}, summary)


def write_table(path: Path, keys, rows) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    header = ["run_id"] + list(keys) + list(SUMMARY_FIELDS)
    w.writerow(header)
    for r in sorted(rows, key=lambda r: r["run_id"]):
        w.writerow(["" if r.get(h) is None else (repr(r[h]) if isinstance(r[h], float) else r[h])
                    for h in header])
    write_atomic(path, buf.getvalue())


def linear_fit(x, y) -> dict:
    """Least-squares ``y = a x + b`` with the mean and median absolute errors."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < 2 or np.ptp(x) == 0:
        return {"a": None, "b": None, "mae": None, "median_ae": None, "n": int(len(x))}
    a, b = np.polyfit(x, y, 1)
    res = np.abs(y - (a * x + b))
    return {"a": float(a), "b": float(b), "mae": float(res.mean()), "median_ae": float(np.median(res)),
            "n": int(len(x))}


def fit_rows(rows, fit) -> dict:
    def col(name):
        return [r.get(name) if r.get(name) is not None else float("nan") for r in rows]

    out = linear_fit(col(fit["x"]), col(fit["y"]))
    out.update({"x": fit["x"], "y": fit["y"]})
    return out


def run_sweep(scenario_path, out_dir, *, jobs=None, scheduler=None, overrides=(), progress=True,
              raw=None) -> dict:
    """Run (or resume) the sweep of a scenario file; returns ``{"rows", "fit", "skipped"}``.

    ``raw`` (a parsed scenario) replaces reading ``scenario_path``, which then only
    names the scenario and anchors its relative paths.
    """
    from . import scenario as sc

    raw = sc.apply_overrides(raw if raw is not None else sc.read_toml(scenario_path), overrides)
    keys, runs, options = parse_sweep(raw, scenario_path)
    # validate the first and last grid points before starting anything
    for spec in (runs[0], runs[-1]):
        sc.from_dict(raw, spec.overrides, path=scenario_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows, todo = [], []
    for spec in runs:
        done = _load_done(out, spec)
        (rows.append(done) if done is not None else todo.append(spec))
    skipped = len(rows)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(runs), initial=skipped, desc="sweep", unit="run", leave=False)
    args = (str(scenario_path), raw)
    keep = options["timeseries"]
    try:
        if scheduler:
            rows += _run_dask(scheduler, args, todo, str(out), keep, bar)
        elif (jobs or os.cpu_count() or 1) == 1 or len(todo) <= 1:
            for spec in todo:
                rows.append(run_one(*args, spec, str(out), keep))
                bar and bar.update()
        else:
            rows += _run_pool(jobs or os.cpu_count(), args, todo, str(out), keep, bar)
    finally:
        if bar:
            bar.close()
        write_table(out / "sweep.csv", keys, rows)  # what finished, also when interrupted
    result = {"rows": sorted(rows, key=lambda r: r["run_id"]), "skipped": skipped, "fit": None}
    if options["fit"]:
        result["fit"] = fit_rows(result["rows"], options["fit"])
        write_atomic(out / "fit.json", json.dumps(result["fit"], indent=2) + "\n")
    return result


def _run_pool(jobs, args, todo, out, keep, bar):
    from concurrent.futures import ProcessPoolExecutor, as_completed
    import multiprocessing

    rows = []
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        futs = [pool.submit(run_one, *args, spec, out, keep) for spec in todo]
        try:
            for f in as_completed(futs):
                rows.append(f.result())
                bar and bar.update()
        except BaseException:
            for f in futs:
                f.cancel()
            raise
    return rows


def _run_dask(address, args, todo, out, keep, bar):
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise PycoError("--scheduler needs dask.distributed: pip install 'pyco[distributed]'") from None
    rows = []
    try:
        client = Client(address, timeout="10s")
    except OSError as exc:
        raise PycoError(f"--scheduler {address}: cannot connect ({exc})") from None
    with client:
        futs = [client.submit(run_one, *args, spec, out, keep, pure=False) for spec in todo]
        for f in as_completed(futs):
            rows.append(f.result())
            bar and bar.update()
    return rows
