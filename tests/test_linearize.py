"""Linearization of the plant FMUs (Model Exchange) against Jacobians written here.

The FMUs in ``fmus/`` are part of the repository: a missing one is a failure.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pyco.analysis import default_fmu, drag_parameters, linearize
from pyco.errors import PycoError

VERTICAL = default_fmu("z")
PLANAR = default_fmu("x")

# an operating point with drag on both signs of v_air, no efficiency loss, no gusts
PARAMS = {
    "m": 1.3,
    "rho": 1.204,
    "C_D": 0.25,
    "A": 0.25,
    "gust_amplitude": 0.0,
    "efficiency_slope": 0.0,
    "efficiency_offset": 0.0,
}


def analytic_vertical(z, vz, wind, m, rho, C_D, A, **_):
    """m dvz/dt = T' + 1/2 rho C_D A v_air |v_air| - m g, v_air = wind - vz, T' = m (g + u):
    d(dvz/dt)/dvz = -rho C_D A |v_air| / m = -p, d(dvz/dt)/du = 1, theta = vz/z."""
    p = rho * C_D * A * abs(wind - vz) / m
    A_ = np.array([[0.0, 1.0], [0.0, -p]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[-vz / z**2, 1.0 / z]])
    return A_, B, C


@pytest.mark.parametrize("z, vz, wind", [(10.0, -0.5, 0.3), (1.0, -0.01, 0.0), (4.0, 1.0, -2.0)])
def test_vertical_matches_analytic_jacobian(z, vz, wind):
    plant = linearize(VERTICAL, z, vz, wind=wind, parameters=PARAMS)
    A, B, C = analytic_vertical(z, vz, wind, **PARAMS)
    order = [plant.state_names.index(n) for n in ("z", "vz")]
    assert_allclose(plant.A[np.ix_(order, order)], A, atol=1e-8)
    assert_allclose(plant.B[order], B, atol=1e-8)
    assert_allclose(plant.C[:, order], C, atol=1e-12)
    assert_allclose(plant.D, [[0.0]])
    # trim: T' = m g - 1/2 rho C_D A v_air |v_air|
    v_air = wind - vz
    f_d = 0.5 * PARAMS["rho"] * PARAMS["C_D"] * PARAMS["A"] * v_air * abs(v_air)
    g = 9.81
    assert_allclose(plant.operating_point.inputs["thrust"], PARAMS["m"] * g - f_d, rtol=1e-9)


def test_finite_differences_match_directional_derivatives():
    from fmpy import read_model_description

    for fmu in (VERTICAL, PLANAR):  # both FMUs export fmi2GetDirectionalDerivative
        assert read_model_description(str(fmu)).modelExchange.providesDirectionalDerivative, fmu
    a = linearize(VERTICAL, 10.0, -0.5, wind=0.3, parameters=PARAMS, method="directional")
    b = linearize(VERTICAL, 10.0, -0.5, wind=0.3, parameters=PARAMS, method="finite-difference")
    assert (a.method, b.method) == ("directional", "finite-difference")
    assert_allclose(a.A, b.A, atol=1e-7)
    assert_allclose(a.B, b.B, atol=1e-7)


def test_drag_mapping_uses_model_defaults():
    from fmpy import read_model_description

    md = read_model_description(str(VERTICAL))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter" and v.start is not None}
    rho = drag_parameters(md, 0.5)["rho"]
    assert_allclose(0.5 * rho * start["C_D"] * start["A"] / start["m"], 0.5, rtol=1e-14)
    # the drag pole realized by the FMU: p = 2 drag |v_air|
    plant = linearize(VERTICAL, 10.0, -0.1, parameters={"rho": rho, "efficiency_slope": 0.0, "efficiency_offset": 0.0})
    assert_allclose(plant.drag_pole(), 2 * 0.5 * 0.1, rtol=1e-7)


@pytest.mark.parametrize("vx, wind_x", [(0.5, 0.0), (-1.0, 2.0)])
def test_planar_matches_analytic_jacobian(vx, wind_x):
    z, vz, wind = 5.0, -0.2, 0.0
    plant = linearize(PLANAR, z, vz, wind=wind, axis="x", vx=vx, wind_x=wind_x, parameters=PARAMS)
    names = ("z", "vz", "x", "vx")
    order = [plant.state_names.index(n) for n in names]
    k = PARAMS["rho"] * PARAMS["C_D"] * PARAMS["A"] / PARAMS["m"]
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[1, 1] = -k * abs(wind - vz)
    A[3, 3] = -k * abs(wind_x - vx)
    assert_allclose(plant.A[np.ix_(order, order)], A, atol=1e-8)
    assert_allclose(plant.B[order].ravel(), [0, 0, 0, 1], atol=1e-8)
    assert_allclose(plant.C[:, order].ravel(), [-vx / z**2, 0, 0, 1 / z], atol=1e-12)
    v_air = wind_x - vx
    assert_allclose(
        plant.operating_point.inputs["thrust_x"],
        -0.5 * PARAMS["rho"] * PARAMS["C_D"] * PARAMS["A"] * v_air * abs(v_air),
        rtol=1e-9,
        atol=1e-12,
    )


def test_unknown_parameter_is_an_error():
    with pytest.raises(PycoError, match="unknown parameter.*rh0"):
        linearize(VERTICAL, 10.0, 0.0, parameters={"rh0": 1.0})


def test_missing_fmu_is_an_error(tmp_path):
    with pytest.raises(PycoError, match="plant FMU not found"):
        linearize(tmp_path / "nothing.fmu", 10.0, 0.0)


def test_bad_height_is_an_error(tmp_path):
    with pytest.raises(PycoError, match="z: expected a positive height"):
        linearize(tmp_path / "nothing.fmu", -1.0, 0.0)
    with pytest.raises(PycoError, match="axis"):
        linearize(tmp_path / "nothing.fmu", 1.0, 0.0, axis="y")
    assert math.isfinite(1.0)
