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
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from part_driver import PartSlave

from pyco import scenario
from pyco.components.envelope import Envelope
from pyco.export.build import fmu_content
from pyco.export.inspect import validate_fmus
from pyco.export.parts import ENVELOPE_CAUSES, PARTS, part_content, part_fmu_path, part_for, part_values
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
                lo = spec.lo if spec.lo is not None else -S.MAX_MAGNITUDE
                # an excluded minimum (> 0) declared as the smallest value the FMU accepts
                assert float(v.min) == (sys.float_info.min if spec.lo_open and lo == 0 else lo), v.name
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


def _envelope_rows(comp, samples):
    """What the envelope FMU must output at each sample, from the Python envelope's stop
    event (its time and cause) and its start height and limit."""
    stop = comp.events[0] if comp.events else None
    rows = []
    for t, _, _ in samples:
        if stop is not None and t >= stop[0]:
            rows.append((1.0, ENVELOPE_CAUSES[stop[2]["cause"]], stop[0], stop[2]["z_start"], stop[2]["height_limit"]))
        else:
            rows.append((0.0, 0.0, 0.0, comp._z_start, comp._limit))
    return rows


_ENVELOPE_OUT = ["runaway", "cause", "runaway_time", "z_start", "height_limit"]


def _check_parts_on_recorded_inputs(label, system, log):
    for comp in system.components:
        samples = log[comp.name]
        times = np.array([t for t, _, _ in samples])
        np.testing.assert_allclose(times, comp.offset + comp.period * np.arange(len(samples)), rtol=1e-12)
        envelope = isinstance(comp, Envelope)
        outputs = _ENVELOPE_OUT if envelope else list(comp.outputs)
        fmu = PartSlave(part_fmu_path(part_for(comp).model), part_values(comp), comp.name)
        try:
            run = fmu.runner(list(comp.inputs), outputs)
            c = [run(comp.period, u) for _, u, _ in samples]
        finally:
            fmu.close()
        py = np.array(_envelope_rows(comp, samples) if envelope else [y for _, _, y in samples])
        np.testing.assert_allclose(np.array(c), py, rtol=1e-12, atol=1e-12, err_msg=f"{label}: {comp.name}")


@pytest.mark.parametrize("name", IDEAL)
def test_part_fmus_equal_the_python_parts_on_recorded_inputs(name):
    system, log, result = _recorded_run(scenario.load(scenario_dir() / f"{name}.toml"))
    assert result.stop_reason != "error"
    _check_parts_on_recorded_inputs(name, system, log)
    assert {"observer", "controller", "envelope"} <= {c.name for c in system.components}


#: the safeguards of [adaptive] and [observer] that no shipped ideal scenario sets, each set so
#: that it acts in the run (asserted): edge_landing's hover and landing for 150 s
SAFEGUARDS = [
    "run.end_time=150",
    "adaptive.error_min=-0.001",
    "adaptive.used_gain_min=5.0",
    "observer.jump_max=0.025",
    "observer.jump_step=0.01",
]


def test_the_safeguards_equal_the_python_parts_on_recorded_inputs():
    system, log, result = _recorded_run(scenario.load(scenario_dir() / "edge_landing.toml", SAFEGUARDS))
    assert result.stop_reason != "error"
    _check_parts_on_recorded_inputs("edge_landing with the safeguards", system, log)
    adaptive = np.array([u for _, u, _ in log["adaptive"]])
    gain = np.array([y[0] for _, _, y in log["adaptive"]])
    rejected = np.array([y[1] for _, _, y in log["jump"]])
    # each option bound at some samples and not at others
    assert 0 < np.sum(adaptive[:, 1] - adaptive[:, 0] < -0.001) < len(adaptive)
    assert 0 < np.sum(gain == 5.0) < len(gain)
    assert 0 < rejected.sum() < len(rejected)


def _envelope_inputs(case, n=400, T=0.05):
    """Synthetic (t, z, vz, gain) that leave the envelope by ``case`` (None: stay inside)."""
    t = T * np.arange(n)
    z = 5.0 + 0.3 * np.sin(0.9 * t)
    vz = 0.3 * 0.9 * np.cos(0.9 * t)
    gain = 2.0 + np.cos(0.4 * t)
    if case == "height":
        z = 5.0 + 0.4 * t**1.5
    elif case == "gain_sign":
        gain = 2.0 - 0.3 * t
    elif case == "gain":  # the gain at the floor from 3 s on, the drift fast enough from 6 s on
        gain = np.where(t >= 3.0, 0.0, gain)
        vz = np.where(t >= 6.0, -0.7, 0.2)
    return t, np.column_stack([z, vz, gain])


@pytest.mark.parametrize(
    "case, watch_gain, negative_gain",
    [
        (None, True, True),
        ("height", True, True),
        ("gain_sign", True, True),
        ("gain", True, True),
        ("gain_sign", True, False),
        ("gain_sign", False, True),
    ],
)
def test_envelope_part_latches_the_runaway_of_the_python_envelope(case, watch_gain, negative_gain):
    """The FMU's runaway, cause, runaway_time, z_start and height_limit against the Python
    envelope's stop event on inputs that leave the envelope by each of its causes."""
    T = 0.05
    t, u = _envelope_inputs(case, T=T)
    env = Envelope("envelope", T, watch_gain=watch_gain, negative_gain=negative_gain)
    samples = []
    for tk, uk in zip(t, u, strict=True):
        ins = list(uk) if watch_gain else list(uk[:2])
        if env.stop_request is None:
            env.step(float(tk), ins)
        samples.append((float(tk), ins, []))
    fmu = PartSlave(part_fmu_path("Envelope"), part_values(env))
    try:
        run = fmu.runner(list(env.inputs), _ENVELOPE_OUT)
        c = np.array([run(T, ins) for _, ins, _ in samples])
    finally:
        fmu.close()
    np.testing.assert_allclose(c, np.array(_envelope_rows(env, samples)), rtol=1e-12, atol=1e-12)
    cause = env.events[0][2]["cause"] if env.events else None
    # a negative gain that is not a stop by itself (negative_gain off, or the gain not watched)
    # leaves the envelope only by the drift, and the drift of these inputs is |v_z| <= 0.27 m/s
    # below the drift_speed 0.5 m/s: those runs stay inside
    assert cause == (case if watch_gain and negative_gain else None)
    assert c[-1, 0] == (0.0 if cause is None else 1.0)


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
        hint = "does not divide the period 0.03 s of DivergenceController (within 1e-09 s per step): use a step"
        assert any(hint in m for m in part.log)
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
    part = _controller(offset=0.015)  # 0.01 divides the period 0.03, not the offset
    try:
        with pytest.raises(FMICallException):
            part.step(0.01, theta=0.0)
        hint = "does not divide the offset 0.015 s of DivergenceController (within 1e-09 s per step): use a step"
        assert any(hint in m for m in part.log)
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
        hint = "does not divide the delay theta_delay = 0.155 s of DivergenceController (within 1e-09 s per step)"
        assert any(hint in m for m in part.log)
    finally:
        part.close()


def test_parameters_outside_their_range_are_refused_with_a_message(tmp_path):
    path = Path(part_fmu_path("CovarianceMonitor"))
    with pytest.raises(FMICallException):
        PartSlave(path, {"window": 1})
    with pytest.raises(FMICallException):
        PartSlave(part_fmu_path("AdaptiveGain"), {"gain_min": 5.0, "gain_max": 2.0, "has_gain_max": True})
