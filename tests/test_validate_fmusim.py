"""``pyco validate --fmusim PATH``: the plumbing of the run in the FMI standard's importer.

fmusim is not on PyPI or in Debian (it is built from modelica/Reference-FMUs), so this suite
cannot run the real one; it runs a stand-in written here that records how it was called and
answers as fmusim does (exit 0 and a CSV, or a log line on stdout and exit 3). What is tested is
pyco's side: every interface of each FMU is run with a communication step that divides the
parts' period, a failing run or a damaged output is a problem with fmusim's last log line, and a
bad ``--fmusim`` is one line with exit 2. The run of the real fmusim 0.0.39 on the shipped FMUs
is the command ``pyco validate --fmusim PATH`` itself.
"""

from __future__ import annotations

import json
import os
import stat
import sys

import pytest

from pyco.export.parts import part_fmu_path

STAND_IN = """#!{python}
import json, os, sys
args = sys.argv[1:]
with open(os.environ["FAKE_FMUSIM_LOG"], "a") as log:
    log.write(json.dumps(args) + "\\n")
mode = os.environ.get("FAKE_FMUSIM_MODE", "ok")
interface = args[args.index("--interface-type") + 1]
if mode == "fail" and interface == "me":
    print("[Error] fmi2NewDiscreteStates: something the FMU refused")
    print("Simulation failed.")
    sys.exit(3)
with open(args[args.index("--output-file") + 1], "w") as out:
    out.write("time,z\\n0,10\\n0.01,9.99\\n")
    out.write("0.02,nan\\n" if mode == "nan" else "0.02,9.98\\n")
"""


@pytest.fixture
def validate(pyco_here, tmp_path):
    """``pyco validate --fmusim STAND-IN FMUS`` in this process: the result and the stand-in's calls."""

    def run(*fmus, mode="ok", fmusim=None):
        return _validate(pyco_here, tmp_path, *fmus, mode=mode, fmusim=fmusim)

    return run


def _validate(pyco_here, tmp_path, *fmus, mode="ok", fmusim=None):
    exe = tmp_path / "fmusim"
    exe.write_text(STAND_IN.format(python=sys.executable))
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    log = tmp_path / "calls.jsonl"
    env = {**os.environ, "FAKE_FMUSIM_LOG": str(log), "FAKE_FMUSIM_MODE": mode}
    env.pop("PYCO_FMUSIM", None)
    r = pyco_here("validate", "--fmusim", fmusim or exe, *fmus, env=env)
    calls = [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
    return r, calls


def test_every_interface_of_each_fmu_runs_at_a_step_that_divides_the_parts_period(tmp_path, validate):
    r, calls = validate("VerticalQuadrotor", "fmi3/VelocityQuadrotor")
    assert r.returncode == 0, r.stdout + r.stderr
    ran = sorted((c[c.index("--interface-type") + 1], os.path.basename(c[-1])) for c in calls)
    assert ran == [("cs", "VelocityQuadrotor.fmu"), ("cs", "VerticalQuadrotor.fmu")] + [
        ("me", "VelocityQuadrotor.fmu"),
        ("me", "VerticalQuadrotor.fmu"),
    ]
    for c in calls:
        step = float(c[c.index("--output-interval") + 1])
        assert round(0.03 / step) * step == pytest.approx(0.03, abs=1e-12)  # divides the period
        assert os.path.isabs(c[-1])  # fmusim runs in a folder of its own
    assert "OK (FMPy; fmusim cs, me)" in r.stdout
    assert r.stdout.strip().endswith("0 problems in 2 FMUs")


def test_a_part_fmu_has_only_its_co_simulation_interface_run(tmp_path, validate):
    r, calls = validate(part_fmu_path("AdaptiveGain"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert [c[c.index("--interface-type") + 1] for c in calls] == ["cs"]
    assert "OK (FMPy; fmusim cs)" in r.stdout


@pytest.mark.parametrize(
    "mode, problem",
    [("fail", "fmusim me: exit 3: Simulation failed."), ("nan", "fmusim cs: output line 4 holds nan")],
)
def test_a_failing_run_or_a_non_finite_output_is_a_problem_and_exit_1(tmp_path, mode, problem, validate):
    r, _ = validate("VerticalQuadrotor", mode=mode)
    assert r.returncode == 1
    assert f"  {problem}" in r.stdout.splitlines()
    assert "Traceback" not in r.stderr


def test_a_bad_fmusim_is_one_line_and_exit_2(tmp_path, validate):
    not_executable = tmp_path / "fmusim.txt"
    not_executable.write_text("")
    for bad in (tmp_path / "missing", not_executable):
        r, calls = validate("VerticalQuadrotor", fmusim=bad)
        assert r.returncode == 2 and not calls
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"pyco: error: --fmusim {bad}: not an executable file")
