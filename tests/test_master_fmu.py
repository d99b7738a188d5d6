"""The master with the plant FMU: ZOH and delay exactness against recurrences computed here."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pyco import scenario as sc
from pyco.paths import scenario_path

T = 0.03


def vacuum_loop(delay, K=8.0, ref=-0.1, z0=10.0, vz0=-1.0, end=6.0, fmi="2"):
    return sc.from_dict(
        {
            "run": {"end_time": end, "seed": 0},
            "plant": {
                "fmu": "VerticalQuadrotor",
                "fmi_version": fmi,
                "parameters": {"rho": 0.0, "z0": z0, "vz0": vz0, "m": 1.0},
            },
            "observer": {"period": T, "delay": delay},
            "controller": {"kind": "P", "gain": K, "theta_ref": ref},
        }
    )


def recurrence(lag, K=8.0, ref=-0.1, z0=10.0, vz0=-1.0, n=200):
    """z+ = z + T vz + T^2/2 a, vz+ = vz + T a with a = K (ref - theta[k - lag]);
    before the first delayed value the controller sees theta at t = 0."""
    z, vz, theta = [z0], [vz0], []
    for k in range(n):
        theta.append(vz[k] / z[k])
        a = K * (ref - theta[max(k - lag, 0)])
        z.append(z[k] + T * vz[k] + T * T / 2 * a)
        vz.append(vz[k] + T * a)
    return np.array(z), np.array(vz)


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_zoh_exactness_without_delay(fmi):
    r = sc.run(vacuum_loop(0.0, fmi=fmi))
    assert r.stop_reason == "end_time"
    t, z = r.at_samples("z", T)
    assert len(z) == 201
    zr, vzr = recurrence(0)
    assert_allclose(z, zr[:201], rtol=0, atol=1e-9)
    assert_allclose(r.at_samples("vz", T)[1], vzr[:201], rtol=0, atol=1e-9)


@pytest.mark.parametrize("delay, lag", [(0.15, 5), (0.1, 4)])
def test_delay_exactness(delay, lag):
    """0.15 s is 5 samples; 0.1 s is not a multiple of T: the controller sees the
    sample taken 4 periods earlier (released at t - 0.02)."""
    r = sc.run(vacuum_loop(delay))
    t, z = r.at_samples("z", T)
    zr, _ = recurrence(lag)
    assert_allclose(z, zr[: len(z)], rtol=0, atol=1e-9)
    # and the other lag is measurably different (the test can fail)
    zo, _ = recurrence(lag + 1)
    assert np.max(np.abs(z - zo[: len(z)])) > 1e-4


def test_delayed_release_instants_are_events():
    r = sc.run(vacuum_loop(0.1, end=0.3))
    # samples at k T, releases at k T + 0.1 -> the events between 0 and 0.3
    expected = sorted(set(np.round(np.arange(0, 0.31, T), 9)) | set(np.round(np.arange(0.1, 0.31, T), 9)))
    assert_allclose(np.unique(np.round(r.time, 9)), expected, atol=1e-12)


def test_metadata_has_token_seed_and_version():
    r = sc.run(vacuum_loop(0.0, end=0.3))
    md = r.metadata
    assert md["seed"] == 0 and md["package_version"] and len(md["fmu_token"]) >= 8


class _Interrupt(Exception):
    pass


@pytest.mark.parametrize("exc", [KeyboardInterrupt, _Interrupt])
def test_fmu_is_terminated_and_freed_on_interrupt_and_error(exc, monkeypatch):
    import os

    from pyco.components.controller import DivergenceController

    system = sc.build(vacuum_loop(0.0))
    plant = system.plant
    calls = []
    real_close = type(plant).close

    def close(self):
        calls.append(self.folder)
        real_close(self)

    monkeypatch.setattr(type(plant), "close", close)
    step = DivergenceController.step

    def boom(self, t, u):
        if t >= 0.3:
            raise exc()
        return step(self, t, u)

    monkeypatch.setattr(DivergenceController, "step", boom)
    from pyco.master import Master

    with pytest.raises(exc):
        Master(system).run(6.0)
    assert len(calls) == 1 and calls[0] is not None
    assert not os.path.exists(calls[0])  # unzipped FMU removed
    assert plant._fmu is None


def test_fmu_status_error_is_reported_with_time():
    # a negative communication step is refused by the FMU: the master reports it as an error stop
    from pyco.errors import SimulationError
    from pyco.fmu import FmuPlant

    plant = FmuPlant(sc.resolve_fmu(vacuum_loop(0.0)))
    plant.start(0.0)
    try:
        with pytest.raises(SimulationError, match="doStep returned (Error|Discard|Fatal) at t = 0"):
            plant.do_step(0.0, -1.0)
    finally:
        plant.close()


@pytest.mark.parametrize("loop", ["table", "search", "jacobi"])
def test_the_first_row_comes_from_the_inputs_of_the_first_step(loop, monkeypatch):
    """The row of t = 0 shows the plant's outputs for the inputs it steps with from t = 0 (the
    effective thrust and the acceleration are direct feedthroughs of the thrust).  Checked
    against the trajectory itself: the change of v_z over the first step equals the trapezoid of
    the acceleration at its two ends, and the effective thrust at t = 0 is the one held over the
    step (read at its end).  Before, the first row showed the FMU's initialization with its
    start input (thrust_effective 0, az = -7.81 m/s^2 against +2.0 on the trajectory)."""
    from pyco.master import schedule as schedule_module

    if loop == "search":  # no event table: the loop that finds each next event
        monkeypatch.setattr(schedule_module, "MAX_TABLE_EVENTS", 0)
    overrides = ["run.end_time=0.3"] + (['run.exchange="jacobi"'] if loop == "jacobi" else [])
    r = sc.run(sc.load(scenario_path("fixed_gain_landing"), overrides))
    t, vz, az, eff = (np.asarray(r[n]) for n in ("time", "vz", "plant.az", "thrust_effective"))
    h = t[1] - t[0]
    assert eff[0] == eff[1] > 9.0  # the thrust held over the first step (the hover thrust)
    assert vz[1] - vz[0] == pytest.approx(0.5 * h * (az[0] + az[1]), abs=2e-4)
