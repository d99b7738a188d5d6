"""Refuse, don't clobber; files that appear together; leftovers of killed processes cleaned up.

Another scenario's run, another grid's sweep, a folder that is not a reproduction: one
``pyco: error:`` line naming ``--overwrite``, exit 2, and the folder byte-identical.  A refused
start makes nothing.  A run's files appear together (``summary.json`` last, listing them); an
interrupted write leaves the folder as it was.  The temp folders and files of dead processes
are removed by the next run, those of live processes kept.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

import pytest
from conftest import TINY_SWEEP, one_error_line, pyco_main, tree

from pyco.sweep import linear_fit


@pytest.fixture
def two(tmp_path):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text(TINY_SWEEP)
    b.write_text(TINY_SWEEP.replace("[2.0, 3.0, 4.0]", "[6.0, 7.0]"))
    return a, b


def _refused(rc, err):
    return rc == 2 and one_error_line(err) and "--overwrite" in err and "nothing was changed" in err


def test_a_run_into_another_scenarios_run_is_refused_the_same_scenario_replaces_it(two, tmp_path, capsys):
    a, b = two
    out = tmp_path / "out"
    assert pyco_main("run", a, "--out", out, "--no-plot", capsys=capsys)[0] == 0
    before = tree(out)
    rc, stdout, err = pyco_main("run", b, "--out", out, capsys=capsys)
    assert _refused(rc, err) and stdout == "" and str(a) in err, err
    assert tree(out) == before
    assert pyco_main("run", a, "--out", out, capsys=capsys)[0] == 0  # its own run: replaced
    assert json.loads((out / "summary.json").read_text())["files"] == ["timeseries.csv", "plot.png", "summary.json"]
    assert pyco_main("run", b, "--out", out, "--overwrite", "--no-plot", capsys=capsys)[0] == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["metadata"]["scenario_file"] == str(b) and s["files"] == ["timeseries.csv", "summary.json"]
    assert not (out / "plot.png").exists()  # the other run's plot does not stay beside this run's table


def test_a_sweep_into_another_grids_sweep_is_refused_its_own_resumes(two, tmp_path, capsys):
    a, b = two
    out = tmp_path / "out"
    assert pyco_main("sweep", a, "--out", out, "--jobs", "1", capsys=capsys)[0] == 0
    before = tree(out)
    for other in (
        ["sweep", b, "--jobs", "1"],
        ["sweep", a, "--jobs", "1", "--set", "controller.theta_ref=0.1"],
        ["run", a],
    ):
        rc, stdout, err = pyco_main(*other, "--out", out, capsys=capsys)
        assert _refused(rc, err) and stdout == "", (other, err)
        assert tree(out) == before, other
    rc, stdout, _ = pyco_main("sweep", a, "--out", out, "--jobs", "1", capsys=capsys)
    assert rc == 0 and "3 runs (3 already done, 0 failed)" in stdout
    rc, stdout, _ = pyco_main("sweep", b, "--out", out, "--jobs", "1", "--overwrite", capsys=capsys)
    assert rc == 0 and "2 runs (0 already done, 0 failed)" in stdout
    assert len(list((out / "runs").iterdir())) == 2  # not both sweeps mixed


def test_a_run_or_sweep_folder_is_not_a_reproduction(two, tmp_path, capsys):
    a, _ = two
    out = tmp_path / "out"
    assert pyco_main("run", a, "--out", out, "--no-plot", capsys=capsys)[0] == 0
    before = tree(out)
    rc, stdout, err = pyco_main("reproduce", "--quick", "--out", out, capsys=capsys)
    assert _refused(rc, err) and "not a reproduction" in err and stdout == "", err
    assert tree(out) == before


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_refused_start_creates_no_folder_and_no_lock(two, tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    a, _ = two
    monkeypatch.chdir(tmp_path)
    address = f"tcp://127.0.0.1:{_free_port()}"
    rc, _, err = pyco_main("sweep", a, "--scheduler", address, capsys=capsys)  # default folder under results/
    assert rc == 2 and one_error_line(err) and "connection refused" in err, err
    assert not (tmp_path / "results").exists()
    rc, _, err = pyco_main("sweep", a, "--scheduler", address, "--out", tmp_path / "new" / "deep", capsys=capsys)
    assert rc == 2 and not (tmp_path / "new").exists()


def test_an_interrupted_write_leaves_the_earlier_run_whole(two, tmp_path, capsys, monkeypatch):
    from pyco.results import Result

    a, _ = two
    out = tmp_path / "out"
    assert pyco_main("run", a, "--out", out, capsys=capsys)[0] == 0
    before = tree(out)

    def interrupted(self, path=None, **kw):
        open(path, "wb").close()
        raise KeyboardInterrupt

    monkeypatch.setattr(Result, "plot", interrupted)
    rc, _, err = pyco_main("run", a, "--out", out, capsys=capsys)
    assert rc == 130
    assert tree(out) == before  # the staging folder is gone, the earlier run untouched
    rc, _, err = pyco_main("run", a, "--out", tmp_path / "fresh", capsys=capsys)
    assert rc == 130 and not (tmp_path / "fresh").exists()  # nothing that looks like a result, no folder


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_the_leftovers_of_dead_processes_go_those_of_live_ones_stay(two, tmp_path, capsys, monkeypatch):
    import tempfile

    a, _ = two
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        dead = _dead_pid()
        out = tmp_path / "out"
        out.mkdir()
        made = {
            tmp / f"pyco-fmu-{dead}-abc": True,
            tmp / f"pyco-fmu-{live.pid}-abc": False,
            tmp / "pyco-fmu-oldformat": False,  # no pid: whose it is cannot be known
            tmp / f"pyco-recording-{dead}-abc.f64": True,  # a streamed recording of a killed run
            tmp / f"pyco-recording-{live.pid}-abc.f64": False,
            out / f".timeseries.csv.pyco-{dead}.x1.tmp": True,
            out / f".notes.{dead}.x1.tmp": False,  # not pyco's
            out / f".pyco-run-{dead}-x2.tmp": True,
            out / f".summary.json.pyco-{live.pid}.x3.tmp": False,
        }
        for p in made:
            p.mkdir() if "fmu" in p.name or "run" in p.name else p.write_text("")
        assert pyco_main("run", a, "--out", out, capsys=capsys)[0] == 0
        for p, gone in made.items():
            assert p.exists() != gone, p
        sweep = tmp_path / "sweep"
        assert pyco_main("sweep", a, "--out", sweep, "--jobs", "1", capsys=capsys)[0] == 0
        stale = sweep / "runs" / "0000-7ba292ad" / f".summary.json.pyco-{dead}.x4.tmp"
        kept = sweep / "runs" / "0000-7ba292ad" / f".summary.json.pyco-{live.pid}.x5.tmp"
        stale.write_text("")
        kept.write_text("")
        assert pyco_main("sweep", a, "--out", sweep, "--jobs", "1", capsys=capsys)[0] == 0
        assert not stale.exists() and kept.exists()
    finally:
        live.kill()
        live.wait()


@pytest.mark.parametrize("stderr", ["/dev/full", "closed pipe"])
def test_an_unwritable_stderr_keeps_the_documented_exit_code(tmp_path, stderr):
    cmd = [sys.executable, "-m", "pyco", "run", str(tmp_path / "missing.toml")]
    usage = [sys.executable, "-m", "pyco", "run", "--no-such-option"]
    for argv in (cmd, usage):
        if stderr == "/dev/full":
            with open("/dev/full", "w") as full:
                r = subprocess.run(argv, stderr=full, stdout=subprocess.DEVNULL, timeout=120)
        else:
            rfd, wfd = os.pipe()
            os.close(rfd)
            r = subprocess.run(argv, stderr=wfd, stdout=subprocess.DEVNULL, timeout=120)
            os.close(wfd)
        assert r.returncode == 2, (argv, r.returncode)


def test_fits_say_why_they_are_absent_or_weak():
    one = linear_fit([1.0], [2.0])
    assert one["a"] is None and "1 usable point" in one["note"]
    same = linear_fit([1.0, 1.0, 1.0], [1.0, 2.0, 3.0])
    assert same["a"] is None and "share one x" in same["note"]
    two = linear_fit([1.0, 2.0, float("nan")], [3.0, 5.0, 1.0])
    assert two["a"] == pytest.approx(2.0) and two["mae"] is None and "weak fit: 2 usable points" in two["note"]
    three = linear_fit([0.0, 1.0, 2.0], [1.0, 3.0, 5.0])  # y = 2 x + 1 exactly
    assert three["a"] == pytest.approx(2.0) and three["b"] == pytest.approx(1.0)
    assert three["mae"] == pytest.approx(0.0, abs=1e-12) and three["note"] is None


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_a_file_system_gone_read_only_is_one_line_and_exit_1(two, tmp_path, capsys, monkeypatch, command):
    import errno

    import pyco.atomic
    import pyco.results

    a, _ = two

    def read_only(path, chunks):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))

    # the atomic writer (pyco.atomic) as every writer calls it: write_atomic through its module, the CSV through results
    monkeypatch.setattr(pyco.atomic, "write_chunks_atomic", read_only)
    monkeypatch.setattr(pyco.results, "write_chunks_atomic", read_only)
    rc, _, err = pyco_main(
        command, a, "--out", tmp_path / "out", *(["--jobs", "1"] if command == "sweep" else []), capsys=capsys
    )
    lines = [line for line in err.splitlines() if not line.startswith(("pyco: warning: ", "pyco: note: "))]
    assert rc == 1 and len(lines) == 1 and lines[0].startswith("pyco: error: "), err
    assert "read-only file system" in lines[0] and "Traceback" not in err


def test_a_file_of_a_sweeps_name_that_no_sweep_wrote_is_not_replaced(two, tmp_path, capsys):
    a, _ = two
    out = tmp_path / "mine"
    out.mkdir()
    (out / "sweep.csv").write_text("my own table\n")
    rc, _, err = pyco_main("sweep", a, "--out", out, "--jobs", "1", capsys=capsys)
    assert _refused(rc, err) and (out / "sweep.csv").read_text() == "my own table\n", err
