"""The compiled schedule: readable, checked, and its event table loop equal to the event search loop."""

import numpy as np
import pytest

import pyco.master.schedule as schedule_mod
from pyco import scenario as sc
from pyco.components.base import Component
from pyco.errors import SystemBuildError
from pyco.master import Master
from pyco.paths import scenario_dir


def _run(path, end, monkeypatch=None, table=True):
    scn = sc.load(path, [f"run.end_time={end}", "controller.actuator_delay=0.06"])
    if not table:
        monkeypatch.setattr(schedule_mod, "MAX_TABLE_EVENTS", 0)
    return sc.run(scn)


@pytest.mark.parametrize(
    "name",
    ["robot_hover.toml", "paper/detection_gusts.toml", "paper/edge_landing.toml"],
)
def test_the_event_table_loop_equals_the_event_search_loop(name, monkeypatch):
    # transport delays, an actuator delay (and multi-rate parts in the robot): a transient and a cycle
    path = scenario_dir() / name
    a = _run(path, 6.0)
    b = _run(path, 6.0, monkeypatch, table=False)
    assert len(a) == len(b) > 100 and a.stop_reason == b.stop_reason
    np.testing.assert_array_equal(a.ticks, b.ticks)
    for s in a.signals:
        np.testing.assert_array_equal(a.signals[s], b.signals[s], err_msg=s)
    assert a.events == b.events


def test_the_schedule_reads_as_text_and_is_checked():
    scn = sc.load(scenario_dir() / "paper" / "edge_landing.toml", ["run.end_time=1.0"])
    sch = Master(sc.build(scn)).schedule(1.0)
    text = sch.describe()
    # [observer] delay = 0.15 s at the tick 1/100 s; the plant's thrust from the controller
    assert "fire controller: every 3 ticks" in text and "delay observer.theta_z -> controller.theta: 15 ticks" in text
    assert "plant input thrust <- controller.thrust" in text
    assert sch.table is not None and sch.table.ticks[0] == 0
    sch.fires[0].inputs.append(10**6)  # an input slot that does not exist
    with pytest.raises(SystemBuildError, match="bad period, offset or input slot"):
        sch.check()


def test_an_observer_sees_every_row_and_can_stop_the_run():
    from pyco.master import Observer
    from pyco.master.observers import hooks
    from pyco.recorder import Recorder

    class Enough(Observer):
        def start(self, names, ticks_per_second):
            self.rows, self.n = 0, ticks_per_second

        def sampled(self, tick, values):
            self.rows += 1

        def stepped(self, tick, values):
            return "enough" if tick >= self.n // 2 else None

    scn = sc.load(scenario_dir() / "hover_adaptive.toml", ["run.end_time=2.0"])
    obs = Enough()
    r = Master(sc.build(scn)).run(2.0, observers=[obs])
    assert r.stop_reason == "enough" and r.time[-1] == 0.51  # the first event at or after 0.5 s (T = 0.03 s)
    assert obs.rows == len(r)
    assert hooks([Recorder()], "stepped") == [] and len(hooks([Recorder()], "sampled")) == 1


class _Plant:
    inputs, outputs, units = ("u",), ("y",), {}

    def start(self, t0):
        self.y = 1.0

    def set_inputs(self, u, t):
        pass

    def do_step(self, t, h):
        pass

    def get_outputs(self, t):
        return [self.y]

    def close(self):
        pass


class _Bad(Component):
    """Returns two outputs, then (from t = 0.5 s) ``bad`` instead."""

    inputs, outputs = ("y",), ("a", "b")

    def __init__(self, name, bad):
        super().__init__(name, 0.1)
        self.bad = bad

    def step(self, t, u):
        return self.bad if t >= 0.5 else (u[0], 2.0)


@pytest.mark.parametrize("table", [True, False])
@pytest.mark.parametrize(
    ("bad", "match"),
    [((1.0,), "bad.step returned 1 values for 2 outputs"), ((1.0, float("inf")), "bad.b = inf at t = 0.5 s")],
)
def test_a_wrong_number_of_outputs_or_an_inf_is_an_error_in_both_loops(table, bad, match, monkeypatch):
    from pyco.master import Connection, System

    if not table:
        monkeypatch.setattr(schedule_mod, "MAX_TABLE_EVENTS", 0)
    system = System(_Plant(), [_Bad("bad", bad)], [Connection("bad.y", "plant.y"), Connection("plant.u", "bad.a")])
    assert (Master(system).schedule(1.0).table is not None) == table
    r = Master(system).run(1.0)
    assert r.stop_reason == "error" and r.error["component"] == "bad" and r.error["time"] == pytest.approx(0.5)
    assert match in r.error["message"]
