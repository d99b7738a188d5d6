"""One writer per result folder, and writes that stay inside ``--out``.

A folder one command holds (its ``.pyco.lock``) refuses every other command in one line that names
the holder's pid and command, exit 2, nothing written -- whatever the folder already holds.  The
holder is a child process that takes the lock and waits (no race to win); a short real race of two
``pyco run`` processes checks the same end to end.  A link planted at any level below ``--out``
is never written through: nothing outside ``--out`` changes.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import TINY, TINY_SWEEP, one_error_line, pyco_main, tree

HOLDER = """
import sys
from pyco.outlock import hold, set_command
set_command(sys.argv[2:])
with hold(sys.argv[1]):
    print("held", flush=True)
    sys.stdin.readline()
"""


class Holder:
    """A child process that holds ``out``'s lock, naming itself ``pyco COMMAND...``, until closed."""

    def __init__(self, out, *command):
        self.p = subprocess.Popen(
            [sys.executable, "-c", HOLDER, str(out), *command],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert self.p.stdout is not None and self.p.stdout.readline() == "held\n"

    def close(self):
        assert self.p.stdin is not None
        self.p.stdin.close()
        self.p.wait(30)


@pytest.fixture
def files(tmp_path):
    (tmp_path / "run.toml").write_text(TINY)
    (tmp_path / "sweep.toml").write_text(TINY_SWEEP)
    return tmp_path


def _command(name, files, out):
    return {
        "run": ["run", files / "run.toml", "--no-plot", "--out", out],
        "sweep": ["sweep", files / "sweep.toml", "--jobs", "1", "--out", out],
        "calibrate": ["calibrate", "hover_adaptive", "--jobs", "1", "--out", out],
        "reproduce": ["reproduce", "--quick", "--out", out],
        "export": ["export", files / "run.toml", "--out", out],
    }[name]


@pytest.mark.parametrize("holds", ["nothing", "a finished run"])
@pytest.mark.parametrize("second", ["run", "sweep", "calibrate", "reproduce", "export"])
def test_a_second_command_on_a_held_folder_is_one_line_naming_the_holder(files, holds, second, capsys):
    out = files / "out"
    if holds == "a finished run":
        assert pyco_main(*_command("run", files, out), capsys=capsys)[0] == 0
    holder = Holder(out, "sweep", "first.toml", "--out", str(out))
    try:
        before = tree(out)
        rc, _, err = pyco_main(*_command(second, files, out), capsys=capsys)
        after = tree(out)
    finally:
        holder.close()
    assert rc == 2 and one_error_line(err), err
    assert f"is being written by pid {holder.p.pid} (pyco sweep first.toml --out {out})" in err, err
    assert after == before, "the refused command wrote into the folder"
    assert not (out / ".pyco.lock").exists(), "the holder's lock file is left behind"


def test_a_folder_inside_a_held_folder_is_refused(files, capsys):
    out = files / "out"
    holder = Holder(out, "reproduce", "--out", str(out))
    try:
        rc, _, err = pyco_main(*_command("run", files, out / "mine"), capsys=capsys)
    finally:
        holder.close()
    assert rc == 2 and one_error_line(err), err
    assert f"lies inside {out}, which is being written by pid {holder.p.pid} (pyco reproduce" in err, err
    assert not (out / "mine").exists()


def test_a_run_never_writes_into_a_sweep_point(files, capsys):
    sw = files / "sw"
    assert pyco_main(*_command("sweep", files, sw), capsys=capsys)[0] == 0
    point = sorted((sw / "runs").iterdir())[0]
    before = tree(sw)
    rc, _, err = pyco_main(
        "run", files / "sweep.toml", "--no-plot", "--set", "controller.gain=99", "--out", point, capsys=capsys
    )
    assert rc == 2 and one_error_line(err) and "is a point of the sweep in" in err, err
    assert tree(sw) == before


def _final_and_recorded_gain(out: Path) -> tuple[float, float]:
    summary = json.loads((out / "summary.json").read_text())
    with open(out / "timeseries.csv", newline="") as f:
        last = list(csv.DictReader(f))[-1]
    return summary["final_gain"], float(last["gain"])


def test_two_real_runs_into_one_folder_give_one_result_and_one_refusal(files):
    scn = files / "long.toml"
    scn.write_text(TINY.replace("end_time = 0.3", "end_time = 3.0"))
    for i in range(3):
        out = files / f"rr{i}"
        procs = {
            gain: subprocess.Popen(
                [sys.executable, "-m", "pyco", "run", str(scn), "--no-plot", "--set", f"controller.gain={gain}"]
                + ["--out", str(out)],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            for gain in (11, 33)
        }
        ends = {gain: (p.wait(120), p.stderr.read() if p.stderr else "") for gain, p in procs.items()}
        for p in procs.values():
            for s in (p.stdout, p.stderr):
                if s:
                    s.close()
        codes = sorted(rc for rc, _ in ends.values())
        print(f"pair {i}: exit codes {codes}")
        final, recorded = _final_and_recorded_gain(out)
        assert final == recorded, f"pair {i}: a mixed folder (summary gain {final}, time series gain {recorded})"
        if codes == [0, 2]:  # they overlapped: the refused one said so in one line
            winner = next(g for g, (rc, _) in ends.items() if rc == 0)
            loser_err = next(err for rc, err in ends.values() if rc == 2)
            assert one_error_line(loser_err) and "is being written by pid" in loser_err, loser_err
            assert final == winner
        else:  # one ended before the other began: two complete runs, one after the other
            assert codes == [0, 0], ends


def _point(out: Path) -> Path:
    return sorted(p for p in (out / "runs").iterdir() if not p.name.startswith("."))[0]


def _swap(path: Path, target: Path) -> None:
    """Replace ``path`` (a file or folder) by a link to ``target``."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()
    path.symlink_to(target)


#: where a link is planted in a finished sweep folder; each leads to an empty folder or a file outside it
LINKS = {
    "runs/POINT": lambda out: _point(out),
    "runs/POINT/summary.json": lambda out: _point(out) / "summary.json",
    "runs": lambda out: out / "runs",
    "sweep.csv": lambda out: out / "sweep.csv",
    "fit.json": lambda out: out / "fit.json",
    "sweep.json": lambda out: out / "sweep.json",
    ".pyco.lock": lambda out: out / ".pyco.lock",
}


@pytest.fixture(scope="module")
def finished_sweep(tmp_path_factory):
    d = tmp_path_factory.mktemp("links")
    (d / "sweep.toml").write_text(TINY_SWEEP)
    from pyco.cli import main

    assert main(["sweep", str(d / "sweep.toml"), "--out", str(d / "sw"), "--jobs", "1"]) == 0
    return d


def _outside(tmp_path: Path) -> Path:
    outside = tmp_path / "outside"
    (outside / "d").mkdir(parents=True)
    (outside / "f").write_text("not pyco's\n")
    return outside


@pytest.mark.parametrize("where", list(LINKS))
def test_a_link_below_a_sweep_folder_is_never_written_through(finished_sweep, tmp_path, where, capsys):
    out = tmp_path / "sw"
    shutil.copytree(finished_sweep / "sw", out, symlinks=True)
    outside = _outside(tmp_path)
    path = LINKS[where](out)
    _swap(path, outside / ("f" if path.suffix else "d"))
    before = tree(outside)
    rc, _, err = pyco_main("sweep", finished_sweep / "sweep.toml", "--out", out, "--jobs", "1", capsys=capsys)
    assert tree(outside) == before, f"{where}: written outside --out"
    assert "Traceback" not in err
    if rc == 0:  # the sweep's own files: moved aside, and what the warning says is what was there
        assert "was a symbolic link to a" in err and "moved aside" in err, err
        assert (out / "sweep.csv").read_text() == (finished_sweep / "sw" / "sweep.csv").read_text()
    else:
        assert rc == 2 and one_error_line(err) and "symbolic link" in err, err


RUN_LINKS = ("summary.json", "timeseries.csv", "plot.png", ".pyco.lock")


@pytest.mark.parametrize("name", RUN_LINKS)
def test_a_link_in_a_run_folder_is_never_written_through(files, tmp_path, name, capsys):
    out = files / "r"
    assert pyco_main(*_command("run", files, out), capsys=capsys)[0] == 0
    outside = _outside(tmp_path)
    _swap(out / name, outside / "f")
    before = tree(outside)
    rc, _, err = pyco_main("run", files / "run.toml", "--out", out, capsys=capsys)
    assert tree(outside) == before, f"{name}: written outside --out"
    assert rc == 2 and one_error_line(err), err
    assert "symbolic link" in err or name == "summary.json", err  # that one is read: not a run's summary
    assert os.path.islink(out / name)


def test_a_link_in_an_export_folder_is_never_written_through(files, tmp_path, capsys):
    out = files / "x"
    out.mkdir()
    outside = _outside(tmp_path)
    (out / "run.ssp").symlink_to(outside / "f")
    before = tree(outside)
    rc, _, err = pyco_main(*_command("export", files, out), capsys=capsys)
    assert tree(outside) == before
    assert rc == 2 and one_error_line(err) and "symbolic link" in err, err
