"""The compiled schedule: readable, checked, and its event table loop equal to the event search loop."""

import numpy as np
import pytest

import pyco.master.schedule as schedule_mod
from pyco import scenario as sc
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
