"""Events at the plant's kinks: the thrust clip ``thrust_effective = max(thrust_available, 0)``
and the drag's air speed ``|v_air| = 2 max(v_air, 0) - v_air``.

The reference is written here from the paper's equations and integrated by
scipy (DOP853, rtol = atol = 1e-13) piecewise: on each branch of the clip and
of the sign of v_air, with the clip's argument and v_air as terminal ``events=``
functions, restarted on the other branch at each root, and at each
communication point (the thrust is held over a step).  It never calls the FMU.

The run is a velocity-hold loop through gusts strong enough to clip the
thrust again and again: the master computes ``thrust = m (g - K vz)`` from
the FMU's vz every 10 ms (zero-order hold).  Before the solver located the
kink, this run was 9.6e-8 m off the reference with 41 clip transitions.
"""

from __future__ import annotations

import shutil

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from scipy.integrate import solve_ivp

from pyco.export import default_fmu_path

# the paper's drag values; gusts of 6 m/s at 3 rad/s; thrust loss c v_air (c = 2 N s/m)
P = dict(
    m=1.0,
    g=9.81,
    rho=1.204,
    C_D=0.25,
    A=0.25,
    wind_mean=0.0,
    gust_amplitude=6.0,
    gust_frequency=3.0,
    efficiency_slope=0.0,
    efficiency_offset=2.0,
    z0=10.0,
    vz0=0.0,
)
K, DT, STOP = 4.0, 0.01, 10.0


def v_air(t, vz, p=P):
    return p["wind_mean"] + p["gust_amplitude"] * np.sin(p["gust_frequency"] * t) - vz


def thrust_available(t, s, u, p=P):
    """The clip's argument: u - b v_air u - c v_air."""
    va = v_air(t, s[1], p)
    return u - p["efficiency_slope"] * va * u - p["efficiency_offset"] * va


def rhs(t, s, u, on, pos, p=P):
    """m dvz/dt = thrust_eff + 1/2 rho C_D A v_air |v_air| - m g on one branch of each kink:
    the clip (``on``) and the sign of v_air (``pos``: |v_air| = v_air)."""
    va = v_air(t, s[1], p)
    eff = thrust_available(t, s, u, p) if on else 0.0
    drag = 0.5 * p["rho"] * p["C_D"] * p["A"] * va * (va if pos else -va)
    return [s[1], (eff + drag - p["m"] * p["g"]) / p["m"]]


def integrate_with_events(s, t0, t1, u, p=P, t_eval=None):
    """States at t1 (and at t_eval), restarting on the other branch at each root of the clip's
    argument and of v_air; returns ``(states, clip transitions, sign changes of v_air, samples)``."""
    on = thrust_available(t0, s, u, p) > 0
    pos = v_air(t0, s[1], p) > 0
    t, clips, signs, samples = t0, 0, 0, []
    while True:

        def clip(t, s, u, on, pos, p):
            return thrust_available(t, s, u, p)

        def sign(t, s, u, on, pos, p):
            return v_air(t, s[1], p)

        clip.terminal = sign.terminal = True
        clip.direction = -1.0 if on else 1.0
        sign.direction = -1.0 if pos else 1.0
        sel = None if t_eval is None else t_eval[(t_eval >= t) & (t_eval <= t1)]
        sol = solve_ivp(
            rhs,
            (t, t1),
            s,
            args=(u, on, pos, p),
            method="DOP853",
            rtol=1e-13,
            atol=1e-13,
            events=[clip, sign],
            dense_output=t_eval is not None,
        )
        if t_eval is not None:
            end = sol.t[-1]
            samples += [(tt, *sol.sol(tt)) for tt in sel if tt <= end]
            t_eval = t_eval[t_eval > end]
        s = sol.y[:, -1]
        if sol.status != 1:
            return s, clips, signs, samples
        if len(sol.t_events[0]):
            clips += 1
            on = not on
        else:
            signs += 1
            pos = not pos
        t = sol.t[-1]


def control(vz):
    return P["m"] * (P["g"] - K * vz)


def reference_loop():
    s = np.array([P["z0"], P["vz0"]])
    zs, transitions, signs = [s[0]], 0, 0
    for k in range(int(round(STOP / DT))):
        s, n, m, _ = integrate_with_events(s, k * DT, (k + 1) * DT, control(s[1]))
        transitions += n
        signs += m
        zs.append(s[0])
    return np.array(zs), transitions, signs


def _open(version, tolerance=None):
    """A Co-Simulation instance initialized with P and the thrust input left at its start value:
    ``(slave, value references, get, set, close)``."""
    path = str(default_fmu_path("VerticalQuadrotor", version))
    md = read_model_description(path)
    unzipdir = fmpy.extract(path)
    cls = fmpy.fmi2.FMU2Slave if version == 2 else fmpy.fmi3.FMU3Slave
    s = cls(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
    s.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    get = s.getReal if version == 2 else s.getFloat64
    set_ = s.setReal if version == 2 else s.setFloat64
    if version == 2:
        s.setupExperiment(tolerance=tolerance, startTime=0.0)
    set_([vr[k] for k in P], list(P.values()))
    if version == 2:
        s.enterInitializationMode()
    else:
        s.enterInitializationMode(tolerance=tolerance, startTime=0.0)
    s.exitInitializationMode()

    def close():
        s.terminate()
        s.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)

    return s, vr, get, set_, close


def fmu_loop(version, tolerance=None):
    s, vr, get, set_, close = _open(version, tolerance)
    zs, vz = [P["z0"]], P["vz0"]
    try:
        for k in range(int(round(STOP / DT))):
            set_([vr["thrust"]], [control(vz)])
            s.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
            z, vz = get([vr["z"], vr["vz"]])
            zs.append(z)
    finally:
        close()
    return np.array(zs)


@pytest.fixture(scope="module")
def reference():
    return reference_loop()


@pytest.mark.parametrize("version", [2, 3])
def test_cosimulation_through_the_kinks_keeps_its_accuracy(reference, version):
    """Through >= 10 clip transitions and >= 10 sign changes of v_air.  With |v_air| integrated
    across its kink (the FMUs before the drag's event) this run was 8.5e-9 m off the reference;
    with the branch switched at the root of v_air it is about 4e-12 m."""
    z_ref, transitions, signs = reference
    assert transitions >= 10
    assert signs >= 10
    assert z_ref.min() > 5.0  # the loop holds the height: no ground needed
    error = np.max(np.abs(fmu_loop(version) - z_ref))
    print(
        f"FMI {version}: {transitions} clip transitions, {signs} sign changes of v_air, max |z - z_ref| = {error:.2e} m"
    )
    assert error < 1e-9


@pytest.mark.parametrize("version", [2, 3])
def test_event_indicator_is_declared(version):
    md = read_model_description(str(default_fmu_path("VerticalQuadrotor", version)))
    assert md.numberOfEventIndicators == 2
    if version == 3:
        names = [e.variable.name for e in md.eventIndicators]
        assert names == ["propeller.thrust_margin", "drag.v_air"]
        assert all(e.variable.causality == "local" for e in md.eventIndicators)


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_handles_the_clip_as_events(version):
    """FMPy's CVode stops at each root of the indicator; the states match the reference."""
    u = 9.81
    grid = np.round(np.arange(0.0, 6.0 + DT / 2, DT), 10)
    res = fmpy.simulate_fmu(
        str(default_fmu_path("VerticalQuadrotor", version)),
        fmi_type="ModelExchange",
        stop_time=6.0,
        output_interval=DT,
        start_values=P,
        input=np.array([(0.0, u), (6.0, u)], dtype=[("time", float), ("thrust", float)]),
        output=["z", "vz", "propeller.thrust_margin"],
    )
    _, transitions, _, samples = integrate_with_events(np.array([P["z0"], P["vz0"]]), 0.0, 6.0, u, t_eval=grid)
    samples = np.array(samples)
    assert transitions >= 3
    z = np.interp(samples[:, 0], res["time"], res["z"])
    assert np.max(np.abs(z - samples[:, 1])) < 1e-6
    # the indicator the FMU reports is the clip's argument above the floor (thrust_min = 0 here)
    avail = [thrust_available(t, (0.0, vz), u) for t, vz in zip(res["time"], res["vz"], strict=True)]
    np.testing.assert_allclose(res["propeller.thrust_margin"], avail, atol=1e-9)


@pytest.mark.parametrize("version", [2, 3])
def test_outputs_read_after_the_inputs_come_from_those_inputs(version):
    """At a communication point, the effective thrust and the acceleration read after setting
    the thrust are those of that thrust and the state (the branch of the clip the next step
    starts on), computed here from the paper's equations, on both sides of the clip.  Before,
    the clip stayed on the branch of the initialization: thrust 0 at the start gave
    thrust_effective 0 after setting 9.81 N."""
    s, vr, get, set_, close = _open(version)
    try:
        for k, u in enumerate([9.81, 0.0, 14.0, 3.0]):
            t = k * DT
            set_([vr["thrust"]], [u])
            z, vz, eff, az = get([vr["z"], vr["vz"], vr["thrust_effective"], vr["az"]])
            on = thrust_available(t, [z, vz], u) > 0
            assert eff == pytest.approx(max(thrust_available(t, [z, vz], u), 0.0), abs=1e-12)
            pos = v_air(t, vz) > 0
            assert az == pytest.approx(rhs(t, [z, vz], u, on, pos)[1], abs=1e-12)
            assert get([vr["thrust_effective"]])[0] == eff  # a second read changes nothing
            s.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
    finally:
        close()
