"""A Dask worker that stops answering (SIGSTOP: as a process hung in C or a host cut off) cannot hang a sweep.

The scheduler still lists a stopped worker (it drops one only after minutes), so a sweep that
counted the workers it lists waited for ever.  pyco reads each worker's heartbeat: a worker whose
heartbeat has not moved for ``--timeout`` s is silent.  With the only worker stopped, the sweep ends
within ``--timeout`` + 30 s, exit 1, one line, and ``sweep.csv`` holds every run finished before the
stop; with a second worker alive, the points of the stopped one run there and the sweep completes.
"""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import one_error_line

pytest.importorskip("distributed")

from test_dask_faults import SWEEP, _free_port, _wait  # SWEEP: 24 points of 3 s simulated

#: the bound the issue sets: the sweep ends within --timeout + this, in s
SLACK = 30.0


def _cluster(tmp_path: Path, workers: int, nanny: bool = False):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    log_path = tmp_path / "cluster.log"
    log = open(log_path, "w")  # noqa: SIM115 - open for the processes' lifetime
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port),
             "--no-dashboard"],
            stdout=log, stderr=log, start_new_session=True,
        )
    ]  # fmt: skip
    for i in range(workers):
        procs.append(
            subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nanny" if nanny else "--no-nanny",
                 "--nthreads", "1",
                 "--no-dashboard", "--local-directory", str(tmp_path / f"dask-worker-{i}")],
                stdout=log, stderr=log, start_new_session=True, cwd=tmp_path,
            )
        )  # fmt: skip
    _wait(lambda: log_path.read_text().count("Registered to") >= workers, 120, "the workers joined")
    return address, procs, log


def _end(procs, log) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGCONT)
            p.kill()
        p.wait(10)
    log.close()


class _Pid:
    """A process known by its pid only (the worker process a nanny started)."""

    def __init__(self, pid: int):
        self.pid = pid

    def send_signal(self, sig) -> None:
        os.kill(self.pid, sig)


def _children(pid: int) -> list[int]:
    """The child processes of ``pid``, of every thread (a nanny starts its worker from another thread)."""
    return [int(k) for t in Path(f"/proc/{pid}/task").iterdir() for k in (t / "children").read_text().split()]


@pytest.fixture(params=["no nanny", "the nanny alive"])
def one_worker(tmp_path, request):
    nanny = request.param == "the nanny alive"
    address, procs, log = _cluster(tmp_path, 1, nanny=nanny)
    stopped = procs[1]
    if nanny:  # the worker is the nanny's child, beside multiprocessing's resource tracker
        kids = [
            k for k in _children(procs[1].pid) if b"resource_tracker" not in Path(f"/proc/{k}/cmdline").read_bytes()
        ]
        assert len(kids) == 1, kids
        stopped = _Pid(kids[0])
    yield address, stopped
    if nanny:
        try:
            os.kill(stopped.pid, signal.SIGCONT)
        except ProcessLookupError:
            pass
    _end(procs, log)


@pytest.fixture
def two_workers(tmp_path):
    address, procs, log = _cluster(tmp_path, 2)
    yield address, procs[1]
    _end(procs, log)


def _finished(out: Path) -> set:
    return {p.parent.name for p in (out / "runs").glob("*/summary.json")}


def _table(out: Path) -> set:
    with open(out / "sweep.csv", newline="") as f:
        return {r["run_id"] for r in csv.DictReader(f) if r["stop_reason"] != "error"}


def _sweep(tmp_path, address, timeout):
    scn = tmp_path / "s.toml"
    scn.write_text(SWEEP)
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-m", "pyco", "sweep", str(scn), "--out", str(out), "--scheduler", address,
         "--timeout", str(timeout)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    return p, out


def test_the_only_worker_stopped_ends_the_sweep_in_one_line_with_the_finished_runs(one_worker, tmp_path):
    address, worker = one_worker
    timeout = 5
    p, out = _sweep(tmp_path, address, timeout)
    try:
        _wait(lambda: len(_finished(out)) >= 2 or p.poll() is not None, 120, "two runs finished")
        assert p.poll() is None, p.communicate()
        worker.send_signal(signal.SIGSTOP)
        t0 = time.monotonic()
        _, err = p.communicate(timeout=timeout + SLACK + 60)
        took = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
    print(f"the only worker stopped: the sweep ended {took:.1f} s after the stop (--timeout {timeout})")
    assert took <= timeout + SLACK, f"the sweep ended {took:.1f} s after the stop"
    errors = [line for line in err.splitlines() if not line.startswith("pyco: sweep: ")]  # the progress meter
    assert p.returncode in (1, 130) and one_error_line("\n".join(errors) + "\n"), err
    assert "no worker answering" in err, err
    finished = _finished(out)
    assert finished and _table(out) == finished, (sorted(_table(out)), sorted(finished))


def test_a_stopped_worker_s_points_run_on_the_other_worker(two_workers, tmp_path):
    address, worker = two_workers
    p, out = _sweep(tmp_path, address, 5)
    try:
        _wait(lambda: len(_finished(out)) >= 2 or p.poll() is not None, 120, "two runs finished")
        worker.send_signal(signal.SIGSTOP)
        stdout, err = p.communicate(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, (stdout, err)
    assert len(_table(out)) == 24 == len(_finished(out)), stdout
    assert "Traceback" not in err, err
    assert os.path.exists(out / "sweep.csv")
