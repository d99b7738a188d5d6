"""The command line around the work: output folders checked first, one exit-code rule, signals, help.

Exit codes: 0 done, 1 the work ran and found problems, 2 usage or input error, 130 interrupted.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import TINY, maps_library_under, wait_until, write_broken_fmu

from pyco.paths import scenario_dir

ROOT = Path(__file__).resolve().parent.parent
SWEEP = """
[run]
end_time = 5.0
[plant]
fmu = "VerticalQuadrotor"
[observer]
period = 0.03
delay = 0.15
[controller]
gain = 5.0
theta_ref = 0.0
[sweep]
"controller.gain" = [2.0, 3.0]
"""


def pyco(*args, cwd=None, env=None, timeout=120, **kw):
    return subprocess.run(
        [sys.executable, "-m", "pyco", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=timeout,
        **kw,
    )


def writers(tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(SWEEP)
    return {
        "run": ["run", "edge_landing"],
        "sweep": ["sweep", sweep],
        "reproduce": ["reproduce", "--quick"],
        "build": ["build", "--modelica", ROOT / "modelica"],
        "stability": ["stability"],
    }


@pytest.mark.parametrize("bad", ["/proc/x", "FILE/sub", "FILE"])
@pytest.mark.parametrize("command", ["run", "sweep", "reproduce", "build", "stability"])
def test_an_output_folder_that_cannot_be_written_is_one_line_and_exit_2_before_the_work(
    tmp_path, command, bad, pyco_here
):
    (tmp_path / "FILE").write_text("keep me\n")
    out = bad.replace("FILE", str(tmp_path / "FILE"))
    r = pyco_here(*writers(tmp_path)[command], "--out", out, cwd=tmp_path)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"pyco: error: --out {out}: "), r.stderr
    assert r.stdout == ""  # nothing ran
    assert (tmp_path / "FILE").read_text() == "keep me\n"
    assert not (tmp_path / "results").exists()


def test_the_output_check_leaves_nothing_behind(tmp_path):
    from pyco.cli.output import check_out_dir
    from pyco.errors import PycoError

    (tmp_path / "FILE").write_text("")
    with pytest.raises(PycoError, match=r"^--out .*FILE/a/b: .*FILE is a file, not a folder$"):
        check_out_dir(tmp_path / "FILE" / "a" / "b")
    assert check_out_dir(tmp_path / "new" / "deep") == tmp_path / "new" / "deep"
    assert not (tmp_path / "new").exists()  # the folders made for the check and its probe file are gone
    (tmp_path / "there").mkdir()
    check_out_dir(tmp_path / "there")
    assert (tmp_path / "there").is_dir() and os.listdir(tmp_path / "there") == []


def test_two_runs_started_at_once_keep_both_results(tmp_path):
    (tmp_path / "tiny.toml").write_text(TINY)  # 10 control steps: the two runs end as close together as they start
    cmd = [sys.executable, "-m", "pyco", "run", "tiny.toml", "--no-plot"]
    procs = [
        subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)
    ]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    runs = sorted((tmp_path / "results").iterdir())
    assert len(runs) == 2 and all(d.name.startswith("tiny-") for d in runs)
    for d in runs:
        assert json.loads((d / "summary.json").read_text())["stop_reason"] == "end_time"
        assert len((d / "timeseries.csv").read_text().splitlines()) == 1 + 11  # the header, t = 0, 0.03, ..., 0.3
    assert (runs[0] / "timeseries.csv").read_bytes() == (runs[1] / "timeseries.csv").read_bytes()


def test_output_files_are_0644_whatever_the_umask(tmp_path, pyco_here):
    (tmp_path / "tiny.toml").write_text(TINY)
    r = pyco_here("run", tmp_path / "tiny.toml", "--out", tmp_path / "o", umask=0o077)
    assert r.returncode == 0, r.stderr
    for name in ("timeseries.csv", "summary.json", "plot.png"):
        assert (tmp_path / "o" / name).stat().st_mode & 0o777 == 0o644, name


# --------------------------------------------------------------------------- exit codes
def test_exit_codes_follow_one_rule(tmp_path, pyco_here):
    # 1: a run that stopped with an error (its binary cannot be loaded); its files are written
    write_broken_fmu(tmp_path / "Broken.fmu")
    scn = tmp_path / "broken.toml"
    scn.write_text(
        (scenario_dir() / "fixed_gain_landing.toml")
        .read_text()
        .replace('fmu = "VerticalQuadrotor"', f'fmu = "{tmp_path / "Broken.fmu"}"')
    )
    r = pyco_here("run", scn, "--out", tmp_path / "o", "--no-plot")
    assert r.returncode == 1 and "stop: error" in r.stdout and "Traceback" not in r.stderr, r.stdout + r.stderr
    assert (tmp_path / "o" / "summary.json").is_file()
    # 2: input errors, whatever the command
    assert pyco_here("info", tmp_path / "nope.fmu").returncode == 2
    assert pyco_here("run", "no_such_scenario").returncode == 2
    assert pyco_here("validate", tmp_path / "nope.fmu").returncode == 2  # an FMU that is not there, as in pyco info
    assert pyco_here("bench", "master", "--steps", "0").returncode == 2
    assert pyco_here("bench", "vision", "--steps", "5").returncode == 2
    assert pyco_here("sweep", scn, "--jobs", "0").returncode == 2
    assert pyco_here("run", "--no-such-option").returncode == 2  # argparse's usage error
    # 0
    assert pyco_here("scenarios").returncode == 0


def test_the_process_exits_with_the_code_of_the_command(tmp_path):
    """The program (``python -m pyco``) exits with what the command returned: 2 and its one line, 0."""
    r = pyco("run", "no_such_scenario", "--out", tmp_path / "o")
    assert r.returncode == 2 and r.stdout == "" and r.stderr.startswith("pyco: error: "), r.stderr
    assert len(r.stderr.splitlines()) == 1
    assert pyco("--help").returncode == 0


def test_sigterm_during_a_run_unwinds_removes_the_unzipped_fmu_and_exits_130(tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    scn = tmp_path / "long.toml"
    scn.write_text(SWEEP.replace("end_time = 5.0", "end_time = 100000.0").split("[sweep]")[0])  # a long hover
    for sig in (signal.SIGTERM, signal.SIGHUP):
        p = subprocess.Popen(
            [sys.executable, "-m", "pyco", "run", scn, "--out", tmp_path / "o"],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        # inside the run: the FMU unzipped into the temp folder has its binary loaded
        wait_until(lambda p=p: maps_library_under(p.pid, str(tmp / "pyco-fmu-")) or p.poll() is not None, "the run")
        assert p.poll() is None, p.communicate()
        assert list(tmp.glob("pyco-fmu-*"))
        p.send_signal(sig)
        _, err = p.communicate(timeout=30)
        assert p.returncode == 130, err
        assert err.strip().endswith(f"pyco: interrupted ({sig.name})") and "Traceback" not in err
        assert not list(tmp.glob("pyco-fmu-*"))
        assert not (tmp_path / "o").exists() or not list((tmp_path / "o").iterdir())  # nothing half-written


# --------------------------------------------------------------------------- progress
class _Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


def test_progress_is_a_bar_on_a_terminal_and_plain_lines_in_a_log():
    from pyco.cli.progress import Progress

    log = _Stream(tty=False)
    with Progress(10, "run x", "s", every=0.0, stream=log) as p:
        for t in range(1, 11):
            p.update(t)
    text = log.getvalue()
    assert "\r" not in text and text.splitlines()[0].startswith("pyco: run x: 1/10 s (10 %")
    assert text.splitlines()[-1].startswith("pyco: run x: 10/10 s (100 %")
    quiet = _Stream(tty=False)
    with Progress(10, "run x", "s", every=60.0, stream=quiet) as p:
        p.update(5)
    assert quiet.getvalue() == ""  # a short job in a log prints nothing
    term = _Stream(tty=True)
    with Progress(10, "run x", "s", stream=term) as p:
        p.update(10)
    assert "\r" in term.getvalue() and "run x" in term.getvalue()


# --------------------------------------------------------------------------- help
def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield name, sub
                for inner, subsub in _subparsers(sub):
                    yield f"{name} {inner}", subsub


def test_every_option_has_help_with_its_default():
    from pyco.cli import make_parser

    seen = 0
    for name, sub in _subparsers(make_parser()):
        for action in sub._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            where = f"pyco {name} {'/'.join(action.option_strings) or action.dest}"
            assert action.help, f"{where}: no help"
            if action.option_strings and not isinstance(action, argparse._StoreTrueAction):
                assert "default" in action.help, f"{where}: help without its default"
            seen += 1
    assert seen > 30


def test_help_claims_no_timing_that_no_command_measures(pyco_here):
    r = pyco_here("reproduce", "--help")
    assert r.returncode == 0 and "minute" not in r.stdout and "about" not in r.stdout
    readme = (ROOT / "README.md").read_text()
    for claim in ("about 10 s", "about 30 s", "about 2 s", "about 2 minutes"):
        assert claim not in readme, claim


def test_the_readme_command_table_lists_every_command_and_option():
    from pyco.cli import make_parser

    readme = (ROOT / "README.md").read_text()
    table = readme[readme.index("## Commands") : readme.index("**Exit codes**")]
    for name, sub in _subparsers(make_parser()):
        if name == "bench":
            continue
        assert f"`pyco {name}" in table, name
        row = next(line for line in table.splitlines() if line.startswith(f"| `pyco {name}"))
        for action in sub._actions:
            for opt in action.option_strings:
                if opt not in ("-h", "--help"):
                    assert f"`{opt}" in row, f"pyco {name} {opt}"
