"""The exported loop on every importer's clock (issue 25): the part FMUs act at the communication
point nearest each of their ticks on libcosim's integer-nanosecond clock and on FMPy's ``t += h``,
so the robot scenarios (a 1/60 s tick, not a whole number of nanoseconds) and the horizontal
scenario run in libcosim, and FMPy's ``simulate_ssp`` of the default export (every input 0
before its first step) gives ``pyco run``'s answer.

References: ``pyco run`` of the same scenario (the detection height, the hover gain, the
convergence), and the tick grid ``offset + k period`` computed here from the importer's clock.
"""

from __future__ import annotations

import numpy as np
import pytest
from part_driver import PartSlave

from pyco import scenario
from pyco.export.parts import part_fmu_path
from pyco.export.ssp import export_ssp, fmpy_parameters
from pyco.paths import scenario_path


def _export(tmp, name, *overrides):
    return export_ssp(scenario.load(scenario_path(name), list(overrides)), tmp)


def _execution(ssp):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssp))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    refs: dict = {}

    def value(name):
        comp, var = name.split(".")
        si = ex.slave_index_from_instance_name(comp)
        if si not in refs:
            refs[si] = {v.name.decode(): v.reference for v in ex.slave_variables(si)}
        return obs.last_real_values(si, [refs[si][var]])[0]

    return ex, value


def _until(ex, t):
    """libcosim to time t (s); False if a step failed (a part refused it)."""
    return ex.simulate_until(int(round(t * 1e9)))


def test_a_robot_scenario_runs_in_libcosim_with_every_step_accepted(tmp_path):
    """robot_hover: a 1/60 s tick, which no whole number of nanoseconds divides (before issue 25
    every part refused libcosim's 68th step); 40 s, every step accepted, the hover inside its
    envelope."""
    done = _export(tmp_path, "robot_hover", "run.end_time=40.0")
    ex, value = _execution(done.path)
    assert _until(ex, 40.0), ex.status()
    assert ex.status().current_time == int(round(40.0 / done.base_step)) * int(round(done.base_step * 1e9))
    assert value("envelope.runaway") == 0.0
    assert value("plant.z") == pytest.approx(3.5, abs=0.5)  # the scenario's hover height


def test_the_horizontal_scenario_runs_in_libcosim_and_converges_as_pyco_does(tmp_path):
    """paper/horizontal_hover: pyco stops at the supervisor's convergence; libcosim's latched
    supervisor.converged turns 1 within 0.5 s of that time, every step accepted up to there, the
    adaptive gain within 3 % of pyco's (the issue's bound for the detection height)."""
    summary = scenario.run(scenario.load(scenario_path("paper/horizontal_hover"))).summary()
    t_conv = summary["converged_time"]
    done = _export(tmp_path, "paper/horizontal_hover")
    ex, value = _execution(done.path)
    assert _until(ex, t_conv - 0.5)
    assert value("supervisor.converged") == 0.0
    assert _until(ex, t_conv + 0.5)
    assert value("supervisor.converged") == 1.0
    gain = value("adaptive.gain")
    print(f"horizontal_hover: converged gain pyco {summary['converged_gain']:.3f}, libcosim {gain:.3f}")
    assert gain == pytest.approx(summary["converged_gain"], rel=0.03)


def _fmpy(done, stop_time):
    from fmpy.ssp.simulation import simulate_ssp

    return simulate_ssp(
        str(done.path), stop_time=stop_time, step_size=done.base_step, parameter_set=fmpy_parameters(done.path)
    )


def test_fmpy_detects_within_2_percent_of_pyco(tmp_path):
    """FMPy's simulate_ssp of the default export of fixed_gain_landing: every input 0 before the
    first step; the observer's and the envelope's first sample are the plant's initial outputs
    (parameters of the export), so it detects within 2 % of pyco run (before: +10.9 %)."""
    summary = scenario.run(scenario.load(scenario_path("fixed_gain_landing"))).summary()
    done = _export(tmp_path, "fixed_gain_landing")
    r = _fmpy(done, summary["detection_time"] + 1.0)
    k = int(np.argmax(r["detector.detected"] > 0.5))
    height = r["detector.detection_height"][k]
    print(f"fixed_gain_landing: detection height pyco {summary['detection_height']:.4f} m, FMPy {height:.4f} m")
    assert r["detector.detected"][k] == 1.0
    assert height == pytest.approx(summary["detection_height"], rel=0.02)
    assert r["envelope.runaway"].max() == 0.0
    assert r["envelope.z_start"][-1] == 10.0  # the scenario's z0, not FMPy's 0


def test_fmpy_hover_gain_after_60_s_within_5_percent_and_no_runaway(tmp_path):
    """hover_adaptive in FMPy: no runaway flag (before: the envelope's first sample z = 0 gave a
    10 m limit and a runaway after 0.45 s), the gain after 60 s within 5 % of pyco's. At base step
    5 ms (FMPy's Python loop takes over two minutes for the 120000 steps of the default 0.5 ms;
    the hover gain hardly depends on the base step, docs/ssp.md)."""
    from pyco.export.ssp import export_ssp

    scn = scenario.load(scenario_path("hover_adaptive"), ["run.end_time=60.0"])
    gain = scenario.run(scn).summary()["final_gain"]
    done = export_ssp(scn, tmp_path, base_step=0.005)
    r = _fmpy(done, 60.0)
    print(f"hover_adaptive: gain after 60 s pyco {gain:.3f}, FMPy {r['adaptive.gain'][-1]:.3f}")
    assert r["envelope.runaway"].max() == 0.0
    assert r["adaptive.gain"][-1] == pytest.approx(gain, rel=0.05)


# ---------------------------------------------------------------------- the part on a clock
def _stamps(part, clock, h, theta=0.1):
    """Step the controller at the communication points ``clock`` (each step h); its stamp after
    each step."""
    out = []
    for t in clock:
        part.slave.setReal([part.vars["theta"].valueReference], [theta])
        part.slave.doStep(currentCommunicationPoint=float(t), communicationStepSize=h)
        out.append(part.get(["stamp"])[0])
    return np.array(out)


def _nearest_ticks(clock, h, period, start=0.0):
    """The tick each communication point has fired last by the rule of docs/ssp.md: tick k fires
    at the first point at or after start + k period - h / 2."""
    k = np.floor((clock - start + h / 2) / period)
    return start + k * period


def test_a_part_acts_at_the_point_nearest_each_tick_on_an_integer_nanosecond_clock():
    """libcosim's clock: whole nanoseconds. A 1/60 s period at 462963 ns (1/60 s is 36 such steps
    plus 4/3 ns): every step accepted; the part acts at the communication point nearest each
    tick (the stamp is the tick's time), 60 s of steps."""
    period, h_ns = 1.0 / 60.0, 462963
    h = h_ns / 1e9
    clock = np.arange(int(60.0 / h)) * h_ns / 1e9
    part = PartSlave(part_fmu_path("DivergenceController"), {"period": period, "mass": 1.0})
    try:
        stamps = _stamps(part, clock, h)
    finally:
        part.close()
    assert part.log == []
    np.testing.assert_allclose(stamps, _nearest_ticks(clock, h, period), rtol=0, atol=1e-12)
    # the distance from each tick to the point it fired at (the export prints this bound)
    fired = clock[np.flatnonzero(np.diff(stamps, prepend=-1.0) > 0)]
    ticks = np.unique(stamps)
    # tick k fires at step 36 k, which is k (36 h - T) = k 4/3 ns after it: 4.8 us at the last
    assert np.max(np.abs(fired - ticks)) == pytest.approx((len(ticks) - 1) * (36 * h - period), rel=1e-6)


def test_a_part_accepts_an_accumulating_clock_at_the_time_of_a_billion_steps():
    """FMPy's clock, t += h: at t = 1e6 s (10^9 steps of 1 ms) each addition rounds by up to
    6e-11 s; before issue 25 the part compared t with start + n h within 1e-9 relative and
    refused such a master after 48.8 million steps. Here the part started at 1e6 s steps 20000
    times on t += h, every step accepted, firing at each tick of its 10 ms period."""
    start, h, period = 1e6, 0.001, 0.01
    clock = np.empty(20000)
    clock[0] = start
    clock[1:] = h
    clock = np.add.accumulate(clock)
    assert np.max(np.abs(clock - (start + np.arange(20000) * h))) > 1e-11  # it does accumulate
    part = PartSlave(part_fmu_path("DivergenceController"), {"period": period, "mass": 1.0}, start_time=start)
    try:
        stamps = _stamps(part, clock, h)
    finally:
        part.close()
    assert part.log == []
    np.testing.assert_allclose(stamps, _nearest_ticks(clock, h, period, start), rtol=0, atol=1e-9)
    assert len(np.unique(stamps)) == 2000


def test_a_step_that_fits_no_whole_number_beyond_a_nanosecond_per_step_is_refused():
    """The fit: the period a whole number j of steps within j ns. 1/60 s at 462963 ns (36 steps:
    4/3 ns over) and at 462962 ns (34.7 ns short, within 36 ns) is accepted; at 462900 ns (2.3 us
    short) refused with its message."""
    from fmpy.fmi1 import FMICallException

    for h_ns, ok in ((462963, True), (462962, True), (462900, False)):
        part = PartSlave(part_fmu_path("DivergenceController"), {"period": 1.0 / 60.0, "mass": 1.0})
        try:
            part.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=h_ns / 1e9)
            accepted = True
        except FMICallException:
            accepted = False
        finally:
            part.close()
        assert accepted == ok, (h_ns, part.log)
        if not ok:
            assert any("does not divide the period" in m for m in part.log)


# ---------------------------------------------------------------------- units
def _shipped_ideal_scenarios():
    root = scenario_path("fixed_gain_landing").parent
    names = sorted(p.relative_to(root).with_suffix("").as_posix() for p in root.glob("**/*.toml"))
    return [n for n in names if "calibrations" not in n and scenario.load(scenario_path(n)).observer.kind == "ideal"]


def test_every_connection_of_every_exported_scenario_carries_one_unit(tmp_path):
    """Every shipped scenario with the ideal observer: both connectors of each connection name the
    same unit, each connector's unit is its FMU variable's (or that declares none: a part serving
    both loops, whose unit is the loop's), and every unit named is defined in ssd:Units with its
    SI base units (issue 25: controller.thrust [N] fed cov.thrust [no unit], cov.cov [no unit]
    fed detector.cov [N/s], the robot's adaptive.gain [m/s] fed controller.gain [m])."""
    import io
    import xml.etree.ElementTree as ET
    import zipfile

    from fmpy import read_model_description

    from pyco.export.description import si_base_units
    from pyco.export.ssp import NS

    names = _shipped_ideal_scenarios()
    assert {"robot_hover", "paper/horizontal_hover", "fixed_gain_landing"} <= set(names)
    checked = 0
    for name in names:
        done = _export(tmp_path, name)
        with zipfile.ZipFile(done.path) as z:
            root = ET.fromstring(z.read("SystemStructure.ssd"))
            connector, declared = {}, {}
            for comp in root.iter(f"{{{NS['ssd']}}}Component"):
                md = read_model_description(io.BytesIO(z.read(comp.get("source"))))
                fmu_units = {v.name: v.unit or "" for v in md.modelVariables}
                for c in comp.iter(f"{{{NS['ssd']}}}Connector"):
                    key = (comp.get("name"), c.get("name"))
                    connector[key] = c.find("ssc:Real", NS).get("unit", "")
                    declared[key] = fmu_units[c.get("name")]
            defined = {
                u.get("name"): {k: int(v) for k, v in u.find("ssc:BaseUnit", NS).attrib.items()}
                for u in root.iterfind("ssd:Units/ssc:Unit", NS)
            }
        for key, unit in connector.items():
            assert declared[key] in ("", unit), (name, key, declared[key], unit)
            if unit:
                assert defined[unit] == si_base_units(unit)[0], (name, unit)
        for c in root.iter(f"{{{NS['ssd']}}}Connection"):
            a = connector[(c.get("startElement"), c.get("startConnector"))]
            b = connector[(c.get("endElement"), c.get("endConnector"))]
            assert a == b, (name, c.attrib, a, b)
            checked += 1
    assert checked > 150
