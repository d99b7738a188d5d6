"""The plant's thrust floor ``thrust_min``: the paper's max{..., 0} by default, no clip when lowered.

The reference is the paper's vertical axis (m dvz/dt = max(u', floor) + f_D - m g, dz/dt = vz)
integrated here with scipy's DOP853; a thrust schedule that commands a negative thrust (as a P
loop far beyond its edge does: the paper's 0.5 m oscillation at 50 m implies swings of tens of N)
separates the two.
"""

from __future__ import annotations

import fmpy
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pyco.export import default_fmu_path

STOP, DT = 6.0, 0.01
# ½ρC_DA = 0.5 as in the paper's simulations, a mean wind that the drag acts against
PARAMS = dict(m=1.0, g=9.81, rho=1.0, C_D=1.0, A=1.0, wind_mean=0.5, z0=20.0, vz0=0.0)
# thrust in N: hover, then a push down (negative thrust), then a strong climb
SCHEDULE = [(0.0, 9.81), (1.0, -6.0), (2.5, 25.0), (4.0, -2.0)]


def _rhs(t, s, thrust, floor):
    vz = s[1]
    v_air = PARAMS["wind_mean"] - vz
    f_d = 0.5 * PARAMS["rho"] * PARAMS["C_D"] * PARAMS["A"] * v_air * abs(v_air)
    return [vz, (max(thrust, floor) + f_d - PARAMS["m"] * PARAMS["g"]) / PARAMS["m"]]


def _reference(t_out, floor):
    s = [PARAMS["z0"], PARAMS["vz0"]]
    edges = [t for t, _ in SCHEDULE] + [STOP]
    out = []
    for k, (t0, thrust) in enumerate(SCHEDULE):
        t1 = edges[k + 1]
        last = k == len(SCHEDULE) - 1
        sel = t_out[(t_out >= t0) & ((t_out <= t1) if last else (t_out < t1))]
        sol = solve_ivp(_rhs, (t0, t1), s, args=(thrust, floor), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=sel)
        out.append(sol.y[0])
        s = solve_ivp(_rhs, (t0, t1), s, args=(thrust, floor), method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    return np.concatenate(out)


def _input():
    rows = []
    for k, (t0, thrust) in enumerate(SCHEDULE):
        t1 = SCHEDULE[k + 1][0] if k + 1 < len(SCHEDULE) else STOP
        rows += [(t0, thrust), (t1, thrust)]
    return np.array(rows, dtype=[("time", float), ("thrust", float)])


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("floor", [None, -1e9])
def test_the_thrust_floor_clips_at_zero_by_default_and_not_when_lowered(version, floor):
    start = dict(PARAMS) if floor is None else dict(PARAMS, thrust_min=floor)
    res = fmpy.simulate_fmu(
        str(default_fmu_path("VerticalQuadrotor", version)),
        fmi_type="CoSimulation",
        stop_time=STOP,
        output_interval=DT,
        start_values=start,
        input=_input(),
        output=["z", "thrust_effective"],
    )
    ref = _reference(res["time"], 0.0 if floor is None else floor)
    assert np.max(np.abs(res["z"] - ref)) < 1e-6
    pushing = (res["time"] > 1.2) & (res["time"] < 2.4)
    expected = 0.0 if floor is None else -6.0
    assert np.allclose(res["thrust_effective"][pushing], expected, atol=1e-9)
    # the two references differ by metres: the floor is what the test sees
    assert np.max(np.abs(_reference(res["time"], 0.0) - _reference(res["time"], -1e9))) > 1.0
