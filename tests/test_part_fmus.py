"""The discrete parts as FMUs (fmus/parts, pyco/export/parts.py, pyco/export/c/part).

- every part FMU validates with FMPy, carries Linux and Windows binaries, and its
  parameters carry the unit, bounds and meaning of their scenario key (read here from
  the schema, not from the export);
- the committed FMUs are what ``pyco build`` builds from the sources;
- the observer's noise is numpy's ``default_rng(seed).standard_normal`` bit for bit;
- one algorithm, two implementations: every shipped scenario with the ideal observer is
  run by pyco, and each of its parts gets the inputs pyco recorded at its sample instants,
  in its Python class and in its FMU: the outputs agree to 1e-12 (relative and absolute);
- the schedule of a self-timed part: it fires at offset + k period whatever communication
  step divides the period (the outputs held in between), refuses a step that does not
  divide it, and delays an input exactly by whole communication steps.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from part_driver import PartSlave

from pyco import scenario
from pyco.export.build import fmu_content
from pyco.export.inspect import validate_fmus
from pyco.export.parts import PARTS, part_content, part_fmu_path, part_for, part_values
from pyco.paths import scenario_dir, shipped_scenarios
from pyco.scenario import schema as S

IDEAL = [
    name for name in shipped_scenarios() if scenario.load(scenario_dir() / f"{name}.toml").observer.kind == "ideal"
]


def test_every_part_fmu_is_valid_and_carries_linux_and_windows_binaries():
    paths = [part_fmu_path(m) for m in PARTS]
    problems = validate_fmus(paths)
    assert all(not p for p in problems.values()), problems
    for model, path in zip(PARTS, paths, strict=True):
        names = zipfile.ZipFile(path).namelist()
        assert f"binaries/linux64/{model}.so" in names
        assert f"binaries/win64/{model}.dll" in names
        assert "sources/part_fmi2.c" in names and f"sources/{PARTS[model].source}" in names


def test_parameters_carry_the_unit_bounds_and_meaning_of_their_scenario_key():
    checked = 0
    for model in PARTS:
        md = read_model_description(str(part_fmu_path(model)))
        for v in md.modelVariables:
            m = re.search(r"\[(\w+)\] (\w+)\)$", v.description or "")
            if v.causality != "parameter" or not m or v.name.startswith("has_"):
                continue
            spec = S.TABLES[m.group(1)].specs()[m.group(2)]
            assert spec.doc in v.description
            if spec.kind == "float":
                assert (v.unit or "") == (spec.unit if spec.unit != "1" else ""), v.name
                assert float(v.min) == (spec.lo if spec.lo is not None else -S.MAX_MAGNITUDE), v.name
                assert float(v.max) == (spec.hi if spec.hi is not None else S.MAX_MAGNITUDE), v.name
            elif spec.kind == "choice":
                assert v.type == "Integer" and int(v.max) == len(spec.choices) - 1
                assert all(f"{i}: {c}" in v.description for i, c in enumerate(spec.choices))
            checked += 1
    assert checked >= 30


def test_committed_part_fmus_are_what_pyco_build_builds():
    """Sources and model description (the binaries are checked by what they compute)."""
    for model in PARTS:
        assert part_content(model) == fmu_content(part_fmu_path(model)), model


def test_observer_noise_is_numpys_default_rng():
    seed, n = 2**32 - 7, 30_000
    observer = PartSlave(
        part_fmu_path("IdealObserver"), {"period": 0.01, "noise_std": 1.0, "seed": seed, "planar": True}
    )
    tz, tx = [], []
    try:
        for _ in range(n):
            observer.step(0.01, z=2.0, vz=0.0, vx=0.0)
            a, b = observer.get(["theta_z", "theta_x"])
            tz.append(a)
            tx.append(b)
    finally:
        observer.close()
    ref = np.random.default_rng(seed).standard_normal(2 * n)  # planar: theta_z, theta_x alternate
    np.testing.assert_array_equal(tz, ref[0::2])
    np.testing.assert_array_equal(tx, ref[1::2])


def _recorded_run(scn):
    """Run a scenario as ``pyco run`` does, recording every part's (t, inputs, outputs) at
    each of its samples, as the master handed them over and the part returned them."""
    from pyco.master import Master, touchdown

    system = scenario.build(scn)
    log: dict[str, list] = {c.name: [] for c in system.components}
    for comp in system.components:

        def step(t, u, _step=comp.step, _log=log[comp.name]):
            y = _step(t, u)
            _log.append((t, list(u), list(y)))
            return y

        comp.step = step
    stops = [touchdown("plant.z")] if scn.run.stop_on_touchdown else []
    result = Master(system).run(scn.run.end_time, stops=stops)
    return system, log, result


@pytest.mark.parametrize("name", IDEAL)
def test_part_fmus_equal_the_python_parts_on_recorded_inputs(name):
    system, log, result = _recorded_run(scenario.load(scenario_dir() / f"{name}.toml"))
    assert result.stop_reason != "error"
    for comp in system.components:
        samples = log[comp.name]
        times = np.array([t for t, _, _ in samples])
        np.testing.assert_allclose(times, comp.offset + comp.period * np.arange(len(samples)), rtol=1e-12)
        fmu = PartSlave(part_fmu_path(part_for(comp).model), part_values(comp), comp.name)
        try:
            run = fmu.runner(list(comp.inputs), list(comp.outputs))
            c = [run(comp.period, u) for _, u, _ in samples]
        finally:
            fmu.close()
        py = np.array([y for _, _, y in samples])
        np.testing.assert_allclose(np.array(c), py, rtol=1e-12, atol=1e-12, err_msg=f"{name}: {comp.name}")
    assert {"observer", "controller"} <= {c.name for c in system.components}


# ------------------------------------------------------------------------ the schedule
def _controller(**extra):
    return PartSlave(part_fmu_path("DivergenceController"), {"period": 0.03, "mass": 1.0, "g": 9.81, **extra})


def _theta(t):
    return 0.1 * np.sin(7.0 * t) + 0.02 * t


@pytest.mark.parametrize("h", [0.03, 0.01, 0.005, 0.0025])
def test_part_fires_on_its_own_grid_whatever_step_divides_its_period(h):
    """After the doStep from t_n the outputs are those of the sample at the latest
    t_k = k T <= t_n, computed from the inputs set at t_k (ZOH in between)."""
    part = _controller()
    rows = []
    try:
        for n in range(int(round(1.5 / h))):
            t = n * h
            part.step(h, theta=_theta(t), theta_ref=-0.1, gain=4.0)
            rows.append((t, *part.get(["thrust", "stamp"])))
    finally:
        part.close()
    rows = np.array(rows)
    k = np.floor(rows[:, 0] / 0.03 + 1e-9)
    t_k = k * 0.03
    np.testing.assert_allclose(rows[:, 2], t_k, atol=1e-12)
    np.testing.assert_allclose(rows[:, 1], 9.81 + 4.0 * (-0.1 - _theta(t_k)), rtol=0, atol=1e-12)


def test_a_step_that_does_not_divide_the_period_is_refused():
    part = _controller()
    try:
        with pytest.raises(FMICallException):
            part.step(0.007, theta=0.0)
        assert any("does not divide the period 0.029999999999999999 s of DivergenceController" in m for m in part.log)
    finally:
        part.close()
    part = _controller()
    try:
        part.step(0.01)
        with pytest.raises(FMICallException):
            part.slave.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.02)
        assert any("the communication step changed from 0.01 s to 0.02 s" in m for m in part.log)
    finally:
        part.close()


def test_a_delayed_input_is_the_value_of_that_many_steps_earlier():
    """theta_delay = 0.15 s at h = 0.01 s: the sample at t_k reads theta set at t_k - 0.15 s
    (at the start time before that); the part's error output is theta_ref - theta."""
    h = 0.01
    part = _controller(theta_delay=0.15)
    errors = []
    try:
        for n in range(60):
            part.step(h, theta=float(n), theta_ref=0.0, gain=1.0)
            errors.append(part.get(["error"])[0])
    finally:
        part.close()
    for n, e in enumerate(errors):
        k_n = (n // 3) * 3  # the last sample instant, in steps
        assert e == -float(max(k_n - 15, 0)), n
    part = _controller(theta_delay=0.155)
    try:
        with pytest.raises(FMICallException):
            part.step(h, theta=0.0)
        assert any("does not divide the delay theta_delay" in m for m in part.log)
    finally:
        part.close()


def test_parameters_outside_their_range_are_refused_with_a_message(tmp_path):
    path = Path(part_fmu_path("CovarianceMonitor"))
    with pytest.raises(FMICallException):
        PartSlave(path, {"window": 1})
    with pytest.raises(FMICallException):
        PartSlave(part_fmu_path("AdaptiveGain"), {"gain_min": 5.0, "gain_max": 2.0, "has_gain_max": True})
