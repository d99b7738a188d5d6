"""A part of the loop taken from an FMU (``[controller] fmu = ...``, pyco/components/fmu_part.py).

Tested with pyco's own part FMUs (fmus/parts), given the parameter values the Python part runs
with (``pyco.export.parts.part_values``, read from the Python part the scenario builds):

- the run with the FMU in place of the Python part equals the run with the Python part, every
  recorded signal, for the controller (``fixed_gain_landing``; pyco's master delays its input by
  the observer's 0.15 s), the covariance monitor and the adaptive gain together
  (``hover_adaptive``) and the robot's velocity controller (``robot_hover``);
- a copy of the controller FMU whose variables are renamed (only its modelDescription.xml: the
  binary knows value references) runs with ``fmu_variables`` mapping them, and equals too; an
  output mapped to ``""`` (``stamp``: the sample time; ``error``: the part's initial value);
- an FMU that fails in its step ends the run as `error` with its message;
- a missing, mistyped or doubly mapped variable, an unknown mapping key or parameter, a file
  that is no FMI 2 Co-Simulation FMU: one line naming the file, key and variable, exit 2.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import run_pyco

from pyco import scenario
from pyco.components.fmu_part import FmuPart
from pyco.errors import ScenarioError
from pyco.export.parts import part_fmu_path, part_values
from pyco.paths import fmu_path, scenario_path

#: the tables under test, the part they replace and its FMU
PART_OF = {
    "controller": ("controller", None),
    "covariance": ("cov", "CovarianceMonitor"),
    "adaptive": ("adaptive", "AdaptiveGain"),
}


def _overrides(name, tables, *extra, fmus=None):
    """``--set`` overrides that take each table's part from its part FMU, with the values the
    Python part of the scenario runs with."""
    scn = scenario.load(scenario_path(name), list(extra))
    parts = {c.name: c for c in scenario.build(scn).components}
    out = list(extra)
    for table in tables:
        comp = parts[PART_OF[table][0]]
        fmu = (fmus or {}).get(table) or part_fmu_path(PART_OF[table][1] or type(comp).__name__)
        out.append(f'{table}.fmu="{fmu}"')
        for key, value in part_values(comp).items():
            if not key.endswith("_delay") and key not in comp.inputs:
                out.append(f"{table}.fmu_parameters.{key}={float(value)!r}")
    return out


def _assert_same_run(a, b):
    assert a.stop_reason == b.stop_reason
    np.testing.assert_array_equal(a.time, b.time)
    assert set(a.signals) == set(b.signals)
    for name in a.signals:
        np.testing.assert_allclose(b.signals[name], a.signals[name], rtol=1e-12, atol=1e-12, err_msg=name)


@pytest.mark.parametrize(
    "name, tables, extra",
    [
        ("fixed_gain_landing", ["controller"], []),
        ("hover_adaptive", ["covariance", "adaptive"], ["run.end_time=60"]),
        ("robot_hover", ["controller"], ["run.end_time=60"]),
    ],
)
def test_the_run_with_the_part_fmu_equals_the_run_with_the_python_part(name, tables, extra):
    python = scenario.run(scenario.load(scenario_path(name), extra))
    ov = _overrides(name, tables, *extra)
    system = scenario.build(scenario.load(scenario_path(name), ov))
    replaced = {c.name for c in system.components if isinstance(c, FmuPart)}
    assert replaced == {PART_OF[t][0] for t in tables}
    fmu = scenario.run(scenario.load(scenario_path(name), ov))
    _assert_same_run(python, fmu)
    assert len(fmu.time) > 500  # samples compared


def _renamed(tmp_path, renames):
    """A copy of the controller FMU with variables renamed in its model description."""
    src = part_fmu_path("DivergenceController")
    dst = tmp_path / "my_controller.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                for old, new in renames.items():
                    text, n = re.subn(f'name="{old}"', f'name="{new}"', text)
                    assert n == 1, old
                data = text.encode()
            zout.writestr(item, data)
    return dst


def test_an_fmu_with_other_names_runs_through_the_mapping(tmp_path):
    fmu = _renamed(tmp_path, {"theta": "divergence", "thrust": "F", "stamp": "t_cmd"})
    python = scenario.run(scenario.load(scenario_path("fixed_gain_landing")))
    ov = _overrides("fixed_gain_landing", ["controller"], fmus={"controller": fmu})
    with pytest.raises(ScenarioError, match=r"\[controller\] fmu: my_controller.fmu has no variable 'theta'"):
        scenario.build(scenario.load(scenario_path("fixed_gain_landing"), ov))
    mapped = ov + ['controller.fmu_variables={theta = "divergence", thrust = "F", stamp = "t_cmd"}']
    _assert_same_run(python, scenario.run(scenario.load(scenario_path("fixed_gain_landing"), mapped)))
    # the stamp left to pyco (the sample time) and the error output dropped (held at 0)
    dropped = ov + ['controller.fmu_variables={theta = "divergence", thrust = "F", stamp = "", error = ""}']
    run = scenario.run(scenario.load(scenario_path("fixed_gain_landing"), dropped))
    assert np.all(run["controller.error"] == 0.0) and np.ptp(python["controller.error"]) > 0
    np.testing.assert_allclose(run["controller.stamp"], python["controller.stamp"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(run["plant.z"], python["plant.z"])


@pytest.mark.parametrize(
    "extra, message",
    [
        (
            ['controller.fmu_variables={theta = "kind"}'],
            r"\[controller\] fmu: DivergenceController.fmu: variable "
            r"'kind' \(mapped from the controller's theta\) is a Integer parameter, expected a Real input",
        ),
        (
            ['controller.fmu_variables={thrust = "theta"}'],
            r"variable 'theta' \(mapped from the controller's thrust\) "
            r"is a Real input, expected a Real output",
        ),
        (
            ['controller.fmu_variables={theta = "nothing"}'],
            r"has no variable 'nothing' \(mapped from the "
            r"controller's theta\), expected a Real input",
        ),
        (
            ['controller.fmu_variables={gain = "theta"}'],
            r"\[controller\] fmu_variables: variable 'theta' of "
            r"DivergenceController.fmu is mapped from both theta and gain",
        ),
        (
            ['controller.fmu_variables={speed = "theta"}'],
            r"\[controller\] fmu_variables: 'speed' is not an input "
            r"or output of the controller",
        ),
        (
            ['controller.fmu_variables={theta = ""}'],
            r'fmu_variables: theta = "": the controller\'s input theta '
            r"is connected",
        ),
        (["controller.fmu_parameters.K=1.0"], r"\[controller\] fmu_parameters: K: the FMU has no variable"),
        (["controller.fmu_parameters.kind=0.5"], r"fmu_parameters: kind: got 0.5, expected an integer"),
    ],
)
def test_a_variable_that_does_not_fit_is_one_line(extra, message):
    ov = _overrides("fixed_gain_landing", ["controller"]) + extra
    with pytest.raises(ScenarioError) as err:
        scenario.build(scenario.load(scenario_path("fixed_gain_landing"), ov))
    assert len(str(err.value).splitlines()) == 1
    assert re.search(message, str(err.value)), str(err.value)


def test_a_file_that_is_no_fmi2_co_simulation_fmu_is_one_line(tmp_path):
    text = tmp_path / "notes.fmu"
    text.write_text("not an FMU")
    for path, message in [
        (text, r"notes.fmu: not an FMU \(not a zip archive\)"),
        (fmu_path("VerticalQuadrotor", "3"), r"FMI 3.0, expected an FMI 2.0 Co-Simulation FMU"),
        (fmu_path("VerticalQuadrotor", "2"), r"VerticalQuadrotor.fmu has no variable 'theta'"),
    ]:
        with pytest.raises(ScenarioError, match=message):
            scenario.build(scenario.load(scenario_path("fixed_gain_landing"), [f'controller.fmu="{path}"']))
    with pytest.raises(ScenarioError, match=r"\[adaptive\] fmu_parameters: needs \[adaptive\] fmu"):
        scenario.build(scenario.load(scenario_path("hover_adaptive"), ["adaptive.fmu_parameters.p=1.0"]))


def test_pyco_run_refuses_a_mistyped_variable_in_one_line_exit_2(tmp_path):
    fmu = part_fmu_path("DivergenceController")
    out = tmp_path / "run"
    proc = run_pyco(
        "run",
        "fixed_gain_landing",
        "--out",
        out,
        "--set",
        f'controller.fmu="{fmu}"',
        "--set",
        'controller.fmu_variables={thrust = "period"}',
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pyco: error: ") and "Traceback" not in proc.stderr
    assert "[controller] fmu: DivergenceController.fmu: variable 'period'" in lines[0]
    assert "is a Real parameter, expected a Real output" in lines[0]
    assert not Path(out).exists()


def test_an_fmu_that_fails_in_its_step_ends_the_run_as_error_with_its_message():
    """The controller FMU given a period of 0.07 s is stepped every 0.03 s: its glue refuses the
    step, and the run stops at the first sample with the FMU's logged reason."""
    ov = _overrides("fixed_gain_landing", ["controller"]) + ["controller.fmu_parameters.period=0.07"]
    result = scenario.run(scenario.load(scenario_path("fixed_gain_landing"), ov))
    assert result.stop_reason == "error" and result.error["time"] == 0.0
    assert result.error["component"] == "controller"
    assert "DivergenceController.fmu failed in its step at t = 0 s" in result.error["message"]
    assert "does not divide the period 0.07" in result.error["message"]


def test_a_new_instance_closes_the_previous_one_and_close_reports_its_failures(monkeypatch):
    """Each reset makes a new FMU session (its own unzipped folder) and closes the previous one;
    close() removes the folder, and a failing fmi2Terminate is reported after the rest was done."""
    import os

    from pyco.errors import SimulationError

    ov = _overrides("fixed_gain_landing", ["controller"])
    system = scenario.build(scenario.load(scenario_path("fixed_gain_landing"), ov))
    part = next(c for c in system.components if isinstance(c, FmuPart))
    part.reset()
    first = part._session.unzipped
    part.reset()
    second = part._session.unzipped
    assert first != second and not os.path.exists(first) and os.path.isdir(second)
    part.close()
    assert not os.path.exists(second)
    part.close()  # nothing open: nothing to do
    part.reset()
    third = part._session.unzipped

    def refuse():
        raise RuntimeError("terminate refused")

    monkeypatch.setattr(part._session.fmu, "terminate", refuse)
    with pytest.raises(SimulationError, match=r"controller: .*closing the FMU failed: terminate: terminate refused"):
        part.close()
    assert not os.path.exists(third)  # freed and removed all the same
