"""The predicted gain-to-height line on the edge of oscillation
(:func:`pyco.analysis.edge_of_oscillation_line`) against references derived here:
``K* = 2 z / T`` in vacuum without delay (Jury, see test_stability.py), the unit-circle
condition of the delayed integrator in hover, and the paper's drag formula."""

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pyco.analysis import LinearPlant, edge_of_oscillation_line
from pyco.errors import PycoError

HOVER_HEIGHTS = np.arange(5.0, 51.0, 5.0)  # the paper's hover experiment


def vertical(theta, p_of_z=lambda z: 0.0):
    """plant(z) of the paper's vertical model at vz = theta z."""

    def plant(z):
        vz = theta * z
        return LinearPlant(
            A=[[0, 1], [0, -p_of_z(z)]], B=[[0], [1]], C=[[-vz / z**2, 1 / z]], D=[[0]], state_names=("z", "vz")
        )

    return plant


@pytest.mark.parametrize("T", [0.01, 0.03, 0.1])
@pytest.mark.parametrize("theta", [0.0, -0.05, -0.5])
def test_vacuum_no_delay_is_2z_over_T(T, theta):
    line = edge_of_oscillation_line(HOVER_HEIGHTS, T, theta_ref=theta, plant=vertical(theta))
    assert_allclose(line.critical_gains, 2 * HOVER_HEIGHTS / T, rtol=1e-10)
    assert_allclose(line.slope, T / 2, rtol=1e-10)
    assert abs(line.intercept) < 1e-9
    assert line.max_residual < 1e-9
    assert_allclose(line.height(2 * 7.0 / T), 7.0, rtol=1e-10)


def test_fmu_hover_vacuum_no_delay_is_2z_over_T():
    line = edge_of_oscillation_line([1.0, 5.0, 20.0], 0.03, drag=0.0)
    assert_allclose(line.slope, 0.03 / 2, rtol=1e-6)
    assert abs(line.intercept) < 1e-6


@pytest.mark.parametrize("d", [1, 2, 5])
def test_hover_delay_slope(d):
    # hover in vacuum, d samples of delay: w^d (w - 1) + K T / z = 0 reaches |w| = 1 at
    # K = (z/T) 2 sin(pi / (2 (2d + 1))): still proportional, with a smaller slope
    T = 0.03
    line = edge_of_oscillation_line(HOVER_HEIGHTS, T, d, plant=vertical(0.0))
    assert_allclose(line.slope, T / (2 * math.sin(math.pi / (2 * (2 * d + 1)))), rtol=1e-9)
    assert abs(line.intercept) < 1e-8


def test_thrust_controlled_fmu_loop_of_the_paper_simulations():
    # the paper's simulations: T = 0.03 s, 0.15 s delay (5 samples), 1/2 rho C_D A = 0.5,
    # hover (theta_ref = 0) at 5 ... 50 m; without wind the drag has no effect in hover
    line = edge_of_oscillation_line(HOVER_HEIGHTS, 0.03, 5, drag=0.5)
    assert_allclose(line.slope, 0.03 / (2 * math.sin(math.pi / 22)), rtol=1e-6)  # 0.1054
    assert abs(line.intercept) < 1e-5
    # wind gives a drag pole p = 2 drag |wind| that lowers the slope the same for both signs
    up, down = (edge_of_oscillation_line(HOVER_HEIGHTS[::3], 0.03, 5, drag=0.5, wind=w) for w in (3.0, -3.0))
    assert_allclose(up.slope, down.slope, rtol=1e-6)
    assert up.slope < line.slope


def test_drag_heights_follow_the_paper_formula():
    T, theta, drag = 0.03, -0.05, 0.5

    def p_of_z(z):
        return 2 * drag * abs(theta * z)

    line = edge_of_oscillation_line(HOVER_HEIGHTS, T, theta_ref=theta, drag=drag, plant=vertical(theta, p_of_z))
    for z, k in zip(line.heights, line.critical_gains, strict=True):
        p, vz, E = p_of_z(z), theta * z, math.exp(p_of_z(z) * T)
        ref = (2 * p**2 + 2 * p**2 * E) * z**2 / ((2 * E - 2 - T * p - T * p * E) * vz + (2 * p * E - 2 * p) * z)
        assert_allclose(k, ref, rtol=1e-8)
    # the least-squares line through them, computed here
    a, b = np.polyfit(line.critical_gains, line.heights, 1)
    assert_allclose([line.slope, line.intercept], [a, b], rtol=1e-12)
    assert line.slope == pytest.approx(T / 2, rel=0.01)


def test_as_dict_is_json():
    line = edge_of_oscillation_line([1.0, 2.0], 0.03, plant=vertical(0.0))
    record = json.loads(json.dumps(line.as_dict()))
    assert record["slope"] == pytest.approx(0.015)
    assert record["heights"] == [1.0, 2.0] and record["delay_samples"] == 0


@pytest.mark.parametrize(
    "heights, message",
    [
        ([10.0], "heights: expected at least two distinct heights"),
        ([10.0, 10.0], "heights: expected at least two distinct heights"),
        ([1.0, -2.0], "heights: expected a positive number, got -2.0"),
        (["a", "b"], "heights: expected positive numbers"),
    ],
)
def test_bad_heights(heights, message):
    with pytest.raises(PycoError, match=message):
        edge_of_oscillation_line(heights, 0.03, plant=vertical(0.0))


def test_climbing_has_no_edge():
    with pytest.raises(PycoError, match="no critical gain at 1 m, 2 m"):
        edge_of_oscillation_line([1.0, 2.0], 0.03, theta_ref=0.1, plant=vertical(0.1))
