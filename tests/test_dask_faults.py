"""Dask faults end in one line within ``--timeout``, with every finished run in ``sweep.csv``.

A real scheduler and a single worker (no nanny, so a killed worker stays dead) run in their own
processes; the sweep is ``python -m pyco sweep --scheduler`` (to a refused port: in this process).
The worker killed mid-sweep: the sweep ends within 40 s (``--timeout 5``), exit 1, one
``pyco: error:`` line, and ``sweep.csv`` lists exactly the runs whose summary was written.  The
scheduler killed: one line, no traceback text.  The scheduler stopped (SIGSTOP: connected but
silent, as a swapped-out or frozen host): one line within the same bound.  A refused port: one
line at once, and no folder.

Two ways Dask waits for ever, found under load (stack dumps of a hung sweep), are checked
deterministically with a stand-in client: a future reported finished whose worker dies before
its result is gathered (Dask resets it to pending, and ``result()`` or ``exception()`` waits for
a recompute no worker will run), and a scheduler that never answers a query.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import TINY, one_error_line

pytest.importorskip("distributed")

#: 24 points of 3 s simulated each: the sweep is still running when a fault is injected
SWEEP = (
    TINY.replace("end_time = 0.3", "end_time = 3.0")
    + """
[sweep]
"controller.gain" = {start = 1.0, stop = 24.0, step = 1.0}
"""
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError(f"{what}: not within {timeout} s")


@pytest.fixture
def cluster(tmp_path):
    """``(address, scheduler process, worker process)`` of a scheduler with one worker, all ended after."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ)
    log = open(tmp_path / "cluster.log", "w")  # noqa: SIM115 - open for the processes' lifetime
    sched = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port),
         "--no-dashboard"],
        stdout=log, stderr=log, env=env, start_new_session=True,
    )  # fmt: skip
    worker = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", address, "--no-nanny", "--nthreads", "1",
         "--no-dashboard", "--local-directory", str(tmp_path / "dask-worker")],
        stdout=log, stderr=log, env=env, start_new_session=True, cwd=tmp_path,
    )  # fmt: skip
    try:
        _wait(lambda: "Registered to" in (tmp_path / "cluster.log").read_text(), 120, "the worker joined")
        yield address, sched, worker
    finally:
        for p in (worker, sched):
            if p.poll() is None:
                p.kill()
            p.wait(10)
        log.close()


def _sweep(scn, out, address, timeout=5):
    return subprocess.Popen(
        [sys.executable, "-m", "pyco", "sweep", scn, "--out", out, "--scheduler", address, "--timeout", str(timeout)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _finished(out: Path) -> set:
    return {p.parent.name for p in (out / "runs").glob("*/summary.json")}


@pytest.mark.parametrize("kill", ["worker", "scheduler", "stopped scheduler"])
def test_a_lost_worker_or_scheduler_ends_the_sweep_in_one_line_with_the_finished_runs(cluster, tmp_path, kill):
    address, sched, worker = cluster
    scn = tmp_path / "s.toml"
    scn.write_text(SWEEP)
    out = tmp_path / "out"
    p = _sweep(scn, out, address, timeout=5)
    try:
        _wait(lambda: len(_finished(out)) >= 2 or p.poll() is not None, 120, "two runs finished")
        assert p.poll() is None, p.communicate()
        if kill == "stopped scheduler":  # connected but silent: every query to it would wait for ever
            sched.send_signal(signal.SIGSTOP)
        else:
            (worker if kill == "worker" else sched).send_signal(signal.SIGKILL)
        t0 = time.monotonic()
        _, err = p.communicate(timeout=60)
        took = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
    print(f"the {kill}: the sweep ended {took:.1f} s after the fault (--timeout 5)")
    assert took < 40, f"{took:.1f} s after the {kill} was killed"
    errors = [line for line in err.splitlines() if not line.startswith("pyco: sweep: ")]  # the progress meter
    assert p.returncode == 1 and one_error_line("\n".join(errors) + "\n"), err
    assert "Traceback" not in err and "CancelledError" not in err and "Exception ignored" not in err
    want = {"worker": "no worker left", "scheduler": "scheduler", "stopped scheduler": "no answer from the scheduler"}
    assert address in err and want[kill] in err, err
    with open(out / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    # every run finished before the table was written is in it (a worker without its scheduler may
    # still finish the run it holds, after the sweep ended: that summary is newer than the table)
    written = (out / "sweep.csv").stat().st_mtime_ns
    before = {r for r in _finished(out) if (out / "runs" / r / "summary.json").stat().st_mtime_ns <= written}
    ids = {r["run_id"] for r in rows}
    assert 2 <= len(rows) < 24 and before <= ids <= _finished(out), (sorted(before), sorted(ids))
    for r in rows:  # each row is the run's own summary
        s = json.loads((out / "runs" / r["run_id"] / "summary.json").read_text())
        assert r["stop_reason"] == s["stop_reason"] and float(r["end_time"]) == s["end_time"]


def test_a_refused_port_fails_at_once_and_creates_nothing(tmp_path, pyco_here):
    scn = tmp_path / "s.toml"
    scn.write_text(SWEEP)
    address = f"tcp://127.0.0.1:{_free_port()}"  # nothing listens there
    t0 = time.monotonic()
    p = pyco_here("sweep", scn, "--out", tmp_path / "out", "--scheduler", address, "--timeout", "60")
    took = time.monotonic() - t0
    print(f"a refused port: {took:.1f} s to the error (--timeout 60)")
    assert p.returncode == 2 and one_error_line(p.stderr) and "connection refused" in p.stderr, p.stderr
    assert took < 30, f"{took:.1f} s: waited for the --timeout of 60 s"
    assert not (tmp_path / "out").exists()


class _Future:
    """A Dask future as the sweep sees it: reported ``finished`` by ``wait``, its result never arriving."""

    def __init__(self):
        self.status = "finished"
        self.key = object()

    def done(self):
        return True

    def result(self, timeout=None):  # Dask's after its worker died: a recompute that never comes
        threading.Event().wait()

    exception = result


class _Client:
    """The calls ``_run_dask`` makes; ``scheduler_info`` blocks for ever when ``silent``."""

    def __init__(self, silent):
        self.status, self.silent, self.submitted = "running", silent, []

    def submit(self, *args, **kwargs):
        self.submitted.append(_Future())
        return self.submitted[-1]

    def scheduler_info(self):
        if self.silent:
            threading.Event().wait()
        return {"workers": {}}

    def cancel(self, futures):
        pass


@pytest.mark.parametrize("silent", [False, True], ids=["result lost with its worker", "silent scheduler"])
def test_a_call_to_dask_that_never_returns_does_not_hold_the_sweep(monkeypatch, silent):
    import dask.distributed

    from pyco.sweep import SweepError, _run_dask

    def wait(futures, timeout=None, return_when=None):  # every future reported done at once
        return set(futures), set()

    monkeypatch.setattr(dask.distributed, "wait", wait)
    rows = []
    done = threading.Event()
    box = {}

    def sweep():
        try:
            _run_dask(_Client(silent), "tcp://x:1", (None, None), ["a", "b"], "/nonexistent", False, rows.append, 1.0)
        except SweepError as exc:
            box["error"] = str(exc)
        finally:
            done.set()

    threading.Thread(target=sweep, daemon=True).start()
    assert done.wait(30), "the sweep still waits 30 s into a --timeout of 1 s"
    what = "no answer from the scheduler" if silent else "no worker left"
    assert what in box.get("error", "") and "2 runs to do" in box["error"] and rows == [], box
