"""Sweeps around signals and faults: interrupts, dead workers, unreadable summaries, a locked folder.

The tests of signals and of the lock drive ``pyco sweep`` in a subprocess, as a user's shell or
a job scheduler would, and check what is left: the exit code, the time to stop, no process of
the sweep alive, and a ``sweep.csv`` with every run that finished.  The others (damaged
summaries, bad grids, failed runs, Dask addresses) run ``pyco sweep`` in this process.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from conftest import maps_library_under, run_pyco_captured, wait_until, write_broken_fmu

#: hovering runs of about a second each (no stop before end_time)
SLOW = """
[run]
end_time = 300.0
seed = 1
[plant]
fmu = "VerticalQuadrotor"
parameters = {z0 = 6.0, vz0 = 0.0}
[observer]
period = 0.03
delay = 0.15
[controller]
gain = 5.0
theta_ref = 0.0
[covariance]
[sweep]
"controller.gain" = [2.0, 3.0, 4.0, 5.0]
"plant.parameters.wind_mean" = [-1.0, -0.5, 0.0, 0.5, 1.0]
"""


@pytest.fixture
def slow(tmp_path):
    p = tmp_path / "slow.toml"
    p.write_text(SLOW)
    return p


def sweep(*args, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "pyco", "sweep", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def children(pid):
    """Pids of the direct children of ``pid`` (from /proc)."""
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(d.name))
    return kids


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_for_summaries(out, n, timeout=90):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if len(list((out / "runs").glob("*/summary.json"))) >= n:
            return
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} runs finished in {timeout} s")


def table(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    d = tmp_path_factory.mktemp("whole")
    (d / "slow.toml").write_text(SLOW)
    p = sweep(d / "slow.toml", "--out", d / "out", "--jobs", "2")
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert "Exception ignored" not in err and "Traceback" not in err, err  # workers leave quietly
    return (d / "out" / "sweep.csv").read_text()


@pytest.mark.parametrize("how", ["SIGINT twice", "SIGTERM"])
def test_an_interrupted_parallel_sweep_stops_keeps_its_runs_and_resumes(slow, tmp_path, how, uninterrupted):
    out = tmp_path / "out"
    p = sweep(slow, "--out", out, "--jobs", "2")
    wait_for_summaries(out, 3)
    workers = children(p.pid)
    assert len(workers) >= 2
    t0 = time.monotonic()
    if how == "SIGTERM":
        p.send_signal(signal.SIGTERM)
    else:
        p.send_signal(signal.SIGINT)
        # the second one while the sweep winds down: once a worker has gone (or the sweep has ended)
        wait_until(lambda: p.poll() is not None or not all(alive(w) for w in workers), "the sweep winding down", 30)
        p.send_signal(signal.SIGINT)  # a no-op if the sweep has ended
    _, err = p.communicate(timeout=30)
    elapsed = time.monotonic() - t0
    assert p.returncode == 130, err
    assert elapsed < 30.0, elapsed  # the workers' grace is 3 s; a hang would be the full timeout
    assert "Traceback" not in err
    deadline = time.monotonic() + 2.0  # killed processes are reaped by init
    while any(alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(alive(w) for w in workers), "a worker outlived the sweep"
    finished = sorted(s.parent.name for s in (out / "runs").glob("*/summary.json"))
    rows = table(out / "sweep.csv")
    assert 3 <= len(rows) < 20 and sorted(r["run_id"] for r in rows) == finished
    assert not list(out.rglob("*.tmp"))
    again = sweep(slow, "--out", out, "--jobs", "2")
    stdout, err = again.communicate(timeout=300)
    assert again.returncode == 0, err
    assert f"({len(finished)} already done, 0 failed)" in stdout, (stdout, err, finished)  # err: why a run reran
    assert (out / "sweep.csv").read_text() == uninterrupted


def test_workers_die_with_a_killed_parent(tmp_path):
    """SIGKILL leaves the parent no say: the workers, in the middle of long runs, get SIGTERM from the kernel."""
    scn = tmp_path / "long.toml"
    scn.write_text(SLOW.replace("end_time = 300.0", "end_time = 20000.0"))  # runs of tens of seconds
    p = sweep(scn, "--out", tmp_path / "out", "--jobs", "2")
    fmus = os.path.join(tempfile.gettempdir(), "pyco-fmu-")  # where a worker unzips its FMU

    def two_inside_a_run():  # imported and inside a run: two workers hold the FMU binary each unzipped
        if p.poll() is not None:
            return "ended"
        found = [w for w in children(p.pid) if maps_library_under(w, f"{fmus}{w}-")]
        return found if len(found) >= 2 else None

    try:
        running = wait_until(two_inside_a_run, "two workers inside a run", every=0.05)
        assert running != "ended", p.communicate()
        workers = children(p.pid)  # the workers (and multiprocessing's resource tracker)
        assert set(running) <= set(workers)
    finally:
        p.kill()
        p.wait()
    deadline = time.monotonic() + 3.0
    while any(alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(alive(w) for w in workers)
    assert not list((tmp_path / "out").rglob("*.tmp"))


def _holder(lock: Path) -> str:
    try:
        return lock.read_text()
    except OSError:
        return ""


def test_a_second_sweep_on_the_same_folder_is_refused(slow, tmp_path, pyco_here):
    out = tmp_path / "out"
    first = sweep(slow, "--out", out, "--jobs", "1")
    try:
        # the first sweep holds the lock once it has written its pid into it
        wait_until(
            lambda: _holder(out / ".pyco.lock").startswith(f"{first.pid} ") or first.poll() is not None, "the lock"
        )
        assert first.poll() is None, first.communicate()
        second = pyco_here("sweep", slow, "--out", out)
        assert second.returncode == 2, second.stderr
        assert second.stderr.startswith(f"pyco: error: --out {out}: is being written by pid {first.pid} (pyco sweep")
        assert len(second.stderr.splitlines()) == 1
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=30)


FAST = SLOW.replace("end_time = 300.0", "end_time = 5.0")


@pytest.fixture(scope="module")
def fast_sweep(tmp_path_factory):
    """``(scenario, folder)``: the 20 points of ``FAST`` swept once (in this process), for tests to copy."""
    d = tmp_path_factory.mktemp("fast")
    (d / "fast.toml").write_text(FAST)
    r = run_pyco_captured("sweep", d / "fast.toml", "--out", d / "out", "--jobs", "1")
    assert r.returncode == 0, r.stderr
    return d / "fast.toml", d / "out"


@pytest.mark.parametrize("damage", ["not UTF-8", "not an object", "a folder", "not JSON"])
def test_an_unreadable_summary_is_rerun_with_a_warning(tmp_path, damage, fast_sweep, pyco_here):
    scn, done = fast_sweep
    out = tmp_path / "out"
    shutil.copytree(done, out)  # a finished sweep of its own, to damage
    whole = (out / "sweep.csv").read_text()
    victim = sorted((out / "runs").iterdir())[3] / "summary.json"
    if damage == "not UTF-8":
        victim.write_bytes(b"\xff\xfe{\x00")
    elif damage == "not an object":
        victim.write_text(json.dumps([1, 2]))
    elif damage == "not JSON":
        victim.write_text("{")
    else:
        victim.unlink()
        victim.mkdir()
    r = pyco_here("sweep", scn, "--out", out, "--jobs", "1")
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert f"pyco: warning: runs/{victim.parent.name}/summary.json" in r.stderr
    assert "running the point again" in r.stderr
    assert "(19 already done, 0 failed)" in r.stdout
    assert (out / "sweep.csv").read_text() == whole
    json.loads(victim.read_text())
    assert (done / "sweep.csv").read_text() == whole  # the copy was swept, not the original


def test_every_bad_grid_point_is_reported_before_anything_runs(tmp_path, pyco_here):
    scn = tmp_path / "bad.toml"
    scn.write_text(
        FAST.replace(
            '"controller.gain" = [2.0, 3.0, 4.0, 5.0]',
            '"controller.gain" = [2.0, -3.0, 4.0]\n"plant.parameters.nope" = [1.0]',
        )
    )
    out = tmp_path / "out"
    t0 = time.monotonic()
    r = pyco_here("sweep", scn, "--out", out)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.splitlines()
    assert lines[0] == f"pyco: error: {scn}: [sweep]: 15 of 15 grid points are invalid (nothing was run):"
    nope = [line for line in lines if "parameters.nope:" in line]
    gain = [line for line in lines if "[controller] gain" in line]
    # FMU parameters are checked where the schema holds: the 10 points with a valid gain
    assert len(nope) == 1 and "has no parameter 'nope'" in nope[0] and "[10 points: " in nope[0]
    assert len(gain) == 1 and "5 points: " in gain[0] and "controller.gain=-3.0" in gain[0]
    assert not out.exists()
    assert time.monotonic() - t0 < 60  # nothing ran: 15 points are not 15 runs


def test_failed_runs_are_explained_and_retried(tmp_path, pyco_here):
    """A run that fails at run time (a binary that cannot be loaded) prints its reason; --retry-failed reruns it."""
    from pyco.paths import fmu_path

    fmu = tmp_path / "Plant.fmu"
    good = fmu_path("VerticalQuadrotor", 2).read_bytes()
    write_broken_fmu(fmu)
    scn = tmp_path / "s.toml"
    scn.write_text(FAST.replace('fmu = "VerticalQuadrotor"', f'fmu = "{fmu}"'))
    out = tmp_path / "out"
    r = pyco_here("sweep", scn, "--out", out, "--jobs", "2")
    assert r.returncode == 1, r.stderr
    assert "20 of 20 runs failed; the first 3:" in r.stdout
    reasons = [line for line in r.stdout.splitlines() if line.startswith("  0")]
    assert len(reasons) == 3 and all(
        "controller.gain=" in line and "Plant.fmu: initialization failed" in line for line in reasons
    )
    r = pyco_here("sweep", scn, "--out", out, "--jobs", "2")
    assert r.returncode == 1 and "(20 already done, 20 failed)" in r.stdout  # a plain resume keeps the failures
    fmu.write_bytes(good)
    r = pyco_here("sweep", scn, "--out", out, "--jobs", "2", "--retry-failed")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "(0 already done, 0 failed)" in r.stdout
    assert all(row["stop_reason"] == "end_time" for row in table(out / "sweep.csv"))


def test_dask_addresses_that_do_not_work_end_in_one_line_within_the_timeout(tmp_path, pyco_here):
    import socket
    import threading

    from dask.distributed import LocalCluster

    scn = tmp_path / "fast.toml"
    scn.write_text(FAST)
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(8)
    accepted = []
    threading.Thread(target=lambda: accepted.append(listener.accept()), daemon=True).start()

    def attempt(address):
        t0 = time.monotonic()
        r = pyco_here("sweep", scn, "--out", tmp_path / "o", "--scheduler", address, "--timeout", "2")
        return r, time.monotonic() - t0

    try:
        # a TCP service that accepts and says nothing: not a Dask scheduler
        r, took = attempt(f"tcp://127.0.0.1:{listener.getsockname()[1]}")
        assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
        assert "no answer as a Dask scheduler within 2 s" in r.stderr and took < 15
    finally:
        listener.close()
    r, _ = attempt("tcp://nonsense:::")
    assert r.returncode == 2 and r.stderr.startswith("pyco: error: --scheduler tcp://nonsense:::: cannot connect")
    assert len(r.stderr.splitlines()) == 1
    with LocalCluster(n_workers=0, processes=True, host="127.0.0.1", dashboard_address=None) as cluster:
        r, took = attempt(cluster.scheduler_address)
    assert r.returncode == 2 and "no worker joined within 2 s" in r.stderr and took < 15, r.stderr
    assert not (tmp_path / "o" / "sweep.csv").exists()  # nothing ran: no empty table
