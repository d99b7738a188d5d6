"""Scenario files: validation, overrides and the CLI's handling of bad input."""

import re
from pathlib import Path

import pytest
from conftest import one_error_line

from pyco import scenario as sc
from pyco.errors import ScenarioError

ROOT = Path(__file__).resolve().parent.parent
MINIMAL = """
[run]
end_time = 1.0
[plant]
fmu = "VerticalQuadrotor"
[observer]
period = 0.03
[controller]
gain = 5.0
"""


@pytest.fixture
def pyco(pyco_here):
    """``pyco ARGS`` in this process."""
    return pyco_here


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_minimal_scenario_fills_defaults(tmp_path):
    scn = sc.load(write(tmp_path, MINIMAL))
    assert scn["observer"]["delay"] == 0.0 and scn["controller"]["kind"] == "P"
    assert scn["run"]["seed"] == 0 and not scn.has("adaptive")


@pytest.mark.parametrize(
    "edit, message",
    [
        (("[controller]\ngain = 5.0", "[controller]\ngain = 5.0\ngian = 3"), r"\[controller\] gian: unknown key"),
        (("gain = 5.0", 'gain = "high"'), r"\[controller\] gain: got 'high', expected a number > 0 and <= 10000 m/s"),
        (
            ("period = 0.03", "period = -0.03"),
            r"\[observer\] period: got -0.03, expected a number >= 0.0001 and <= 10 s",
        ),
        (("period = 0.03", "period = 0"), r"\[observer\] period: got 0, expected a number >= 0.0001"),
        (('fmu = "VerticalQuadrotor"', 'fmu = "nowhere/Missing.fmu"'), r"\[plant\] fmu: FMU not found"),
        (("[run]", "[rnu]"), r"\[rnu\]: unknown table"),
        (
            ("end_time = 1.0", 'end_time = 1.0\n[covariance]\nmethod = "fft"'),
            r"\[covariance\] method: got 'fft', expected one of \"aligned\", \"current\", \"theta_past\"",
        ),
        (("end_time = 1.0", "end_time = 1.0\n[adaptive]\np = 0.1\ni = 0.1"), r"\[adaptive\]: needs a \[covariance\]"),
        (("gain = 5.0", "gain = 5.0 ]]"), r"invalid TOML"),
        (
            ('fmu = "VerticalQuadrotor"', 'fmu = "VerticalQuadrotor"\nparameters = {m = "x"}'),
            r"\[plant\] parameters: m: got 'x', expected a table of numbers",
        ),
    ],
)
def test_bad_scenarios_give_one_line_errors(tmp_path, edit, message, pyco):
    p = write(tmp_path, MINIMAL.replace(*edit))
    with pytest.raises(ScenarioError, match=message):
        sc.load(p)
    out = tmp_path / "out"
    r = pyco("run", str(p), "--out", str(out))
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert all(line.startswith("pyco: error: ") and str(p) in line for line in lines)
    assert re.search(message, lines[0])
    assert len(lines) == (2 if "rnu" in message else 1)  # [rnu] is unknown and [run] is missing
    assert not out.exists()


def test_unknown_fmu_parameter_is_an_error(tmp_path, pyco):
    p = write(
        tmp_path, MINIMAL.replace('fmu = "VerticalQuadrotor"', 'fmu = "VerticalQuadrotor"\nparameters = {mass = 1.0}')
    )
    r = pyco("run", str(p), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "[plant] parameters.mass: VerticalQuadrotor.fmu has no parameter 'mass'" in r.stderr
    assert one_error_line(r.stderr) and not (tmp_path / "o").exists(), r.stderr


def test_missing_scenario_file(tmp_path, pyco):
    r = pyco("run", str(tmp_path / "nope.toml"), cwd=tmp_path)
    assert r.returncode == 2 and "scenario file not found" in r.stderr
    assert one_error_line(r.stderr) and r.stdout == "", r.stderr
    assert not (tmp_path / "results").exists()


def test_overrides(tmp_path, pyco):
    p = write(tmp_path, MINIMAL)
    scn = sc.load(p, ["controller.gain=30", "plant.parameters.wind_mean=-1.5", 'observer.kind="ideal"'])
    assert scn["controller"]["gain"] == 30.0
    assert scn["plant"]["parameters"] == {"wind_mean": -1.5}
    with pytest.raises(ScenarioError, match=r"^--set controller.gainn: unknown key"):  # the file never held it
        sc.load(p, ["controller.gainn=3"])
    with pytest.raises(ScenarioError, match="expected KEY=VALUE"):
        sc.load(p, ["controller.gain"])
    r = pyco("run", str(p), "--set", "observer.period=abc", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "pyco: error: --set observer.period: got 'abc', expected a number" in r.stderr
    assert one_error_line(r.stderr) and not (tmp_path / "o").exists(), r.stderr


def test_period_not_representable_in_ticks(tmp_path, pyco):
    p = write(
        tmp_path,
        MINIMAL.replace("end_time = 1.0", "end_time = 1.0\nticks_per_second = 1000").replace(
            "period = 0.03", "period = 0.0333333"
        ),
    )
    r = pyco("run", str(p), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "not a whole number of ticks" in r.stderr
    assert one_error_line(r.stderr) and not (tmp_path / "o").exists(), r.stderr


def test_docs_are_generated_from_the_schema():
    from pyco.scenario import schema

    doc = (ROOT / "docs" / "scenarios.md").read_text()
    assert doc == schema.markdown(), "docs/scenarios.md is stale: python -m pyco.scenario.schema > docs/scenarios.md"
    for name, table in schema.TABLES.items():
        assert f"## `[{name}]`" in doc
        for key in table.specs():
            assert f"| `{key}` |" in doc
