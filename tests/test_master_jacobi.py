"""The Jacobi exchange (``exchange = "jacobi"``) against a Jacobi loop written here by hand.

The reference is the fixed-step algorithm of libcosim / FMPy's simulate_ssp,
written from its definition: every part steps from the communication point
t_k with the values at t_k; the plant's value at t_k is its state after its
step to t_k, a part's value at t_k comes from its firings before k, a link
with delay d reads the source's value at t_k - d (its t = 0 value before d).
The plant is first order, dx/dt = -a x + b u, stepped exactly.
"""

import math

import numpy as np
import pytest

from pyco.components.base import Component
from pyco.master import Connection, Master, System

A, B, X0, H = 0.7, 2.0, 1.0, 0.01  # plant; base step (the tick)
KP, REF = 0.8, 3.0


class FirstOrder:
    inputs = ("u",)
    outputs = ("x",)
    units = {"x": "1", "u": "1"}

    def start_value(self, name):
        return 0.0

    def start(self, t0):
        self.x, self.u = X0, 0.0

    def set_inputs(self, u, t):
        self.u = u[0]

    def do_step(self, t, h):
        e = math.exp(-A * h)
        self.x = self.x * e + (1 - e) * B / A * self.u

    def get_outputs(self, t):
        return [self.x]

    def close(self):
        pass


class Sampler(Component):
    inputs, outputs = ("y",), ("ys",)

    def step(self, t, u):
        return (u[0],)


class PControl(Component):
    inputs, outputs = ("ys",), ("u",)

    def step(self, t, u):
        return (KP * (REF - u[0]),)


def run_master(delay_ticks: int, exchange: str, steps: int):
    period = 2 * H
    system = System(
        FirstOrder(),
        [Sampler("s", period), PControl("c", period)],
        [
            Connection("s.y", "plant.x"),
            Connection("c.ys", "s.ys", delay_ticks * H),
            Connection("plant.u", "c.u"),
        ],
        ticks_per_second=round(1 / H),
    )
    r = Master(system).run(steps * H, exchange=exchange)
    assert r.stop_reason == "end_time"
    return r


def hand_jacobi(delay_ticks: int, steps: int):
    """The reference loop: rows (x, ys, u) at every communication point."""
    e = math.exp(-A * H)
    x, ys, uc = X0, 0.0, 0.0
    ys_history = []  # the sampler's value at each communication point
    rows = []
    for k in range(steps + 1):
        ys_history.append(ys)
        rows.append((x, ys, uc))
        if k == steps:
            break
        u_plant = uc  # the plant steps from t_k with the controller's value at t_k
        if k % 2 == 0:  # both parts fire every two ticks, from the values at t_k
            seen = ys_history[max(k - delay_ticks, 0)]
            ys, uc = x, KP * (REF - seen)
        x = x * e + (1 - e) * B / A * u_plant
    return np.array(rows)


@pytest.mark.parametrize("delay_ticks", [0, 3])
def test_jacobi_matches_a_hand_written_jacobi_loop(delay_ticks):
    steps = 400
    r = run_master(delay_ticks, "jacobi", steps)
    ref = hand_jacobi(delay_ticks, steps)
    np.testing.assert_array_equal(r.ticks, np.arange(steps + 1))
    got = np.column_stack([r["plant.x"], r["s.ys"], r["c.u"]])
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-13)
    assert r.metadata["exchange"] == "jacobi"


def test_jacobi_differs_from_the_event_driven_exchange():
    # in the pyco exchange the chain sampler -> controller -> plant delivers within the tick
    j = run_master(0, "jacobi", 200)
    p = run_master(0, "pyco", 200)
    assert abs(j["plant.x"][-1] - p["plant.x"][-1]) > 1e-3


def test_a_scenario_selects_the_exchange():
    from pyco import scenario as sc

    raw = {
        "run": {"end_time": 0.3, "exchange": "jacobi"},
        "observer": {"period": 0.03},
        "controller": {"gain": 5.0, "theta_ref": -0.1},
    }
    r = sc.run(sc.from_dict(raw))
    assert r.metadata["exchange"] == "jacobi" and len(r) == 31  # every tick of 1/100 s
    with pytest.raises(Exception, match=r"\[run\] exchange: got 'gauss'"):
        sc.from_dict({**raw, "run": {"end_time": 0.3, "exchange": "gauss"}})
