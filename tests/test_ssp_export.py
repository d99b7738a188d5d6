"""``pyco export``: the closed loop as an SSP 1.0 archive, run by libcosim and FMPy.

- the archive: one ``.ssp`` with ``SystemStructure.ssd`` and the FMUs under ``resources/``;
  components and connectors named as pyco names its parts and signals; the scenario's
  values as parameter bindings; the base step in libcosim's ``FixedStepAlgorithm``
  annotation; the SSD valid against the SSP 1.0.1 schema (the Modelica Association's XSD,
  vendored in tests/data/ssp-1.0.1 under its BSD license); every FMU valid with FMPy and
  carrying Linux and Windows binaries;
- libcosim (``CosimExecution.from_ssp_file``, at the SSD's base step) against ``pyco run``:
  the detection height of ``fixed_gain_landing`` within 2 %, the hover gain of
  ``hover_adaptive`` after 60 s within 5 %;
- FMPy's ``simulate_ssp`` against libcosim: FMPy 0.3.32 sets every connected input to 0
  before its first step (libcosim passes the outputs of the initialization on); given that
  same start (an override of libcosim's first step), the plant's z agrees to 1e-6 m;
- the export with ``--timing jacobi`` in libcosim equals the Jacobi exchange written in the test
  from its definition with pyco's Python parts and the plant FMU, to 1e-9 m;
- bad input: one line, exit 2, nothing written.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import run_pyco_captured

from pyco import scenario
from pyco.export.inspect import validate_fmus
from pyco.export.ssp import NS, PYCO_TIMING_MAX_STEP, fmpy_parameters
from pyco.paths import scenario_path

XSD = Path(__file__).with_name("data") / "ssp-1.0.1"


def _export_here(tmp, name, *overrides, timing="pyco", base_step=None):
    """The export by the library call (in-process: cheaper than the command)."""
    from pyco.export.ssp import export_ssp

    return export_ssp(scenario.load(scenario_path(name), list(overrides)), tmp, timing, base_step).path


def _base_step(ssp) -> float:
    algo = _ssd(ssp).find(
        "ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS
    )
    return float(algo.get("baseStepSize"))


def _export(tmp, name, *overrides, timing="pyco"):
    """The export by the command ``pyco export`` (in this process)."""
    args = ["export", name, "--out", tmp, "--timing", timing]
    for o in overrides:
        args += ["--set", o]
    proc = run_pyco_captured(*args)
    assert proc.returncode == 0, proc.stderr
    path = Path(tmp) / f"{name}.ssp"
    assert proc.stdout.strip().startswith(f"wrote {path}")
    return path


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp")
    return {name: _export(out, name) for name in ("fixed_gain_landing", "hover_adaptive", "edge_landing")}


def _ssd(path):
    with zipfile.ZipFile(path) as zf:
        return ET.fromstring(zf.read("SystemStructure.ssd"))


def _components(root):
    return {c.get("name"): c for c in root.iter(f"{{{NS['ssd']}}}Component")}


def _bindings(component):
    out = {}
    for p in component.iter(f"{{{NS['ssv']}}}Parameter"):
        (value,) = list(p)
        out[p.get("name")] = value.get("value")
    return out


@pytest.mark.parametrize(
    "name, parts",
    [
        ("fixed_gain_landing", {"observer", "controller", "cov", "detector", "envelope"}),
        ("hover_adaptive", {"observer", "controller", "cov", "adaptive", "supervisor", "gain_estimator", "envelope"}),
    ],
)
def test_the_archive_names_components_connectors_and_values_as_pyco_does(exported, tmp_path, name, parts):
    path = exported[name]
    names = zipfile.ZipFile(path).namelist()
    assert "SystemStructure.ssd" in names
    fmus = [n for n in names if n.endswith(".fmu")]
    assert fmus and all(n.startswith("resources/") for n in fmus)
    zipfile.ZipFile(path).extractall(tmp_path)
    problems = validate_fmus([tmp_path / n for n in fmus])
    assert all(not p for p in problems.values()), problems
    for n in fmus:
        inner = zipfile.ZipFile(tmp_path / n).namelist()
        assert any(e.startswith("binaries/linux64/") for e in inner), n
        assert any(e.startswith("binaries/win64/") for e in inner), n

    root = _ssd(path)
    comps = _components(root)
    assert set(comps) == {"plant"} | parts
    scn = scenario.load(scenario_path(name))
    system = scenario.build(scn)
    # one SSP connection per pyco connection, between connectors named as the signals
    connections = {
        (f"{c.get('endElement')}.{c.get('endConnector')}", f"{c.get('startElement')}.{c.get('startConnector')}")
        for c in root.iter(f"{{{NS['ssd']}}}Connection")
    }
    assert connections == {(c.target, c.source) for c in system.connections}
    for comp in system.components:
        declared = {c.get("name") for c in comps[comp.name].iter(f"{{{NS['ssd']}}}Connector")}
        assert set(comp.outputs) <= declared
    # the scenario's values
    assert _bindings(comps["plant"]) == {k: f"{float(v):g}" for k, v in scn.plant.parameters.items()}
    obs = _bindings(comps["observer"])
    assert float(obs["period"]) == scn.observer.period and float(obs["noise_std"]) == scn.observer.noise_std
    cov = _bindings(comps["cov"])
    assert int(cov["window"]) == scn.covariance.window and cov["method"] == "0"  # aligned
    ctrl = _bindings(comps["controller"])
    # pyco timing: the delay less the one base step of a Jacobi importer; by default the base
    # step is the tick (10 ms) divided until it is at most PYCO_TIMING_MAX_STEP
    assert float(ctrl["theta_delay"]) == pytest.approx(scn.observer.delay - PYCO_TIMING_MAX_STEP, abs=1e-15)
    if "adaptive" not in parts:
        assert float(ctrl["gain"]) == scn.controller.gain  # the unconnected input's value
    else:
        assert float(_bindings(comps["adaptive"])["gain0"]) == scn.controller.gain
    algo = root.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert system.ticks_per_second == 100 and float(algo.get("baseStepSize")) == PYCO_TIMING_MAX_STEP


def test_jacobi_timing_keeps_the_scenario_delays(tmp_path):
    path = _export_here(tmp_path, "fixed_gain_landing", timing="jacobi")
    comps = _components(_ssd(path))
    assert float(_bindings(comps["controller"])["theta_delay"]) == 0.15
    assert float(_bindings(comps["cov"])["thrust_delay"]) == 0.03


def test_the_ssd_is_valid_ssp_1_0(exported):
    from lxml import etree

    ssd_schema = etree.XMLSchema(etree.parse(str(XSD / "SystemStructureDescription.xsd")))
    ssv_schema = etree.XMLSchema(etree.parse(str(XSD / "SystemStructureParameterValues.xsd")))
    for path in exported.values():
        with zipfile.ZipFile(path) as zf:
            doc = etree.fromstring(zf.read("SystemStructure.ssd"))
        assert ssd_schema.validate(doc), ssd_schema.error_log
        sets = doc.findall(".//ssv:ParameterSet", NS)
        assert sets
        for s in sets:  # the inline parameter sets against their own schema
            assert ssv_schema.validate(etree.ElementTree(s)), ssv_schema.error_log


# ---------------------------------------------------------------------- other masters
def _libcosim(ssp, steps, signals, zero_start=False):
    """Step the SSP in libcosim (the SSD's base step); the signals after each step.
    ``zero_start``: every connected input 0 during the first step, as FMPy starts."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssp))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    man = CosimManipulator.create_override()
    ex.add_manipulator(man)
    refs: dict[int, dict[str, int]] = {}

    def ref(comp, var):
        si = ex.slave_index_from_instance_name(comp)
        if si not in refs:
            refs[si] = {v.name.decode(): v.reference for v in ex.slave_variables(si)}
        return si, refs[si][var]

    idx = [ref(*s.split(".")) for s in signals]
    zeroed = []
    if zero_start:
        for c in _ssd(ssp).iter(f"{{{NS['ssd']}}}Connection"):
            zeroed.append(ref(c.get("endElement"), c.get("endConnector")))
        for si, vr in zeroed:
            man.slave_real_values(si, [vr], [0.0])
    rows = []
    for k in range(steps):
        assert ex.step(), ex.status()
        if k == 0:
            for si, vr in zeroed:
                man.reset_variables(si, CosimVariableType.REAL, [vr])
        rows.append([obs.last_real_values(si, [vr])[0] for si, vr in idx])
    return np.array(rows)


def test_libcosim_detects_the_oscillation_within_2_percent_of_pyco(exported):
    """The default export (the command, as a user runs it): libcosim at the SSD's base step (the
    10 ms tick divided to PYCO_TIMING_MAX_STEP) detects within 2 % of pyco run. A Jacobi master applies each
    thrust one base step after pyco does; at 10 ms that moves the detection height by 5 %
    (the next test)."""
    ssp = exported["fixed_gain_landing"]
    summary = scenario.run(scenario.load(scenario_path("fixed_gain_landing"))).summary()
    base = _base_step(ssp)
    assert base == PYCO_TIMING_MAX_STEP
    height = _libcosim_detection_height(ssp, base, summary["detection_time"] + 1.0)
    print(f"detection height: pyco {summary['detection_height']:.4f} m, libcosim {height:.4f} m")
    assert height == pytest.approx(summary["detection_height"], rel=0.02)


def _libcosim_detection_height(ssp, base, end):
    rows = _libcosim(ssp, int(round(end / base)), ["detector.detected", "detector.detection_height"])
    k = int(np.argmax(rows[:, 0] > 0.5))
    assert rows[k, 0] == 1.0
    return rows[k, 1]


def test_the_detection_height_difference_by_base_step_and_timing(tmp_path):
    """The numbers of docs/ssp.md's semantics: libcosim's detection height of fixed_gain_landing
    against pyco run's, at base steps 10 ms and 1 ms, with the pyco and the jacobi timing.
    The mechanism, asserted: the pyco timing's difference is the one base step of the zero-delay
    links, so it shrinks with the base step; the jacobi timing also lengthens every sampled
    link by a period, so it differs more than the pyco timing at either base step."""
    diff = {}
    for tps in (100, 1000):
        ov = f"run.ticks_per_second={tps}"
        summary = scenario.run(scenario.load(scenario_path("fixed_gain_landing"), [ov])).summary()
        for timing in ("pyco", "jacobi"):
            out = tmp_path / f"{tps}-{timing}"
            out.mkdir()
            ssp = _export_here(out, "fixed_gain_landing", ov, timing=timing, base_step=1.0 / tps)
            height = _libcosim_detection_height(ssp, 1.0 / tps, summary["detection_time"] * 1.6 + 1.0)
            diff[tps, timing] = height / summary["detection_height"] - 1.0
            print(
                f"base step {1000 / tps:g} ms, --timing {timing}: detection height libcosim {height:.4f} m, "
                f"pyco run {summary['detection_height']:.4f} m ({100 * diff[tps, timing]:+.1f} %)"
            )
    assert 0 < diff[1000, "pyco"] < diff[100, "pyco"]
    assert diff[100, "jacobi"] > diff[100, "pyco"] and diff[1000, "jacobi"] > diff[1000, "pyco"]


def test_libcosim_hover_gain_after_60_s_within_5_percent_of_pyco(exported):
    result = scenario.run(scenario.load(scenario_path("hover_adaptive")))
    assert result.time[-1] > 60.0  # the hover converges later: the gain at 60 s is pyco's
    pyco_gain = result["gain"][np.searchsorted(result.time, 60.0)]
    ssp = exported["hover_adaptive"]
    rows = _libcosim(ssp, int(round(60.0 / _base_step(ssp))), ["adaptive.gain"])
    print(f"gain after 60 s: pyco {pyco_gain:.3f}, libcosim {rows[-1, 0]:.3f}")
    assert rows[-1, 0] == pytest.approx(pyco_gain, rel=0.05)


@pytest.mark.parametrize("name", ["fixed_gain_landing", "hover_adaptive", "edge_landing"])
def test_fmpy_simulate_ssp_equals_libcosim_from_the_same_start(tmp_path, name):
    from fmpy.ssp.simulation import simulate_ssp

    # the two importers on the same archive, at the scenario's tick (10 ms: FMPy's loop is slow)
    ssp, steps = _export_here(tmp_path, name, base_step=0.01), 1000
    res = simulate_ssp(str(ssp), stop_time=steps * 0.01, step_size=0.01, parameter_set=fmpy_parameters(ssp))
    z_fmpy = res["plant.z"][:steps]  # each row: the values after the step from its time
    z_zero = _libcosim(ssp, steps, ["plant.z"], zero_start=True)[:, 0]
    z_init = _libcosim(ssp, steps, ["plant.z"])[:, 0]
    same, start = np.max(np.abs(z_fmpy - z_zero)), np.max(np.abs(z_fmpy - z_init))
    print(f"{name}: FMPy vs libcosim from FMPy's start {same:.2e} m; from libcosim's own start {start:.2e} m")
    assert same < 1e-6
    assert start > 1e-4  # FMPy's zero start is a real difference, not rounding


# ---------------------------------------------------------------------- bad input
def _assert_one_line(proc, pattern):
    import re

    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pyco: error: "), proc.stderr
    assert re.search(pattern, lines[0]), lines[0]


def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, pyco_here):
    out = tmp_path / "out"
    _assert_one_line(pyco_here("export", "no_such_scenario", "--out", out), "no_such_scenario")
    _assert_one_line(
        pyco_here("export", "camera_hover_adaptive", "--out", out),
        r'\[observer\] kind: got "camera", expected "ideal"',
    )
    assert not out.exists()
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    _assert_one_line(pyco_here("export", "fixed_gain_landing", "--out", blocker / "sub"), "is a file, not a folder")
    assert blocker.read_text() == "not a folder"


# ---------------------------------------------------------------------- the Jacobi definition
def _jacobi_reference(scn, steps, system=False):
    """The scenario under the Jacobi exchange, written here from its definition with pyco's Python
    parts and the plant FMU: every part and the plant step from the same communication point t_n
    with the inputs of t_n; a part that fires at t_n makes its outputs visible at t_n + h; a link
    with delay d reads its source's communication-point value at t_n - d (at 0 before that).
    Returns the plant's z after each step (and, with ``system``, the system that ran)."""
    built = scenario.build(scn)
    plant, N = built.plant, built.ticks_per_second
    h = 1.0 / N
    history: dict[str, list[float]] = {}  # signal -> its value at every communication point
    plant.start(0.0)
    for name, v in zip(plant.outputs, plant.get_outputs(0.0), strict=True):
        history[f"plant.{name}"] = [v]
    for c in built.components:
        c.reset()
        for name, v in zip(c.outputs, c.initial_outputs(), strict=True):
            history[f"{c.name}.{name}"] = [v]
    feeds = {con.target: (con.source, int(round(con.delay * N))) for con in built.connections}

    def value(target, n):
        if target in built.input_constants:
            return built.input_constants[target]
        source, d = feeds[target]
        return history[source][max(n - d, 0)]

    z = []
    for n in range(steps):
        plant.set_inputs([value(f"plant.{i}", n) if f"plant.{i}" in feeds else 0.0 for i in plant.inputs], n * h)
        new = {}
        for c in built.components:
            ticks = int(round(c.period * N))
            if n % ticks == 0:
                new[c.name] = c.step(n * h, [value(f"{c.name}.{i}", n) for i in c.inputs])
        plant.do_step(n * h, h)
        for name, v in zip(plant.outputs, plant.get_outputs((n + 1) * h), strict=True):
            history[f"plant.{name}"].append(v)
        for c in built.components:
            outs = new.get(c.name, [history[f"{c.name}.{o}"][-1] for o in c.outputs])
            for name, v in zip(c.outputs, outs, strict=True):
                history[f"{c.name}.{name}"].append(v)
        z.append(history["plant.z"][-1])
    plant.close()
    return (np.array(z), built) if system else np.array(z)


@pytest.mark.parametrize("name", ["fixed_gain_landing", "hover_adaptive"])
def test_libcosim_runs_the_jacobi_definition_of_the_python_parts(tmp_path, name):
    """The export with --timing jacobi in libcosim equals the Jacobi exchange written in this test
    with pyco's Python parts (not pyco's master: its jacobi mode comes with the master's rewrite)."""
    ssp = _export_here(tmp_path, name, timing="jacobi")
    steps = 1000
    z_ref = _jacobi_reference(scenario.load(scenario_path(name)), steps)
    z_lc = _libcosim(ssp, steps, ["plant.z"])[:, 0]
    err = np.max(np.abs(z_lc - z_ref))
    print(f"{name}: libcosim vs the Jacobi definition with the Python parts, max |dz| = {err:.2e} m")
    assert err < 1e-9


def test_an_importer_reads_the_runaway_stop_from_the_envelope_outputs(tmp_path):
    """An SSP has no stop reason: the envelope FMU latches runaway = 1 with its cause and time.
    hover_adaptive with a 2 cm envelope above its start height runs away by height; under the
    Jacobi exchange libcosim's envelope.runaway_time and cause are the Python envelope's stop."""
    ov = ["envelope.height_factor=1.0", "envelope.height_margin=0.02"]
    scn = scenario.load(scenario_path("hover_adaptive"), ov)
    steps = 2000
    _, built = _jacobi_reference(scn, steps, system=True)
    (env,) = [c for c in built.components if c.name == "envelope"]
    assert env.stop_request == "runaway"
    t_stop, _, details = env.events[0]
    ssp = _export_here(tmp_path, "hover_adaptive", *ov, timing="jacobi")
    rows = _libcosim(ssp, steps, ["envelope.runaway", "envelope.cause", "envelope.runaway_time"])
    k = int(np.argmax(rows[:, 0] > 0.5))
    assert rows[k - 1, 0] == 0.0 and np.all(rows[k:, 0] == 1.0)  # latched
    assert rows[k, 2] == pytest.approx(t_stop, abs=1e-12)
    assert (k + 1) * 0.01 == pytest.approx(t_stop + 0.01, abs=1e-9)  # visible one base step later
    assert rows[k, 1] == 1.0 and details["cause"] == "height"  # cause code 1: height
    print(f"runaway: Jacobi definition at {t_stop:.2f} s, libcosim's envelope.runaway_time {rows[k, 2]:.2f} s")


def test_the_base_step_from_the_command_and_a_refused_one(tmp_path, pyco_here):
    """``pyco export --base-step 0.005`` writes that base step (the delays shortened by it, the
    pyco timing); one that does not divide the 10 ms tick is one line, exit 2, nothing written."""
    proc = pyco_here("export", "fixed_gain_landing", "--out", tmp_path / "ok", "--base-step", "0.005")
    assert proc.returncode == 0, proc.stderr
    ssp = tmp_path / "ok" / "fixed_gain_landing.ssp"
    assert _base_step(ssp) == 0.005
    ctrl = _bindings(_components(_ssd(ssp))["controller"])
    assert float(ctrl["theta_delay"]) == pytest.approx(0.15 - 0.005, abs=1e-15)
    bad = pyco_here("export", "fixed_gain_landing", "--out", tmp_path / "bad", "--base-step", "0.007")
    _assert_one_line(bad, r"--base-step: got 0.007 s, expected the scenario's tick 1/100 s divided by a whole number")
    assert not (tmp_path / "bad").exists()
