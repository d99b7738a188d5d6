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
import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import PycoError, ScenarioError
from .results import write_atomic

#: summary fields written to sweep.csv (beside the swept values)
SUMMARY_FIELDS = (
    "stop_reason",
    "end_time",
    "detection_time",
    "detection_height",
    "detection_gain",
    "converged",
    "converged_time",
    "converged_height",
    "converged_gain",
    "final_height",
    "final_vz",
    "final_gain",
    "final_cov",
    "error",
    "runaway",
)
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
        if (
            not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (start, stop, step))
            or not step > 0
            or stop < start
        ):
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
        values = tuple(zip(keys, combo, strict=True))
        h = hashlib.sha1(json.dumps(values, sort_keys=True).encode()).hexdigest()[:8]
        runs.append(RunSpec(i, f"{i:04d}-{h}", values))
    return keys, runs, options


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

    raw = sc.apply_overrides(raw if raw is not None else sc.read_toml(scenario_path), overrides)
    keys, runs, options = parse_sweep(raw, scenario_path)
    check_points(raw, runs, scenario_path)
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
    write_atomic(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return _row(row, summary)


def _row(row, summary):
    for f in SUMMARY_FIELDS:
        v = summary.get(f)
        if f in ("error", "runaway") and isinstance(v, dict):
            v = v.get("message")
        row[f] = v
    return row


def _load_done(out_dir: Path, spec: RunSpec):
    """``(row, None)`` for a finished point, ``(None, None)`` for one not run, ``(None, why)`` if unreadable."""
    p = out_dir / "runs" / spec.run_id / "summary.json"
    if not (p.exists() or p.is_symlink()):
        return None, None
    where = f"runs/{spec.run_id}/summary.json"
    if p.is_dir():
        return None, f"{where} is a folder"
    try:
        summary = json.loads(p.read_bytes().decode("utf-8"))
    except UnicodeDecodeError:
        return None, f"{where} is not UTF-8 text"
    except json.JSONDecodeError as exc:
        return None, f"{where} is not JSON ({exc.msg} at line {exc.lineno})"
    except OSError as exc:
        return None, f"{where} cannot be read ({exc.strerror or exc})"
    if not isinstance(summary, dict):
        return None, f"{where} holds a JSON {type(summary).__name__}, not an object"
    sweep = summary.get("sweep")
    if not isinstance(sweep, dict) or sweep.get("values") != dict(spec.values):
        return None, f"{where} belongs to another point"
    return _row({"run_id": spec.run_id, **dict(spec.values)}, summary), None


def _set_aside(out_dir: Path, spec: RunSpec) -> None:
    """Move an unreadable summary that is a folder out of the way of the rerun's file."""
    p = out_dir / "runs" / spec.run_id / "summary.json"
    if p.is_dir() and not p.is_symlink():
        k = 1
        while (p.parent / f"summary.json.unreadable-{k}").exists():
            k += 1
        p.rename(p.parent / f"summary.json.unreadable-{k}")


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
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 32).decode(errors="replace").strip()
            os.close(fd)
            raise PycoError(
                f"--out {self.path.parent}: another sweep{f' (pid {holder})' if holder else ''} "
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
) -> dict:
    """Run (or resume) the sweep of a scenario file.

    Parameters
    ----------
    scenario_path, overrides, raw
        The scenario (``raw``, a parsed scenario, replaces reading the file, which then
        only names it and anchors its relative paths); ignored when ``plan`` is given.
    out_dir
        Output folder; a folder of an earlier sweep is resumed.  Locked while the sweep runs.
    jobs, scheduler
        Local processes (default: number of cores) or a Dask scheduler address.
    progress : callable, optional
        Called as ``progress(done, total)`` after every run.
    retry_failed : bool
        Run again the points whose earlier run failed.
    warn : callable, optional
        Called with the text of each warning (unreadable summaries that are rerun).
    timeout : float
        Dask only: seconds to wait for the scheduler and for a first worker.

    Returns
    -------
    dict
        ``{"rows", "fit", "skipped", "failed", "warnings"}``; ``sweep.csv`` holds the rows, also
        when the sweep is interrupted (then with every run that finished).
    """
    plan = plan or plan_sweep(scenario_path, overrides, raw=raw)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    warnings = []

    def _warn(text):
        warnings.append(text)
        if warn is not None:
            warn(text)

    with _Lock(out):
        rows, todo = {}, []
        for spec in plan.runs:
            done, why = _load_done(out, spec)
            if why:
                _warn(f"{why}; running the point again")
                _set_aside(out, spec)
            if done is not None and not (retry_failed and done["stop_reason"] == "error"):
                rows[spec.run_id] = done
            else:
                todo.append(spec)
        skipped = len(rows)
        total = len(plan.runs)

        def report(row):
            rows[row["run_id"]] = row
            if callable(progress):
                progress(len(rows), total)

        def finish():  # the table of every run that finished, also on interrupt
            for spec in todo:
                if spec.run_id not in rows:
                    done, _ = _load_done(out, spec)
                    if done is not None:
                        rows[spec.run_id] = done
            if rows or (out / "sweep.csv").exists():  # nothing ran in a new folder: no empty table
                write_table(out / "sweep.csv", plan.keys, rows.values())

        args = (plan.path, plan.raw)
        keep = plan.options["timeseries"]
        if callable(progress):
            progress(skipped, total)
        try:
            if scheduler:
                _run_dask(scheduler, args, todo, str(out), keep, report, timeout)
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
        result["fit"] = fit_rows(result["rows"], plan.options["fit"])
        write_atomic(out / "fit.json", json.dumps(result["fit"], indent=2) + "\n")
    return result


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
            return
        if task is None:
            return
        conn.send(run_one(*task))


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
    _stop(workers)


# --------------------------------------------------------------------------- Dask
def _run_dask(address, args, todo, out, keep, report, timeout):
    try:
        from dask.distributed import as_completed
    except ImportError:
        raise PycoError("--scheduler needs dask.distributed: pip install 'pyco[distributed]'") from None
    client = _connect(address, timeout)
    try:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except Exception:
            raise PycoError(f"--scheduler {address}: no worker joined within {timeout:g} s") from None
        futs = [client.submit(run_one, *args, spec, out, keep, pure=False) for spec in todo]
        try:
            for f in as_completed(futs):
                report(f.result())
        except (KeyboardInterrupt, PycoError):
            raise
        except Exception as exc:
            raise SweepError(
                f"--scheduler {address}: the sweep stopped ({type(exc).__name__}: {_one_line(exc)}); "
                f"the finished runs are kept, run the sweep again to resume"
            ) from None
        finally:
            client.cancel([f for f in futs if not f.done()])
    finally:
        _close_quietly(client)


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
    if "client" in box:
        return box["client"]
    if t.is_alive():
        raise PycoError(f"--scheduler {address}: no answer as a Dask scheduler within {timeout:g} s")
    exc = box.get("error")
    raise PycoError(f"--scheduler {address}: cannot connect ({type(exc).__name__}: {_one_line(exc)})")


def _one_line(exc) -> str:
    return " ".join(str(exc).split())


def _close_quietly(client) -> None:
    try:
        client.close(timeout=5)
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
    """Least-squares ``y = a x + b`` with the mean and median absolute errors."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < 2 or np.ptp(x) == 0:
        return {"a": None, "b": None, "mae": None, "median_ae": None, "n": int(len(x))}
    a, b = np.polyfit(x, y, 1)
    res = np.abs(y - (a * x + b))
    return {
        "a": float(a),
        "b": float(b),
        "mae": float(res.mean()),
        "median_ae": float(np.median(res)),
        "n": int(len(x)),
    }


def fit_rows(rows, fit) -> dict:
    def col(name):
        return [r.get(name) if r.get(name) is not None else float("nan") for r in rows]

    out = linear_fit(col(fit["x"]), col(fit["y"]))
    out.update({"x": fit["x"], "y": fit["y"]})
    return out


def run_timeseries(out_dir, run_id: str, names=None) -> dict:
    """The time series a sweep kept for one run (``[sweep] timeseries = true``).

    Returns ``{"time": array, name: array, ...}`` for ``names`` (default: every column);
    raises :class:`~pyco.errors.PycoError` if the run kept none.
    """
    path = Path(out_dir) / "runs" / run_id / "timeseries.csv"
    if not path.is_file():
        raise PycoError(f"{path}: no time series kept for run {run_id} (set [sweep] timeseries = true)")
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=float, deletechars="")
    cols: tuple[str, ...] = data.dtype.names or ()
    want = cols if names is None else ("time", *names)
    missing = [n for n in want if n not in cols]
    if missing:
        raise PycoError(f"{path}: no column {', '.join(missing)}")
    return {n: np.atleast_1d(data[n]) for n in want}
