"""The committed FMUs (fmus/) against independent integrations of the paper's equations.

The references are written here from the paper (sections "Dealing with wind",
"Wind Gusts and Actuator Efficiency" and the appendix), integrated with
scipy's DOP853 at tight tolerances — never values taken from the FMUs' code.
"""

from __future__ import annotations

import shutil
import subprocess
import time
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from pyco.export import EXPORTED_MODELS, default_fmu_path

# the thrust-driven models; the velocity-commanded VelocityQuadrotor has its own
# reference in tests/test_velocity_plant.py
MODELS = [m for m in EXPORTED_MODELS if m != "VelocityQuadrotor"]
STOP = 20.0
DT = 0.01

# non-zero wind, gust and efficiency losses (vertical and horizontal)
PARAMS = dict(
    m=1.2,
    g=9.81,
    rho=1.204,
    C_D=0.25,
    A=0.25,
    wind_mean=0.6,
    gust_amplitude=1.5,
    gust_frequency=1.3,
    efficiency_slope=0.1,
    efficiency_offset=0.2,
    z0=10.0,
    vz0=0.5,
)
PARAMS_X = dict(x0=-1.0, vx0=0.3, wind_x_mean=-1.0, gust_x_amplitude=0.8, gust_x_frequency=0.7)
# piecewise-constant thrust: (start time, thrust, thrust_x)
SCHEDULE = [(0.0, 11.0, 0.5), (5.0, 12.6, -0.4), (12.0, 11.6, 0.0)]


def params_for(model):
    return dict(PARAMS, **(PARAMS_X if model == "PlanarQuadrotor" else {}))


def paper_rhs(t, s, thrust, thrust_x, p, planar):
    """m dvz/dt = thrust_eff + f_D - m g; m dvx/dt = thrust_x + f_Dx (paper + appendix)."""
    vz = s[1]
    wind = p["wind_mean"] + p["gust_amplitude"] * np.sin(p["gust_frequency"] * t)
    v_air = wind - vz
    f_d = 0.5 * p["rho"] * p["C_D"] * p["A"] * v_air * abs(v_air)
    thrust_eff = max(thrust - p["efficiency_slope"] * v_air * thrust - p["efficiency_offset"] * v_air, 0.0)
    out = [vz, (thrust_eff + f_d - p["m"] * p["g"]) / p["m"]]
    if planar:
        vx = s[3]
        wind_x = p["wind_x_mean"] + p["gust_x_amplitude"] * np.sin(p["gust_x_frequency"] * t)
        v_air_x = wind_x - vx
        f_dx = 0.5 * p["rho"] * p["C_D"] * p["A"] * v_air_x * abs(v_air_x)
        out += [vx, (thrust_x + f_dx) / p["m"]]
    return out


def reference(model, t_out, params=None, schedule=SCHEDULE):
    """States at ``t_out`` by DOP853 (rtol = atol = 1e-12), restarted at each thrust switch."""
    p = params or params_for(model)
    planar = model == "PlanarQuadrotor"
    s = [p["z0"], p["vz0"]] + ([p["x0"], p["vx0"]] if planar else [])
    edges = [seg[0] for seg in schedule] + [t_out[-1]]
    chunks = []
    for k, (t0, thrust, thrust_x) in enumerate(schedule):
        t1 = edges[k + 1]
        last = k == len(schedule) - 1
        sel = t_out[(t_out >= t0) & ((t_out <= t1) if last else (t_out < t1))]
        sol = solve_ivp(
            paper_rhs,
            (t0, t1),
            s,
            args=(thrust, thrust_x, p, planar),
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
            t_eval=sel,
            dense_output=True,
        )
        chunks.append(sol.y)
        s = sol.sol(t1)
    return np.concatenate(chunks, axis=1)


def input_signal(model, schedule=SCHEDULE, stop=STOP):
    names = ["thrust"] + (["thrust_x"] if model == "PlanarQuadrotor" else [])
    rows = []
    for k, (t0, thrust, thrust_x) in enumerate(schedule):
        t1 = schedule[k + 1][0] if k + 1 < len(schedule) else stop
        values = (thrust, thrust_x)[: len(names)]
        rows += [(t0, *values), (t1, *values)]
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])


def fmu(model, version):
    path = default_fmu_path(model, version)
    assert path.is_file(), f"{path} missing: run pyco build"
    return str(path)


def simulate(model, version, kind, **kw):
    outputs = ["z", "vz", "az", "v_air", "thrust_effective"]
    if model == "PlanarQuadrotor":
        outputs += ["x", "vx"]
    return fmpy.simulate_fmu(
        fmu(model, version),
        fmi_type=kind,
        stop_time=STOP,
        output_interval=DT,
        start_values=params_for(model),
        input=input_signal(model),
        output=outputs,
        **kw,
    )


_cache = {}


def cached(model, version, kind):
    key = (model, version, kind)
    if key not in _cache:
        _cache[key] = simulate(model, version, kind)
    return _cache[key]


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("version", [2, 3])
def test_validates_with_zero_problems(model, version):
    assert validate_fmu(fmu(model, version)) == []


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_trajectory_matches_independent_integration(model, version, kind):
    res = cached(model, version, kind)
    t = res["time"]
    # ME results carry extra rows at the input events; compare on the output grid
    grid = np.round(np.arange(0.0, STOP + DT / 2, DT), 10)
    ref = reference(model, grid)
    z = np.interp(grid, t, res["z"])
    assert np.max(np.abs(z - ref[0])) < 1e-6
    assert np.max(np.abs(np.interp(grid, t, res["vz"]) - ref[1])) < 1e-6
    if model == "PlanarQuadrotor":
        assert np.max(np.abs(np.interp(grid, t, res["x"]) - ref[2])) < 1e-6
        assert np.max(np.abs(np.interp(grid, t, res["vx"]) - ref[3])) < 1e-6


@pytest.mark.parametrize("model", MODELS)
def test_outputs_follow_the_paper_equations(model):
    """az, v_air and thrust_effective at the output points, from z, vz and the thrust."""
    res = cached(model, 2, "CoSimulation")
    p = params_for(model)
    t, vz = res["time"], res["vz"]
    thrust = np.select([t < 5, t < 12], [11.0, 12.6], 11.6)
    wind = p["wind_mean"] + p["gust_amplitude"] * np.sin(p["gust_frequency"] * t)
    v_air = wind - vz
    eff = np.maximum(thrust - p["efficiency_slope"] * v_air * thrust - p["efficiency_offset"] * v_air, 0)
    f_d = 0.5 * p["rho"] * p["C_D"] * p["A"] * v_air * np.abs(v_air)
    ok = ~np.isin(np.round(t, 10), [5.0, 12.0])  # at a switch FMPy records before the new input
    np.testing.assert_allclose(res["v_air"][ok], v_air[ok], atol=1e-12)
    np.testing.assert_allclose(res["thrust_effective"][ok], eff[ok], atol=1e-9)
    np.testing.assert_allclose(res["az"][ok], (eff + f_d - p["m"] * p["g"])[ok] / p["m"], atol=1e-9)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_fmi2_and_fmi3_agree(model, kind):
    a, b = cached(model, 2, kind), cached(model, 3, kind)
    assert len(a) == len(b)
    for name in a.dtype.names:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-9, err_msg=name)


def _slave(version, model="VerticalQuadrotor", log=None):
    path = fmu(model, version)
    md = read_model_description(path)
    unzipdir = fmpy.extract(path)
    cls = fmpy.fmi2.FMU2Slave if version == 2 else fmpy.fmi3.FMU3Slave
    s = cls(
        guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plant"
    )
    kwargs = {"callbacks": None} if version == 2 else {}
    if log is not None:
        if version == 2:
            from fmpy import calloc, free
            from fmpy.fmi2 import (
                fmi2CallbackAllocateMemoryTYPE,
                fmi2CallbackFreeMemoryTYPE,
                fmi2CallbackFunctions,
                fmi2CallbackLoggerTYPE,
            )

            def logger(env, name, status, category, message):
                log.append(message.decode())

            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(logger)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            s._pyco_cb = cb  # keep alive
            kwargs = {"callbacks": cb}
        else:
            from fmpy.fmi3 import fmi3LogMessageCallback

            def logger(env, status, category, message):
                log.append(message.decode())

            s._pyco_cb = fmi3LogMessageCallback(logger)
            kwargs = {"logMessage": s._pyco_cb}
    s.instantiate(**kwargs)
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    return s, vrs, unzipdir


def _setup(s, version, vrs, params, t0=0.0):
    if version == 2:
        s.setupExperiment(startTime=t0)
        s.setReal([vrs[k] for k in params], list(params.values()))
        s.enterInitializationMode()
    else:
        s.setFloat64([vrs[k] for k in params], list(params.values()))
        s.enterInitializationMode(startTime=t0)
    s.exitInitializationMode()


@pytest.mark.parametrize("version", [2, 3])
def test_zero_order_hold_is_exact_in_vacuum(version):
    """rho = 0, no losses: z+ = z + T vz + T^2/2 a, vz+ = vz + T a with a = u/m - g."""
    s, vrs, unzipdir = _slave(version)
    params = dict(
        m=0.8, g=9.81, rho=0.0, efficiency_slope=0.0, efficiency_offset=0.0, gust_amplitude=0.0, z0=10.0, vz0=-0.3
    )
    _setup(s, version, vrs, params)
    get = s.getReal if version == 2 else s.getFloat64
    set_ = s.setReal if version == 2 else s.setFloat64
    T, n = 0.03, 400
    z, vz = params["z0"], params["vz0"]
    worst = 0.0
    for k in range(n):
        u = params["m"] * params["g"] + 2.0 * np.sin(0.7 * k) + (1.5 if k % 7 == 0 else 0.0)
        set_([vrs["thrust"]], [u])
        if version == 2:
            s.doStep(currentCommunicationPoint=k * T, communicationStepSize=T)
        else:
            s.doStep(currentCommunicationPoint=k * T, communicationStepSize=T)
        a = u / params["m"] - params["g"]
        z, vz = z + T * vz + T * T / 2 * a, vz + T * a
        fz, fvz = get([vrs["z"], vrs["vz"]])
        worst = max(worst, abs(fz - z), abs(fvz - vz))
    s.terminate()
    s.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)
    assert worst < 1e-9


@pytest.mark.parametrize("version", [2, 3])
def test_variable_step_sizes_land_on_the_communication_points(version):
    """Irregular steps give the same states as the reference at the same instants."""
    s, vrs, unzipdir = _slave(version, "PlanarQuadrotor")
    p = params_for("PlanarQuadrotor")
    _setup(s, version, vrs, p)
    get = s.getReal if version == 2 else s.getFloat64
    set_ = s.setReal if version == 2 else s.setFloat64
    set_([vrs["thrust"], vrs["thrust_x"]], [11.0, 0.5])
    steps = np.array([0.001, 0.03, 0.25, 0.0005, 0.7, 0.013, 1.0, 0.3])
    times = np.concatenate([[0.0], np.cumsum(steps)])
    for t0, h in zip(times[:-1], steps, strict=True):
        s.doStep(currentCommunicationPoint=t0, communicationStepSize=h)
    values = get([vrs["z"], vrs["vz"], vrs["x"], vrs["vx"]])
    s.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)
    ref = reference("PlanarQuadrotor", np.array([0.0, times[-1]]), schedule=[(0.0, 11.0, 0.5)])
    np.testing.assert_allclose(values, ref[:, -1], atol=1e-9)


@pytest.mark.parametrize("version", [2, 3])
def test_call_sequence_is_enforced_and_logged(version):
    log = []
    s, vrs, unzipdir = _slave(version, log=log)
    with pytest.raises(FMICallException, match="DoStep failed with status 3"):
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
    assert any("DoStep must not be called in state Instantiated" in m for m in log), log
    _setup(s, version, vrs, {"m": 1.0})
    set_ = s.setReal if version == 2 else s.setFloat64
    with pytest.raises(FMICallException, match="Set(Real|Float64) failed with status 3"):
        set_([vrs["m"]], [2.0])  # a fixed parameter after initialization
    assert any("parameter m (fixed)" in m for m in log), log
    with pytest.raises(FMICallException, match="Set(Real|Float64) failed with status 3"):
        set_([vrs["z"]], [3.0])  # an output
    assert any("not settable" in m for m in log), log
    with pytest.raises(FMICallException, match="DoStep failed with status 3"):
        s.doStep(currentCommunicationPoint=1.0, communicationStepSize=0.1)  # wrong time
    assert any("differs from the time of the FMU" in m for m in log), log
    s.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)


@pytest.mark.parametrize("version", [2, 3])
def test_wrong_instantiation_token_is_rejected(version):
    path = fmu("VerticalQuadrotor", version)
    md = read_model_description(path)
    unzipdir = fmpy.extract(path)
    cls = fmpy.fmi2.FMU2Slave if version == 2 else fmpy.fmi3.FMU3Slave
    s = cls(
        guid="{00000000-0000-0000-0000-000000000000}",
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="plant",
    )
    with pytest.raises(Exception, match="(?i)instantiat"):
        s.instantiate()
    shutil.rmtree(unzipdir, ignore_errors=True)


@pytest.mark.parametrize("version", [2, 3])
def test_directional_derivatives_match_the_analytic_jacobian(version):
    """d der(vz)/d vz = (b u + c - rho C_D A |v_air|)/m and d der(vz)/d thrust = (1 - b v_air)/m."""
    path = fmu("VerticalQuadrotor", version)
    md = read_model_description(path)
    unzipdir = fmpy.extract(path)
    cls = fmpy.fmi2.FMU2Model if version == 2 else fmpy.fmi3.FMU3Model
    m = cls(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    m.instantiate()
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    p = dict(PARAMS)
    _setup(m, version, vrs, p, t0=0.4)
    u = 11.0
    (m.setReal if version == 2 else m.setFloat64)([vrs["thrust"]], [u])
    if version == 2:
        m.enterContinuousTimeMode()
    else:
        m.enterContinuousTimeMode()
    vz = p["vz0"]
    v_air = p["wind_mean"] + p["gust_amplitude"] * np.sin(p["gust_frequency"] * 0.4) - vz
    k = p["rho"] * p["C_D"] * p["A"]
    expected_vz = (p["efficiency_slope"] * u + p["efficiency_offset"] - k * abs(v_air)) / p["m"]
    expected_u = (1 - p["efficiency_slope"] * v_air) / p["m"]
    dd = m.getDirectionalDerivative
    got_vz = dd([vrs["der(vz)"]], [vrs["vz"]], [1.0])[0]
    got_u = dd([vrs["der(vz)"]], [vrs["thrust"]], [1.0])[0]
    got_z = dd([vrs["der(z)"], vrs["az"]], [vrs["vz"]], [1.0])
    m.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)
    assert got_vz == pytest.approx(expected_vz, abs=1e-12)
    assert got_u == pytest.approx(expected_u, abs=1e-12)
    assert list(got_z) == pytest.approx([1.0, expected_vz], abs=1e-12)


def test_fmu_state_rollback_reproduces_the_step():
    s, vrs, unzipdir = _slave(2)
    _setup(s, 2, vrs, PARAMS)
    s.setReal([vrs["thrust"]], [11.0])
    s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.5)
    state = s.getFMUstate()
    s.doStep(currentCommunicationPoint=0.5, communicationStepSize=0.5)
    first = s.getReal([vrs["z"], vrs["vz"]])
    s.setFMUstate(state)
    s.doStep(currentCommunicationPoint=0.5, communicationStepSize=0.5)
    assert s.getReal([vrs["z"], vrs["vz"]]) == first
    s.freeFMUstate(state)
    s.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)


def test_libcosim_runs_the_fmi2_cs_fmu_with_the_same_trajectory():
    """libcosim (Open Simulation Platform) as a second, independent master."""
    libcosimpy = pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    del libcosimpy
    log_output_level(CosimLogLevel.ERROR)
    model = "VerticalQuadrotor"
    step_ns = 10_000_000  # libcosim counts time in nanoseconds
    execution = CosimExecution.from_step_size(step_size=step_ns)
    slave = CosimLocalSlave(fmu_path=fmu(model, 2), instance_name="plant")
    index = execution.add_local_slave(slave)
    vrs = {
        v.name.decode() if isinstance(v.name, bytes) else v.name: v.reference for v in execution.slave_variables(index)
    }
    for name, value in PARAMS.items():
        execution.real_initial_value(index, vrs[name], value)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    override = CosimManipulator.create_override()
    execution.add_manipulator(override)
    n = int(round(STOP / 0.01))
    zs = np.empty(n)
    for k in range(n):
        t = k * 0.01
        thrust = [u for t0, u, _ in SCHEDULE if t0 <= t + 1e-9][-1]
        override.slave_real_values(index, [vrs["thrust"]], [thrust])
        execution.step()
        zs[k] = observer.last_real_values(index, [vrs["z"]])[0]
    grid = np.round(np.arange(1, n + 1) * 0.01, 10)
    ref = reference(model, np.concatenate([[0.0], grid]))[0][1:]
    assert np.max(np.abs(zs - ref)) < 1e-6


@pytest.mark.parametrize("version", [2, 3])
def test_binary_depends_on_libc_and_libm_only_and_exports_only_fmi(version, tmp_path):
    readelf, nm = shutil.which("readelf"), shutil.which("nm")
    if not readelf or not nm:
        pytest.fail("binutils not installed (.ci/run installs it)", pytrace=False)
    with zipfile.ZipFile(fmu("VerticalQuadrotor", version)) as zf:
        name = next(n for n in zf.namelist() if n.startswith("binaries/") and n.endswith(".so"))
        lib = tmp_path / "lib.so"
        lib.write_bytes(zf.read(name))
    needed = subprocess.run([readelf, "-d", str(lib)], capture_output=True, text=True).stdout
    libs = {line.split("[")[1].split("]")[0] for line in needed.splitlines() if "NEEDED" in line}
    assert libs <= {"libc.so.6", "libm.so.6"}
    symbols = subprocess.run([nm, "-D", "--defined-only", str(lib)], capture_output=True, text=True).stdout.split()
    exported = [s for s in symbols[2::3]]
    assert exported and all(s.startswith(f"fmi{version}") for s in exported), exported


def test_three_thousand_do_steps_keep_a_finite_state():
    # the cost of a step is what `pyco bench master` reports (a ratio measured in one run); a
    # stopwatch bound here would fail on a loaded machine and prove nothing about the FMU
    s, vrs, unzipdir = _slave(2, "PlanarQuadrotor")
    _setup(s, 2, vrs, params_for("PlanarQuadrotor"))
    s.setReal([vrs["thrust"], vrs["thrust_x"]], [11.0, 0.2])
    n = 3000
    t0 = time.perf_counter()
    for k in range(n):
        s.doStep(currentCommunicationPoint=k * 0.03, communicationStepSize=0.03)
    per_step = (time.perf_counter() - t0) / n
    state = s.getReal([vrs[name] for name in ("z", "vz", "x", "vx")])
    s.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)
    print(f"doStep (incl. FMPy/ctypes overhead): {per_step * 1e6:.1f} us")
    assert np.all(np.isfinite(state)), state
