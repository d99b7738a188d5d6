"""Failures that stay put and are named.

A point that failed is recorded as failed and not run again on resume (but with
``--retry-failed``); a fault of the environment (a file size limit, a full disk) stops the whole
sweep in one line naming the file and the errno, with every finished point in ``sweep.csv``; a
finished point's summary carries a checksum that a resume checks before it trusts the summary;
the messages say what is true.
"""

from __future__ import annotations

import csv
import errno
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import TINY, one_error_line, pyco_main, write_broken_fmu

#: a point that runs a long time (a large time series), after two short ones
LONG_POINT = TINY + '\n[sweep]\n"run.end_time" = [0.3, 0.4, 200.0]\ntimeseries = true\n'


def _table(out: Path) -> dict[str, dict]:
    with open(out / "sweep.csv", newline="") as f:
        return {r["run_id"]: r for r in csv.DictReader(f)}


def _summaries(out: Path) -> dict[str, float]:
    return {p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/summary.json")}


@pytest.mark.parametrize("how", ["an exception in the run", "an FMU that does not load"])
def test_a_failed_point_is_not_run_again_on_resume_but_with_retry_failed(tmp_path, how, monkeypatch, capsys):
    import pyco.scenario

    scn = tmp_path / "s.toml"
    if how == "an exception in the run":  # raised out of the run (a minimal summary: no end_time)
        scn.write_text(TINY + '\n[sweep]\n"controller.gain" = [2.0, 3.0]\n')
        real = pyco.scenario.run

        def run(s, *args, **kwargs):
            if s.raw["controller"]["gain"] == 3.0:
                raise RuntimeError("injected")
            return real(s, *args, **kwargs)

        monkeypatch.setattr(pyco.scenario, "run", run)
    else:  # a run that stops with an error (a full summary)
        broken = write_broken_fmu(tmp_path / "Broken.fmu")
        scn.write_text(TINY + f'\n[sweep]\n"plant.fmu" = ["VerticalQuadrotor", "{broken}"]\n')
    out = tmp_path / "out"
    rc, _, _ = pyco_main("sweep", scn, "--out", out, "--jobs", "1", capsys=capsys)
    first = _table(out)
    assert rc == 1 and sorted(r["stop_reason"] for r in first.values()) == ["end_time", "error"], first
    failed = next(i for i, r in first.items() if r["stop_reason"] == "error")
    assert ("injected" if how == "an exception in the run" else "Broken.fmu") in first[failed]["error"]
    stamps = _summaries(out)
    for _ in range(2):
        rc, stdout, err = pyco_main("sweep", scn, "--out", out, "--jobs", "1", capsys=capsys)
        assert rc == 1 and "(2 already done, 1 failed)" in stdout, (stdout, err)
        assert "warning" not in err, err
    assert _summaries(out) == stamps, "a point ran again"
    assert _table(out) == first
    assert not list(out.rglob("*.unreadable-*")), "summaries set aside as unreadable"
    rc, stdout, _ = pyco_main("sweep", scn, "--out", out, "--jobs", "1", "--retry-failed", capsys=capsys)
    assert rc == 1 and "(1 already done, 1 failed)" in stdout, stdout
    assert _summaries(out)[failed] != stamps[failed], "--retry-failed did not run the failed point"


@pytest.mark.parametrize("edit", ["another number", "NaN", "a field removed"])
def test_an_edited_summary_fails_its_checksum_and_the_point_runs_again(tmp_path, edit, capsys):
    scn = tmp_path / "s.toml"
    scn.write_text(TINY + '\n[sweep]\n"controller.gain" = [2.0, 3.0]\n')
    out = tmp_path / "out"
    assert pyco_main("sweep", scn, "--out", out, "--jobs", "1", capsys=capsys)[0] == 0
    table = (out / "sweep.csv").read_text()
    path = sorted((out / "runs").glob("*/summary.json"))[0]
    s = json.loads(path.read_text())
    if edit == "another number":
        s["final_height"] = s["final_height"] + 1.0
    elif edit == "NaN":
        s["final_height"] = float("nan")
    else:
        del s["final_vz"]
    path.write_text(json.dumps(s, indent=2))
    rc, _, err = pyco_main("sweep", scn, "--out", out, "--jobs", "1", capsys=capsys)
    assert rc == 0 and "does not match its checksum" in err and "running the point again" in err, err
    assert (out / "sweep.csv").read_text() == table


def _limited(limit_bytes: int):
    def apply():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return apply


def test_a_file_size_limit_stops_the_sweep_in_one_line_with_the_finished_points(tmp_path):
    scn = tmp_path / "s.toml"
    scn.write_text(LONG_POINT)
    out = tmp_path / "out"
    r = subprocess.run(
        [sys.executable, "-m", "pyco", "sweep", str(scn), "--out", str(out), "--jobs", "1"],
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=_limited(200 * 1024),  # as ulimit -f 200
    )
    assert r.returncode == 1 and one_error_line(r.stderr), r.stderr
    long_id = sorted(p.name for p in (out / "runs").iterdir())[-1]
    assert f"runs/{long_id}/timeseries.csv: file too large [errno {errno.EFBIG} EFBIG]" in r.stderr, r.stderr
    assert "the sweep stopped (the 2 finished runs are in sweep.csv" in r.stderr, r.stderr
    table = _table(out)
    assert sorted(table) == sorted(p for p in _summaries(out)) and len(table) == 2, table
    assert all(row["stop_reason"] == "end_time" for row in table.values())


def test_a_full_disk_stops_the_sweep_in_one_line_naming_the_file(tmp_path, monkeypatch, capsys):
    import pyco.sweep.plan as plan

    scn = tmp_path / "s.toml"
    scn.write_text(TINY + '\n[sweep]\n"controller.gain" = [2.0, 3.0, 4.0]\n')
    out = tmp_path / "out"
    real = plan.write_atomic
    writes = []

    def write_atomic(path, data):  # the disk fills as the second point writes its summary
        writes.append(path)
        if len(writes) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, data)

    monkeypatch.setattr(plan, "write_atomic", write_atomic)
    rc, _, err = pyco_main("sweep", scn, "--out", out, "--jobs", "1", capsys=capsys)
    assert rc == 1 and one_error_line(err), err
    assert f"{writes[1]}: no space left on device [errno {errno.ENOSPC} ENOSPC]; the sweep stopped" in err, err
    assert len(writes) == 2, "the sweep went on after the disk was full"
    assert list(_table(out)) == [Path(writes[0]).parent.name]


def test_a_file_size_limit_in_a_run_is_one_line_with_the_file_and_errno(tmp_path):
    scn = tmp_path / "s.toml"
    scn.write_text(TINY.replace("end_time = 0.3", "end_time = 400.0"))
    r = subprocess.run(
        [sys.executable, "-m", "pyco", "run", str(scn), "--no-plot", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=_limited(200 * 1024),
    )
    assert r.returncode == 1 and one_error_line(r.stderr), r.stderr
    assert f": file too large [errno {errno.EFBIG} EFBIG]" in r.stderr and "oserror" not in r.stderr, r.stderr


def test_a_failed_run_says_so_on_stderr_with_its_step(tmp_path, capsys):
    fmu = write_broken_fmu(tmp_path / "Broken.fmu")
    scn = tmp_path / "s.toml"
    scn.write_text(TINY.replace('fmu = "VerticalQuadrotor"', f'fmu = "{fmu}"'))
    rc, stdout, err = pyco_main("run", scn, "--no-plot", "--out", tmp_path / "o", capsys=capsys)
    lines = err.splitlines()
    assert rc == 1 and lines[-1].startswith("pyco: error: the run failed"), err
    assert [line for line in lines if "error" in line] == lines[-1:] and "Broken.fmu" in lines[-1], err
    assert all(line.startswith("pyco: ") for line in lines), err
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["error"]["time"] is None  # failed to start


def test_the_failing_step_is_the_one_printed_not_the_last_recorded():
    from pyco.cli.run import failure_line, format_summary

    s = {"stop_reason": "error", "end_time": 4.98, "error": {"message": "x", "time": 5.01, "component": "plant"}}
    assert failure_line(s) == "the run failed at the step t = 5.010 s (plant): x"
    assert "error: x (at the step t = 5.010 s; the last recorded t = 4.980 s)" in format_summary(s).splitlines()


SLOW = TINY.replace("end_time = 0.3", "end_time = 60.0") + '\n[sweep]\n"controller.gain" = [2.0, 3.0, 4.0, 5.0]\n'


@pytest.mark.parametrize("delay", [0.0, 0.2, 0.5])
def test_a_sigterm_as_the_pool_starts_is_pyco_s_lines_only_and_names_only_files_that_exist(tmp_path, delay):
    scn = tmp_path / "s.toml"
    scn.write_text(SLOW)
    out = tmp_path / "out"
    p = subprocess.Popen(
        [sys.executable, "-m", "pyco", "sweep", str(scn), "--out", str(out), "--jobs", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while (
        not any((out / n).exists() for n in (".pyco.lock", ".sweep.lock"))
        and p.poll() is None
        and time.monotonic() < deadline
    ):
        time.sleep(0.01)
    time.sleep(delay)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "EOFError" not in err, err
    assert all(line.startswith("pyco: ") for line in err.splitlines()), err
    if not (out / "sweep.csv").exists():
        assert "sweep.csv" not in err, err
        assert "no run had finished" in err, err


def test_a_full_disk_during_export_names_the_archive(tmp_path, monkeypatch, capsys):
    import zipfile

    scn = tmp_path / "run.toml"
    scn.write_text(TINY)

    def writestr(self, *args, **kwargs):  # the device fills as the archive is written (no file named)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(zipfile.ZipFile, "writestr", writestr)
    out = tmp_path / "x"
    rc, _, err = pyco_main("export", scn, "--out", out, capsys=capsys)
    assert rc == 1 and one_error_line(err), err
    assert err.startswith(f"pyco: error: {out / 'run.ssp'}: no space left on device"), err
    assert f"[errno {errno.ENOSPC} ENOSPC]" in err and not out.exists(), err  # the folder it made is gone
