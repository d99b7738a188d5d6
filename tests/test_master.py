"""Master semantics (events, ticks, delays, ordering, stops) with a plant written here.

The plant is a double integrator in vacuum, stepped exactly (z+ = z + h vz +
h^2/2 a); the FMU-based exactness tests are in test_master_fmu.py.
"""

from fractions import Fraction

import numpy as np
import pytest

from pyco.components.base import Component
from pyco.components.controller import DivergenceController
from pyco.components.observer import IdealObserver
from pyco.errors import SystemBuildError
from pyco.master import Connection as C
from pyco.master import Master, System, touchdown


class VacuumPlant:
    inputs = ("thrust",)
    outputs = ("z", "vz")
    units = {"z": "m", "vz": "m/s", "thrust": "N"}

    def __init__(self, z0=10.0, vz0=0.0, m=1.0, g=9.81):
        self.z0, self.vz0, self.m, self.g = z0, vz0, m, g
        self.steps = []
        self.closed = False

    def start_value(self, name):
        return self.m * self.g

    def start(self, t0):
        self.z, self.vz, self.u = self.z0, self.vz0, self.m * self.g

    def set_inputs(self, u, t):
        self.u = u[0]

    def do_step(self, t, h):
        self.steps.append((t, h))
        a = self.u / self.m - self.g
        self.z += self.vz * h + 0.5 * a * h * h
        self.vz += a * h

    def get_outputs(self, t):
        return [self.z, self.vz]

    def close(self):
        self.closed = True


class Probe(Component):
    """Records (t, inputs) at every firing; outputs its firing count."""

    outputs = ("count",)

    def __init__(self, name, period, inputs=("x",), offset=0.0):
        super().__init__(name, period, offset)
        self.inputs = tuple(inputs)
        self.seen = []

    def reset(self):
        super().reset()
        self.seen = []

    def step(self, t, u):
        self.seen.append((t, tuple(u)))
        return (float(len(self.seen)),)


def loop(plant, T=0.03, delay=0.0, gain=5.0, ref=-0.1):
    return System(
        plant,
        [DivergenceController("controller", T, gain=gain, theta_ref=ref), IdealObserver("observer", T)],
        [
            C("observer.z", "plant.z"),
            C("observer.vz", "plant.vz"),
            C("controller.theta", "observer.theta_z", delay),
            C("plant.thrust", "controller.thrust"),
        ],
    )


def test_components_fire_in_dependency_order_whatever_the_list_order():
    sysm = loop(VacuumPlant())
    assert [c.name for c in sysm.order] == ["observer", "controller"]


def test_multi_rate_instants_are_exact_over_1000_s():
    plant = VacuumPlant(z0=1e6)
    obs = Probe("obs", 1 / 15, inputs=("z",))
    ctl = Probe("ctl", 0.03, inputs=("z",))
    sysm = System(plant, [obs, ctl], [C("obs.z", "plant.z"), C("ctl.z", "plant.z")])
    assert sysm.ticks_per_second == 300
    Master(sysm).run(1000.0)
    t_obs = [t for t, _ in obs.seen]
    t_ctl = [t for t, _ in ctl.seen]
    assert len(t_obs) == 15001 and len(t_ctl) == 33334
    assert t_obs == [float(Fraction(k, 15)) for k in range(15001)]
    assert t_ctl == [float(Fraction(3 * k, 100)) for k in range(33334)]
    # the plant is stepped from event to event, never past one
    events = sorted(set(t_obs) | set(t_ctl))
    starts = [t for t, _ in plant.steps]
    assert starts == events[:-1]
    ends = [t + h for t, h in plant.steps]
    np.testing.assert_allclose(ends, events[1:], rtol=0, atol=1e-9)


def test_delay_releases_at_exactly_t_plus_delay_and_t0_value_before():
    src = Probe("src", 0.1, inputs=())
    dst = Probe("dst", 0.01, inputs=("x",))
    sysm = System(VacuumPlant(), [dst, src], [C("dst.x", "src.count", 0.25)])
    Master(sysm).run(1.0)
    seen = dict(dst.seen)
    # src fires at 0, 0.1, 0.2 ... with count 1, 2, 3 ...; dst sees count(t - 0.25)
    for k in range(101):
        t = k / 100
        expected = 1.0 if t < 0.25 else float(int(round((t - 0.25) * 1e6)) // 100000 + 1)
        assert seen[float(Fraction(k, 100))][0] == expected, t


def test_release_of_a_delayed_value_is_an_event():
    src = Probe("src", 0.1, inputs=())
    dst = Probe("dst", 0.1, inputs=("x",))
    sysm = System(VacuumPlant(), [src, dst], [C("dst.x", "src.count", 0.05)])
    r = Master(sysm).run(0.3)
    np.testing.assert_allclose(np.unique(r.time), [0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3], atol=1e-12)
    assert list(r["dst.x"][r.time == 0.15]) == [2.0]


def test_algebraic_loop_is_rejected_when_built():
    a, b = Probe("a", 0.1, inputs=("x",)), Probe("b", 0.1, inputs=("x",))
    with pytest.raises(SystemBuildError, match="algebraic loop.*a -> b -> a|algebraic loop.*b -> a -> b"):
        System(VacuumPlant(), [a, b], [C("a.x", "b.count"), C("b.x", "a.count")])
    # a delay breaks it
    System(VacuumPlant(), [a, b], [C("a.x", "b.count", 0.1), C("b.x", "a.count")])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(ticks_per_second=1000, period=0.0005), r"a.period = 0.0005 s is not a whole number of ticks"),
        (dict(ticks_per_second=None, period=np.pi / 10), r"not a rational number of seconds"),
    ],
)
def test_periods_must_be_whole_ticks(kwargs, match):
    p = Probe("a", kwargs["period"], inputs=())
    with pytest.raises(SystemBuildError, match=match):
        System(VacuumPlant(), [p], [], ticks_per_second=kwargs["ticks_per_second"])


def test_end_time_must_be_whole_ticks():
    sysm = System(VacuumPlant(), [Probe("a", 0.1, inputs=())], [])
    assert sysm.ticks_per_second == 10
    with pytest.raises(SystemBuildError, match="end_time = 0.15 s is not a whole number of ticks"):
        Master(sysm).run(0.15)


@pytest.mark.parametrize(
    "cons, match",
    [
        ([], "input a.x is not connected"),
        ([C("a.x", "plant.nope")], "not a signal"),
        ([C("a.y", "plant.z")], "a has no input 'y'"),
        ([C("a.x", "plant.z"), C("a.x", "plant.vz")], "connected twice"),
        ([C("a.x", "plant.z", 0.1)], "delay on a continuous plant output"),
    ],
)
def test_bad_connections(cons, match):
    with pytest.raises(SystemBuildError, match=match):
        System(VacuumPlant(), [Probe("a", 0.1)], cons)


class Exploder(Probe):
    def __init__(self, *a, exc=None, at=0.5, **k):
        super().__init__(*a, **k)
        self.exc, self.at = exc, at

    def step(self, t, u):
        if t >= self.at:
            if self.exc is None:
                return (float("nan"),)
            raise self.exc
        return super().step(t, u)


def test_nan_stops_with_error_naming_time_component_and_signal():
    plant = VacuumPlant()
    sysm = System(plant, [Exploder("boom", 0.1, inputs=())], [])
    r = Master(sysm).run(2.0)
    assert r.stop_reason == "error"
    assert r.error["component"] == "boom" and r.error["signal"] == "boom.count"
    assert r.error["time"] == pytest.approx(0.5)
    assert plant.closed


def test_interrupt_closes_the_plant():
    plant = VacuumPlant()
    sysm = System(plant, [Exploder("boom", 0.1, inputs=(), exc=KeyboardInterrupt())], [])
    with pytest.raises(KeyboardInterrupt):
        Master(sysm).run(2.0)
    assert plant.closed


def test_touchdown_stops_the_run():
    # hover thrust (the plant input's start value): z = 1.05 - t, first event with z <= 0 is t = 1.1
    plant = VacuumPlant(z0=1.05, vz0=-1.0)
    sysm = System(plant, [Probe("a", 0.1, inputs=())], [])
    r = Master(sysm).run(10.0, stops=[touchdown()])
    assert r.stop_reason == "touchdown"
    assert r.time[-1] == pytest.approx(1.1)
    assert r["plant.z"][-1] <= 0


def test_component_stop_request():
    class Stopper(Probe):
        def step(self, t, u):
            if t >= 0.3:
                self.stop_request = "detector"
            return super().step(t, u)

    r = Master(System(VacuumPlant(), [Stopper("s", 0.1, inputs=())], [])).run(5.0)
    assert r.stop_reason == "detector" and r.time[-1] == pytest.approx(0.3)


def test_delayed_p_loop_matches_recurrence_with_python_plant():
    T, K, ref, d = 0.03, 5.0, -0.1, 5
    r = Master(loop(VacuumPlant(10.0, -1.0), T, d * T, K, ref)).run(6.0)
    z, vz = [10.0], [-1.0]
    theta = []
    for k in range(200):
        theta.append(vz[k] / z[k])
        a = K * (ref - theta[max(k - d, 0)])
        z.append(z[k] + T * vz[k] + T * T / 2 * a)
        vz.append(vz[k] + T * a)
    tk, zk = r.at_samples("plant.z", T)
    np.testing.assert_allclose(zk, z[: len(zk)], rtol=0, atol=1e-9)


def test_without_a_touchdown_stop_the_run_goes_below_the_ground():
    plant = VacuumPlant(z0=1.05, vz0=-1.0)
    r = Master(System(plant, [Probe("a", 0.1, inputs=())], [])).run(2.0)
    assert r.stop_reason == "end_time" and r["plant.z"][-1] == pytest.approx(1.05 - 2.0)
