"""Critical gains with the plant linearized from the FMUs, and ``pyco stability``
(in this process).  The FMUs in ``fmus/`` are part of the repository: a missing
one is a failure."""

import json
import math

import pytest
from numpy.testing import assert_allclose

from pyco.analysis import continuous_gains, critical_gain_discrete, default_fmu

VERTICAL = default_fmu("z")
PLANAR = default_fmu("x")


def test_fmus_are_in_the_repository():
    assert VERTICAL.is_file(), VERTICAL
    assert PLANAR.is_file(), PLANAR


def paper_drag_gain(z, T, vz, p):
    E = math.exp(p * T)
    return (2 * p**2 + 2 * p**2 * E) * z**2 / ((2 * E - 2 - T * p - T * p * E) * vz + (2 * p * E - 2 * p) * z)


@pytest.mark.parametrize("z, T, vz", [(1.0, 0.03, 0.0), (10.0, 0.03, -0.1), (5.0, 0.1, -2.0), (2.0, 0.01, -0.02)])
def test_fmu_vacuum_critical_gain(z, T, vz):
    r = critical_gain_discrete(z, T, vz=vz, drag=0.0)
    assert_allclose(r.critical_gain, 2 * z / T, rtol=1e-6)


@pytest.mark.parametrize("z, T, vz", [(10.0, 0.03, -0.1), (3.0, 0.03, -1.0), (10.0, 0.1, -0.5)])
def test_fmu_drag_critical_gain(z, T, vz):
    drag = 0.5
    r = critical_gain_discrete(z, T, vz=vz, drag=drag)
    p = 2 * drag * abs(vz)
    assert_allclose(r.p_fmu, p, rtol=1e-6)
    assert_allclose(r.critical_gain, paper_drag_gain(z, T, vz, p), rtol=1e-6)
    assert abs(r.critical_gain / (2 * z / T) - 1) < 1e-3  # pT <= 0.1 here


def test_fmu_continuous_gains():
    g = {z: continuous_gains(z, 0.15, 2, drag=0.5, theta_ref=-0.01) for z in (1.0, 10.0)}
    assert g[10.0].onset_gain == pytest.approx(24.3, abs=0.1)  # the paper's figure
    assert g[10.0].onset_gain / g[1.0].onset_gain == pytest.approx(10.0, rel=0.02)
    assert g[10.0].instability_gain / g[1.0].instability_gain == pytest.approx(10.0, rel=0.02)
    assert continuous_gains(10.0, 0.0, drag=0.5, theta_ref=-0.01).instability_gain is None


@pytest.mark.parametrize("z, T, vx", [(1.0, 0.03, 0.0), (10.0, 0.03, 0.5), (4.0, 0.01, -1.0)])
def test_fmu_horizontal_critical_gain(z, T, vx):
    r = critical_gain_discrete(z, T, vx=vx, axis="x", drag=0.0)
    assert_allclose(r.critical_gain, 2 * z / T, rtol=1e-6)


@pytest.fixture
def run_cli(pyco_here):
    """``pyco stability ARGS`` in this process."""
    return lambda *args: pyco_here("stability", *args)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--z", "abc"], "--z: expected comma-separated positive numbers, got 'abc'"),
        (["--z", "1,-2"], "--z: expected comma-separated positive numbers, got '1,-2'"),
        (["--period", "0"], "--period: expected comma-separated positive numbers, got '0'"),
        (["--delay", "-0.1"], "--delay: expected comma-separated non-negative numbers, got '-0.1'"),
        (["--pade-order", "0"], "--pade-order: expected an integer from 1 to 10, got 0"),
    ],
)
def test_cli_bad_input(args, message, run_cli):
    res = run_cli(*args)
    assert res.returncode == 2
    assert res.stderr.strip() == f"pyco: error: {message}"
    assert "Traceback" not in res.stderr


def test_cli_json(tmp_path, run_cli):
    res = run_cli("--z", "1,10", "--period", "0.03", "--delay", "0.15", "--json", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert len(data["discrete"]) == 2 and len(data["continuous"]) == 2
    for row in data["discrete"]:
        assert {"z", "period", "vz", "drag", "critical_gain", "analytic_gain"} <= set(row)
        assert_allclose(row["critical_gain"], row["analytic_gain"], rtol=1e-6)
        assert_allclose(row["vz"], -0.01 * row["z"])
    for row in data["continuous"]:
        assert {"z", "delay", "pade_order", "drag", "onset_gain", "instability_gain"} <= set(row)
        assert row["pade_order"] == 2
        assert 0 < row["onset_gain"] < row["instability_gain"]
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["root_locus_continuous_z_tau0.15.png", "root_locus_discrete_z_T0.03.png"]


def test_cli_table(run_cli):
    res = run_cli("--z", "10")
    assert res.returncode == 0, res.stderr
    assert "K numeric" in res.stdout and "K onset" in res.stdout
