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
  that is no FMI 2 Co-Simulation FMU: one line naming the file, key and variable, exit 2;
- every other part a scenario can take from an FMU (the detector, the supervisor, the envelope,
  the estimators, the horizontal loop, the ideal observer, the jump rejection and the low-pass
  filter): the run equals the Python part's, its summary.json (events, stop reason, detection,
  phases, convergence, runaway message) too -- the events and stops of the detector, supervisor
  and envelope come from their FMUs' outputs through the part's adapter;
- ``pyco export`` embeds a user's self-timed FMU (a pyco part FMU, its outputs renamed and
  mapped), and libcosim runs the archive as the export without ``fmu =``; an FMU that an SSP
  importer would not step as pyco does is refused in one line.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pyco import scenario
from pyco.components.fmu_part import FmuPart
from pyco.errors import ScenarioError
from pyco.export.parts import part_fmu_path, part_for, part_values
from pyco.paths import fmu_path, scenario_path

#: the tables (or ``table.prefix`` of a table of several parts) under test, and the part they replace
PART_OF = {
    "controller": "controller",
    "covariance": "cov",
    "adaptive": "adaptive",
    "detector": "detector",
    "supervisor": "supervisor",
    "envelope": "envelope",
    "horizontal": "horizontal",
    "observer": "observer",
    "observer.filter_": "filter",
    "observer.jump_": "jump",
    "estimators.thrust_": "thrust_estimator",
    "estimators.gain_": "gain_estimator",
}


def _overrides(name, tables, *extra, fmus=None):
    """``--set`` overrides that take each table's part from its part FMU (the shipped one of the
    Python part's class), with the values the Python part of the scenario runs with."""
    scn = scenario.load(scenario_path(name), list(extra))
    parts = {c.name: c for c in scenario.build(scn).components}
    out = list(extra)
    for table in tables:
        comp = parts[PART_OF[table]]
        fmu = (fmus or {}).get(table) or part_fmu_path(part_for(comp).model)
        key = table if "." in table else f"{table}."
        out.append(f'{key}fmu="{fmu}"')
        for param, value in part_values(comp).items():
            if not param.endswith("_delay") and param not in comp.inputs:
                out.append(f"{key}fmu_parameters.{param}={float(value)!r}")
    return out


def _assert_same_run(a, b, tol=1e-12):
    assert a.stop_reason == b.stop_reason
    np.testing.assert_array_equal(a.time, b.time)
    assert set(a.signals) == set(b.signals)
    for name in a.signals:
        np.testing.assert_allclose(b.signals[name], a.signals[name], rtol=tol, atol=tol, err_msg=name)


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
    assert replaced == {PART_OF[t] for t in tables}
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


def test_pyco_run_refuses_a_mistyped_variable_in_one_line_exit_2(tmp_path, pyco_here):
    fmu = part_fmu_path("DivergenceController")
    out = tmp_path / "run"
    proc = pyco_here(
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


def test_the_master_closes_the_part_fmu_after_the_run_and_reports_a_failing_close(monkeypatch):
    """After a run (finished or failed) no FMU instance of a part stays open: its unzipped folder
    is gone when Master.run returns; a close that fails is the run's error, in one message."""
    import os

    from pyco.master import Master

    ov = _overrides("fixed_gain_landing", ["controller"], "run.end_time=0.5")
    system = scenario.build(scenario.load(scenario_path("fixed_gain_landing"), ov))
    part = next(c for c in system.components if isinstance(c, FmuPart))
    folders = []
    reset = part.reset

    def reset_and_note():
        reset()
        folders.append(part._session.unzipped)

    monkeypatch.setattr(part, "reset", reset_and_note)
    result = Master(system).run(0.5)
    assert result.stop_reason == "end_time" and len(folders) == 1
    assert part._session is None and not os.path.exists(folders[0])

    def refuse():
        raise RuntimeError("terminate refused")

    real_close = part.close

    def close_after_refusal():
        if part._session is not None:
            monkeypatch.setattr(part._session.fmu, "terminate", refuse)
        real_close()

    monkeypatch.setattr(part, "close", close_after_refusal)
    failed = Master(system).run(0.5)
    assert failed.stop_reason == "error"
    assert "terminate refused" in failed.error["message"] and "\n" not in failed.error["message"]
    assert not os.path.exists(folders[1])


# ------------------------------------------------------------- every part a user's FMU can replace
def _assert_close(a, b, where="summary", tol=1e-12):
    """Two JSON-like values equal, their floats to ``tol`` (relative beyond 1)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (where, set(a) ^ set(b))
        for k in a:
            _assert_close(a[k], b[k], f"{where}.{k}", tol)
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_close(x, y, f"{where}[{k}]", tol)
    elif isinstance(a, float) and isinstance(b, float):
        assert abs(a - b) <= tol * max(1.0, abs(a)) or (np.isnan(a) and np.isnan(b)), (where, a, b)
    else:
        assert a == b, (where, a, b)


def _summary(result):
    s = result.summary()
    s.pop("metadata")  # the overrides that name the FMUs
    s["settings"].pop("fmus", None)  # the FMUs the run's parts come from (tests/test_fmu_record.py)
    return s


#: the landing's ramp of theta_ref reads the sample time, which the FMU computes as offset + k period
#: and the master as ticks / N: theta_ref differs by a few 1e-17 1/s during the ramp, which the loop
#: carries to the order of 1e-12 by the final landing; without the ramp the runs are identical
RAMP = 1e-11


@pytest.mark.parametrize(
    "name, tables, extra, stop, kinds, tol",
    [
        ("fixed_gain_landing", ["detector"], [], "detector", ["detection"], 1e-12),
        (
            "edge_landing",
            ["supervisor"],
            ["run.end_time=140", "supervisor.ramp_time=0"],
            "final_landing",
            ["phase", "phase"],
            0.0,
        ),
        ("edge_landing", ["supervisor"], ["run.end_time=140"], "final_landing", ["phase", "phase"], RAMP),
        ("hover_adaptive", ["supervisor", "estimators.gain_"], [], "converged", ["converged"], 1e-12),
        ("fixed_gain_landing", ["estimators.thrust_"], ["estimators.thrust=true"], "detector", ["detection"], 1e-12),
        # the paper's hover from 45 m: the adaptive gain turns negative (cause gain_sign)
        (
            "paper/variants/hover_adaptive_hold",
            ["envelope"],
            ["plant.parameters.z0=45.0", "plant.parameters.wind_mean=0.0"],
            "runaway",
            ["runaway"],
            1e-12,
        ),
        # a gain floor above the gain: cause gain after gain_time (the first low sample: 0 s)
        (
            "hover_adaptive",
            ["envelope"],
            ["envelope.gain_floor=1000", "envelope.gain_time=0.5", "envelope.drift_speed=0.0"],
            "runaway",
            ["runaway"],
            1e-12,
        ),
        # a climb from the start height with no margin: cause height
        (
            "fixed_gain_landing",
            ["envelope"],
            ["envelope.height_factor=1.0", "envelope.height_margin=0.0", "plant.parameters.vz0=2.0"],
            "runaway",
            ["runaway"],
            1e-12,
        ),
        ("hover_adaptive", ["observer"], ["run.end_time=30"], "end_time", [], 1e-12),  # the seeded noise
        ("paper/horizontal_hover", ["horizontal"], ["run.end_time=30"], "converged", ["converged"], 1e-12),
        (
            "fixed_gain_landing",
            ["observer.jump_", "observer.filter_"],
            ["observer.filter_tau=0.05", "observer.jump_max=0.5", "observer.noise_std=0.05"],
            "detector",
            ["detection"],
            1e-12,
        ),
    ],
)
def test_every_part_from_its_fmu_gives_the_python_parts_run_and_summary(name, tables, extra, stop, kinds, tol):
    python = scenario.run(scenario.load(scenario_path(name), extra))
    assert python.stop_reason == stop and [e[2] for e in python.events] == kinds  # the case is what it says
    ov = _overrides(name, tables, *extra)
    system = scenario.build(scenario.load(scenario_path(name), ov))
    assert {c.name for c in system.components if isinstance(c, FmuPart)} == {PART_OF[t] for t in tables}
    fmu = scenario.run(scenario.load(scenario_path(name), ov))
    _assert_same_run(python, fmu, tol)
    _assert_close(python.events, fmu.events, "events", tol)
    _assert_close(_summary(python), _summary(fmu), tol=tol)


def test_the_envelope_fmu_without_its_cause_outputs_is_still_a_runaway_pyco_describes():
    """``cause``, ``z_start``, ``height_limit`` mapped to "": the stop at the same sample, the start
    height and limit as pyco computes them (the Python envelope's), the cause ``unknown``."""
    extra = ["envelope.height_factor=1.0", "envelope.height_margin=0.0", "plant.parameters.vz0=2.0"]
    python = scenario.run(scenario.load(scenario_path("fixed_gain_landing"), extra)).summary()["runaway"]
    ov = _overrides("fixed_gain_landing", ["envelope"], *extra)
    ov.append('envelope.fmu_variables={cause = "", z_start = "", height_limit = ""}')
    run = scenario.run(scenario.load(scenario_path("fixed_gain_landing"), ov))
    got = run.summary()["runaway"]
    assert run.stop_reason == "runaway" and got["time"] == python["time"]
    assert got["cause"] == "unknown" and python["cause"] == "height"
    assert (got["z_start"], got["height_limit"]) == (python["z_start"], python["height_limit"])
    assert got["message"].startswith("the run left its envelope (cause unknown; z = ")


@pytest.mark.parametrize(
    "name, extra, message",
    [
        (
            "hover_adaptive",
            ['supervisor.fmu_variables={converged = ""}'],
            r'\[supervisor\] fmu_variables: converged = "": the supervisor\'s output converged gives the '
            r"supervisor's events and stop to pyco's run",
        ),
        (
            "fixed_gain_landing",
            ['envelope.fmu_variables={runaway = ""}'],
            r'\[envelope\] fmu_variables: runaway = "": the envelope\'s output runaway gives the envelope\'s',
        ),
        (
            "fixed_gain_landing",
            ['detector.fmu_variables={detected = "detection_gain", detection_gain = ""}'],
            r"\[detector\] fmu_variables: 'detection_gain' is not an input or output of the detector",
        ),
        (
            "hover_adaptive",
            ["estimators.gain_fmu_parameters.K=1.0"],
            r"\[estimators\] gain_fmu_parameters: K: the FMU has no variable",
        ),
    ],
)
def test_the_new_parts_refuse_a_variable_that_does_not_fit_in_one_line(name, extra, message):
    table = extra[0].split(".")[0]
    tables = ["estimators.gain_"] if table == "estimators" else [table]
    with pytest.raises(ScenarioError) as err:
        scenario.build(scenario.load(scenario_path(name), _overrides(name, tables) + extra))
    assert len(str(err.value).splitlines()) == 1
    assert re.search(message, str(err.value)), str(err.value)


def test_a_supervisor_fmu_without_converged_is_fine_for_a_landing():
    """``converged`` is needed only to stop a hover without landing: edge_landing runs without it
    (without the ramp, whose sample time differs by rounding: see RAMP)."""
    extra = ["run.end_time=30", "supervisor.ramp_time=0"]
    ov = _overrides("edge_landing", ["supervisor"], *extra) + ['supervisor.fmu_variables={converged = ""}']
    python = scenario.run(scenario.load(scenario_path("edge_landing"), extra))
    _assert_same_run(python, scenario.run(scenario.load(scenario_path("edge_landing"), ov)))


def test_a_part_the_scenario_does_not_wire_or_cannot_replace_is_one_line(tmp_path, pyco_here):
    fmu = part_fmu_path("ThrustHeightEstimator")
    cases = [
        (
            "hover_adaptive",
            [f'estimators.thrust_fmu="{fmu}"'],
            r"\[estimators\] thrust_fmu: replaces the thrust_estimator, which this scenario does not wire",
        ),
        (
            "camera_fixed_gain_landing",
            [f'observer.fmu="{part_fmu_path("IdealObserver")}"'],
            r'\[observer\] fmu: replaces the ideal observer, expected kind = "ideal" \(got "camera"',
        ),
        (
            "fixed_gain_landing",
            ['observer.filter_fmu_variables={x = "u"}'],
            r"\[observer\] filter_fmu_variables: needs \[observer\] filter_fmu",
        ),
    ]
    for name, ov, message in cases:
        with pytest.raises(ScenarioError, match=message) as err:
            scenario.build(scenario.load(scenario_path(name), ov))
        assert len(str(err.value).splitlines()) == 1
    out = tmp_path / "run"
    proc = pyco_here("run", "hover_adaptive", "--out", out, "--set", cases[0][1][0])
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert re.fullmatch(r"pyco: error: .*" + cases[0][2], proc.stderr.strip()), proc.stderr
    assert not Path(out).exists()


# ------------------------------------------------------------------- pyco export of such a scenario
def _edited(tmp_path, model, subs, name):
    """A copy of a part FMU whose modelDescription.xml has each ``old`` replaced by ``new`` once."""
    dst = tmp_path / name
    with zipfile.ZipFile(part_fmu_path(model)) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                for old, new in subs.items():
                    assert text.count(old) == 1, old
                    text = text.replace(old, new)
                data = text.encode()
            zout.writestr(item, data)
    return dst


def _export_lib(out, name, overrides):
    """The export at the scenario's tick as its base step (the steps counted below are ticks)."""
    from pyco.export.ssp import export_ssp

    out.mkdir(parents=True, exist_ok=True)
    scn = scenario.load(scenario_path(name), overrides)
    return export_ssp(scn, out, base_step=1.0 / scenario.build(scn).ticks_per_second).path


def test_pyco_export_embeds_a_self_timed_user_fmu_and_libcosim_runs_it_as_the_export_without(tmp_path):
    """The controller from a copy of its part FMU whose outputs are renamed (thrust -> F, stamp ->
    t_cmd, mapped by fmu_variables) and the detector from the shipped FMU: the SSD takes them from
    the user's files, connects the mapped connectors and sets the part's period, offset, input
    delays and fmu_parameters; libcosim's run equals the run of the export without fmu=."""
    from test_ssp_export import _bindings, _components, _libcosim, _ssd

    fmu = _edited(
        tmp_path, "DivergenceController", {'name="thrust"': 'name="F"', 'name="stamp"': 'name="t_cmd"'}, "my.fmu"
    )
    ov = _overrides("fixed_gain_landing", ["controller", "detector"], fmus={"controller": fmu})
    ov.append('controller.fmu_variables={thrust = "F", stamp = "t_cmd"}')
    user = _export_lib(tmp_path / "user", "fixed_gain_landing", ov)
    plain = _export_lib(tmp_path / "plain", "fixed_gain_landing", [])
    comps = _components(_ssd(user))
    assert (
        comps["controller"].get("source") == "resources/my.fmu"
        and "resources/my.fmu" in zipfile.ZipFile(user).namelist()
    )
    connectors = {
        c.get("name")
        for c in comps["controller"].iter("{http://ssp-standard.org/SSP1/SystemStructureDescription}Connector")
    }
    assert {"F", "t_cmd", "theta"} <= connectors and "thrust" not in connectors
    assert _bindings(comps["controller"]) == _bindings(_components(_ssd(plain))["controller"])
    signals = ["plant.z", "detector.detected", "cov.cov"]
    a, b = _libcosim(plain, 1800, signals), _libcosim(user, 1800, signals)
    assert a[:, 1].max() == 1.0  # the detection happens within the steps compared
    np.testing.assert_array_equal(a, b)


def test_pyco_export_embeds_an_fmu_stepped_at_its_period_when_the_period_is_the_base_step(tmp_path):
    """An FMU that is not a pyco part FMU (its generationTool another tool's) is stepped by an SSP
    importer at every base step: exported when the part's period is the base step (the gain-based
    estimator of a 50 Hz loop at 50 ticks per second), and libcosim's run equals the export without."""
    from test_ssp_export import _libcosim

    fmu = _edited(tmp_path, "GainHeightEstimator", {'generationTool="pyco ': 'generationTool="Simulink '}, "est.fmu")
    extra = ["observer.period=0.02", "observer.delay=0.16", "run.ticks_per_second=50"]
    ov = _overrides("hover_adaptive", ["estimators.gain_"], *extra, fmus={"estimators.gain_": fmu})
    user = _export_lib(tmp_path / "user", "hover_adaptive", ov)
    plain = _export_lib(tmp_path / "plain", "hover_adaptive", extra)
    signals = ["plant.z", "gain_estimator.z_hat"]
    a, b = _libcosim(plain, 500, signals), _libcosim(user, 500, signals)
    assert np.ptp(a[:, 1]) > 0
    np.testing.assert_array_equal(a, b)


def test_pyco_export_refuses_a_user_fmu_an_ssp_importer_would_step_otherwise_in_one_line(tmp_path, pyco_here):
    from pyco.export.ssp import ExportError

    renamed = _edited(tmp_path, "DivergenceController", {'name="theta"': 'name="divergence"'}, "renamed.fmu")
    other = _edited(
        tmp_path, "DivergenceController", {'generationTool="pyco ': 'generationTool="Simulink '}, "other.fmu"
    )
    base = _overrides("fixed_gain_landing", ["controller"])
    cases = [
        (
            _overrides("fixed_gain_landing", ["controller"], fmus={"controller": renamed})
            + ['controller.fmu_variables={theta = "divergence"}'],
            r"controller: the FMU renamed.fmu cannot take the 0.15 s delay of its input theta: an SSP connection "
            r"has no delay, .* this FMU has no parameter divergence_delay",
        ),
        (
            _overrides("fixed_gain_landing", ["controller"], fmus={"controller": other}),
            r"controller: the FMU other.fmu is not self-timed \(not a pyco part FMU\): an SSP importer would "
            r"step it at every base step of 0.01 s, pyco steps it every 0.03 s from 0 s",
        ),
        (
            base + ['controller.fmu_variables={stamp = ""}'],
            r'controller: the FMU DivergenceController.fmu has no stamp \(fmu_variables stamp = ""\), which '
            r"cov.thrust_stamp reads",
        ),
        (
            [o for o in base if ".period=" not in o] + ["controller.fmu_parameters.period=0.06"],
            r"controller: the FMU DivergenceController.fmu: fmu_parameters period = 0.06, but pyco steps the "
            r"part at its period 0.03 s",
        ),
    ]
    for ov, message in cases:
        with pytest.raises(ExportError) as err:
            _export_lib(tmp_path / "out", "fixed_gain_landing", ov)
        assert len(str(err.value).splitlines()) == 1 and re.search(message, str(err.value)), str(err.value)
    out = tmp_path / "cli"
    out.mkdir()
    args = ["export", "fixed_gain_landing", "--out", out, "--base-step", "0.01"]  # the base step of _export_lib
    for o in cases[1][0]:
        args += ["--set", o]
    proc = pyco_here(*args)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert re.fullmatch(r"pyco: error: .*" + cases[1][1] + r".*", proc.stderr.strip()), proc.stderr
    assert list(out.iterdir()) == []


def test_a_scenario_file_names_the_part_fmu_relative_to_itself(tmp_path):
    """``[detector] fmu = "parts/detector.fmu"`` in a scenario file of its own: the FMU is found
    beside the file, and the run stops at the detection as the Python detector's does."""
    import shutil

    (tmp_path / "parts").mkdir()
    shutil.copy(part_fmu_path("OscillationDetector"), tmp_path / "parts" / "detector.fmu")
    text = scenario_path("fixed_gain_landing").read_text()
    text = text.replace("[detector]\n", '[detector]\nfmu = "parts/detector.fmu"\nfmu_parameters = { period = 0.03 }\n')
    (tmp_path / "mine.toml").write_text(text)
    python = scenario.run(scenario.load(scenario_path("fixed_gain_landing")))
    run = scenario.run(scenario.load(tmp_path / "mine.toml"))
    assert run.stop_reason == "detector" and run.summary()["detection_height"] == python.summary()["detection_height"]
