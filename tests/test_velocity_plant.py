"""VelocityQuadrotor (fmus/) against an independent integration and the first-order response.

The reference equations are written here from the model's documentation: the
onboard loop ``thrust = clip(m (g + (clip(vz_cmd, +-vz_cmd_max) - vz)/tau),
thrust_min, thrust_max)`` on the point mass with drag, wind, gust and propeller
efficiency of the paper; scipy's DOP853 integrates them at tight tolerances.
The schedule drives the command saturation and both thrust limits.
"""

from __future__ import annotations

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from pyco.export import default_fmu_path

MODEL = "VelocityQuadrotor"
STOP = 20.0
DT = 0.01
PARAMS = dict(
    m=0.5,
    g=9.81,
    rho=1.204,
    C_D=0.25,
    A=0.25,
    wind_mean=0.4,
    gust_amplitude=1.0,
    gust_frequency=1.3,
    efficiency_slope=0.05,
    efficiency_offset=0.1,
    tau=0.25,
    vz_cmd_max=0.75,
    thrust_min=3.0,
    thrust_max=7.0,
    z0=3.5,
    vz0=0.2,
)
# piecewise-constant command (start time, vz_cmd): within the limits, saturated down
# (thrust_min active at the switch), saturated up (thrust_max active), back to 0
SCHEDULE = [(0.0, 0.4), (4.0, -1.5), (9.0, 1.2), (14.0, 0.0)]
OUTPUTS = ["z", "vz", "az", "v_air", "vz_cmd_limited", "thrust", "thrust_effective"]


def forces(t, vz, cmd, p):
    """(limited command, onboard thrust, effective thrust, drag) at one instant."""
    limited = min(max(cmd, -p["vz_cmd_max"]), p["vz_cmd_max"])
    thrust = min(max(p["m"] * (p["g"] + (limited - vz) / p["tau"]), p["thrust_min"]), p["thrust_max"])
    wind = p["wind_mean"] + p["gust_amplitude"] * np.sin(p["gust_frequency"] * t)
    v_air = wind - vz
    eff = max(thrust - p["efficiency_slope"] * v_air * thrust - p["efficiency_offset"] * v_air, 0.0)
    drag = 0.5 * p["rho"] * p["C_D"] * p["A"] * v_air * abs(v_air)
    return limited, thrust, eff, drag, v_air


def rhs(t, s, cmd, p):
    _, _, eff, drag, _ = forces(t, s[1], cmd, p)
    return [s[1], (eff + drag - p["m"] * p["g"]) / p["m"]]


def reference(t_out, p=PARAMS, schedule=SCHEDULE):
    """States at ``t_out`` by DOP853 (rtol = atol = 1e-12), restarted at each switch."""
    s = [p["z0"], p["vz0"]]
    edges = [seg[0] for seg in schedule] + [t_out[-1]]
    chunks = []
    for k, (t0, cmd) in enumerate(schedule):
        t1 = edges[k + 1]
        last = k == len(schedule) - 1
        sel = t_out[(t_out >= t0) & ((t_out <= t1) if last else (t_out < t1))]
        sol = solve_ivp(
            rhs, (t0, t1), s, args=(cmd, p), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=sel, dense_output=True
        )
        chunks.append(sol.y)
        s = sol.sol(t1)
    return np.concatenate(chunks, axis=1)


def command(t, schedule=SCHEDULE):
    return np.select([t < b for b in [s[0] for s in schedule[1:]]], [s[1] for s in schedule[:-1]], schedule[-1][1])


def input_signal(schedule=SCHEDULE, stop=STOP):
    rows = []
    for k, (t0, cmd) in enumerate(schedule):
        t1 = schedule[k + 1][0] if k + 1 < len(schedule) else stop
        rows += [(t0, cmd), (t1, cmd)]
    return np.array(rows, dtype=[("time", float), ("vz_cmd", float)])


def fmu(version):
    path = default_fmu_path(MODEL, version)
    assert path.is_file(), f"{path} missing: run pyco build"
    return str(path)


_cache = {}


def simulated(version, kind):
    key = (version, kind)
    if key not in _cache:
        _cache[key] = fmpy.simulate_fmu(
            fmu(version),
            fmi_type=kind,
            stop_time=STOP,
            output_interval=DT,
            start_values=PARAMS,
            input=input_signal(),
            output=OUTPUTS,
        )
    return _cache[key]


GRID = np.round(np.arange(0.0, STOP + DT / 2, DT), 10)


@pytest.mark.parametrize("version", [2, 3])
def test_validates_with_zero_problems(version):
    assert validate_fmu(fmu(version)) == []


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_trajectory_matches_independent_integration(version, kind):
    res = simulated(version, kind)
    ref = reference(GRID)
    assert np.max(np.abs(np.interp(GRID, res["time"], res["z"]) - ref[0])) < 1e-6
    assert np.max(np.abs(np.interp(GRID, res["time"], res["vz"]) - ref[1])) < 1e-6


def test_the_schedule_exercises_the_saturation_and_both_thrust_limits():
    """The reference itself hits every limit (so the trajectory test covers them)."""
    ref = reference(GRID)
    cmd = command(GRID)
    limited, thrust = np.array([forces(t, v, c, PARAMS)[:2] for t, v, c in zip(GRID, ref[1], cmd, strict=True)]).T
    assert np.any(np.abs(cmd) > PARAMS["vz_cmd_max"]) and np.max(np.abs(limited)) == 0.75
    assert np.any(thrust == PARAMS["thrust_min"]) and np.any(thrust == PARAMS["thrust_max"])
    assert np.any((thrust > PARAMS["thrust_min"]) & (thrust < PARAMS["thrust_max"]))


def test_outputs_follow_the_equations():
    res = simulated(2, "CoSimulation")
    t, vz = res["time"], res["vz"]
    cmd = command(t)
    ok = ~np.isin(np.round(t, 10), [s[0] for s in SCHEDULE[1:]])  # FMPy records before the switch
    expected = np.array([forces(ti, v, c, PARAMS) for ti, v, c in zip(t, vz, cmd, strict=True)]).T
    limited, thrust, eff, drag, v_air = expected
    np.testing.assert_allclose(res["vz_cmd_limited"][ok], limited[ok], atol=1e-12)
    np.testing.assert_allclose(res["thrust"][ok], thrust[ok], atol=1e-9)
    np.testing.assert_allclose(res["thrust_effective"][ok], eff[ok], atol=1e-9)
    np.testing.assert_allclose(res["v_air"][ok], v_air[ok], atol=1e-12)
    np.testing.assert_allclose(res["az"][ok], ((eff + drag) / PARAMS["m"] - PARAMS["g"])[ok], atol=1e-9)


@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_fmi2_and_fmi3_agree(kind):
    a, b = simulated(2, kind), simulated(3, kind)
    assert len(a) == len(b)
    for name in a.dtype.names:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-9, err_msg=name)


@pytest.mark.parametrize("version", [2, 3])
def test_first_order_velocity_response_in_vacuum(version):
    """rho = 0, no losses, limits inactive: vz = c + (vz0 - c) exp(-t/tau) and
    z = z0 + c t + tau (vz0 - c)(1 - exp(-t/tau)) for a constant command c."""
    p = dict(m=0.42, rho=0.0, tau=0.3, z0=2.0, vz0=-0.4)
    c = 0.6
    res = fmpy.simulate_fmu(
        fmu(version),
        fmi_type="CoSimulation",
        stop_time=3.0,
        output_interval=0.05,
        start_values=p,
        input=np.array([(0.0, c), (3.0, c)], dtype=[("time", float), ("vz_cmd", float)]),
        output=["z", "vz", "thrust"],
    )
    t = res["time"]
    e = np.exp(-t / p["tau"])
    np.testing.assert_allclose(res["vz"], c + (p["vz0"] - c) * e, atol=1e-9)
    np.testing.assert_allclose(res["z"], p["z0"] + c * t + p["tau"] * (p["vz0"] - c) * (1 - e), atol=1e-9)
    # hover thrust m g plus the loop's correction; the default limits stay inactive
    assert res["thrust"].min() > 0.0 and res["thrust"].max() < 8.2


def test_default_parameters_are_the_documented_choices():
    from fmpy import read_model_description

    md = read_model_description(fmu(2))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert start["m"] == 0.42 and start["tau"] == 0.3 and start["vz_cmd_max"] == 0.75
    assert start["thrust_min"] == 0.0 and start["thrust_max"] == 8.2
    # the documented claim: |vz_cmd| <= vz_cmd_max asks for 0.49..1.51 m g at most
    span = 2 * start["vz_cmd_max"] / start["tau"] / start["g"]
    assert start["thrust_min"] < start["m"] * start["g"] * (1 - span)
    assert start["m"] * start["g"] * (1 + span) < start["thrust_max"]
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["vz_cmd"]


def test_example_velocity_sine_matches_an_independent_integration(tmp_path):
    """Examples.VelocitySine built from modelica/: vz_cmd = sin(0.8 t), clipped at 0.75 m/s."""
    from pyco.export import repo_root
    from pyco.export.build import build_fmus

    built = build_fmus(repo_root() / "modelica", tmp_path, ["QuadrotorOF.Examples.VelocitySine"], fmi_versions=(2,))
    res = fmpy.simulate_fmu(
        str(built[0].path), stop_time=20.0, output_interval=0.01, output=["z", "vz", "vz_cmd_limited"]
    )
    p = dict(
        PARAMS,
        m=0.42,
        wind_mean=0.0,
        gust_amplitude=0.0,
        efficiency_slope=0.0,
        efficiency_offset=0.0,
        tau=0.3,
        thrust_min=0.0,
        thrust_max=8.2,
        z0=3.5,
        vz0=0.0,
    )
    sol = solve_ivp(
        lambda t, s: rhs(t, s, np.sin(0.8 * t), p),
        (0, 20),
        [3.5, 0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        t_eval=res["time"],
    )
    np.testing.assert_allclose(res["z"], sol.y[0], atol=1e-6)
    np.testing.assert_allclose(res["vz"], sol.y[1], atol=1e-6)
    assert res["vz_cmd_limited"].max() == pytest.approx(0.75, abs=1e-12)
