"""The part FMUs against the plant FMUs' standard (issue 25): the call trace only when its log
category is asked for, a DefaultExperiment a tool can run with its defaults, declared bounds equal
to the accepted ones, no leak on a refused and retried doStep, no overflow for a tiny step.
References: the FMI 2.0 standard's rules and the counts of the importer's memory callbacks."""

from __future__ import annotations

import ctypes
import math
import shutil

import fmpy
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from part_driver import PartSlave

from pyco.export.parts import PARTS, part_fmu_path

_LIBC = ctypes.CDLL(None)
_LIBC.calloc.restype = ctypes.c_void_p
_LIBC.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_LIBC.free.argtypes = [ctypes.c_void_p]


class _Instance:
    """A part FMU instantiated with counting memory callbacks (not initialized)."""

    def __init__(self, model):
        path = part_fmu_path(model)
        self.md = read_model_description(str(path))
        self.dir = fmpy.extract(str(path))
        self.log: list[str] = []
        self.live: set[int] = set()

        def allocate(n, size):
            p = _LIBC.calloc(n, size)
            self.live.add(p)
            return p

        def release(p):
            if p:
                self.live.discard(p)
                _LIBC.free(p)

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: self.log.append(msg.decode()))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(allocate)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(release)
        self._cb = cb
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="part",
        )
        self.slave.instantiate(callbacks=cb)
        self.vars = {v.name: v for v in self.md.modelVariables}

    def free(self):
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def test_logging_on_alone_traces_no_call_logcalls_does():
    part = PartSlave(part_fmu_path("DivergenceController"), {"period": 0.03, "mass": 1.0})
    try:
        part.slave.setDebugLogging(True, [])
        for _ in range(30):
            part.step(0.01, theta=0.1)
        assert part.log == []
        part.slave.setDebugLogging(True, ["logCalls"])
        part.step(0.01, theta=0.1)
        assert any("fmi2DoStep" in m for m in part.log)
    finally:
        part.close()


@pytest.mark.parametrize("model", list(PARTS))
def test_the_default_experiment_runs_with_the_default_parameters(model):
    """What `fmusim simulate` does with its defaults: the DefaultExperiment's step from its start
    to its stop time, every input at its start value."""
    md = read_model_description(str(part_fmu_path(model)))
    e = md.defaultExperiment
    part = PartSlave(part_fmu_path(model), {}, start_time=float(e.startTime))
    try:
        h = float(e.stepSize)
        for _ in range(int(round((float(e.stopTime) - float(e.startTime)) / h))):
            part.step(h)
        assert part.log == []
    finally:
        part.close()


def test_declared_bounds_are_the_accepted_ones():
    """Every Real parameter with a declared min or max: the bound itself is accepted, the next
    double beyond it refused (an excluded minimum, > 0, is declared as the smallest normal double,
    issue 25: eight parameters declared min="0" and refused 0)."""
    checked = 0
    for model in PARTS:
        inst = _Instance(model)
        try:
            for v in inst.md.modelVariables:
                if v.causality != "parameter" or v.type != "Real":
                    continue
                for bound, beyond in ((v.min, -math.inf), (v.max, math.inf)):
                    if bound is None:
                        continue
                    x = float(bound)
                    inst.slave.setReal([v.valueReference], [x])  # accepted
                    with pytest.raises(FMICallException):
                        inst.slave.setReal([v.valueReference], [math.nextafter(x, beyond)])
                    checked += 1
                inst.slave.setReal([v.valueReference], [float(v.start)])
        finally:
            inst.free()
    assert checked > 100


def test_a_refused_first_step_retried_leaks_nothing_and_a_tiny_step_is_refused():
    """A controller with a delayed input: a first doStep refused after its delay line was made
    (the communication point is not the start time), retried 3 times, then accepted; every
    allocation is freed with the instance (counted through the importer's callbacks). A step of
    1e-300 s is refused with a message, not cast to an integer (undefined behaviour)."""
    inst = _Instance("DivergenceController")
    vr = {n: inst.vars[n].valueReference for n in ("period", "mass", "theta_delay")}
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.setReal([vr["period"], vr["mass"], vr["theta_delay"]], [0.03, 1.0, 0.15])
    inst.slave.enterInitializationMode()
    inst.slave.exitInitializationMode()
    for _ in range(3):
        with pytest.raises(FMICallException):
            inst.slave.doStep(currentCommunicationPoint=0.5, communicationStepSize=0.01)
    with pytest.raises(FMICallException):
        inst.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-300)
    assert any("is too small for the period" in m for m in inst.log)
    inst.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    inst.slave.terminate()
    before = len(inst.live)
    inst.free()
    assert before > 0 and inst.live == set(), f"{len(inst.live)} allocations outstanding"


def test_fmus_readme_lists_every_fmu_the_build_makes():
    """fmus/README.md names every FMU of the build's own lists: each part of PARTS and each
    exported plant model (the Modelica library's), FMI 2 and 3 (issue 25: two parts were missing)."""
    from pathlib import Path

    from pyco.export.modelica import load_library

    root = Path(__file__).resolve().parent.parent
    text = (root / "fmus" / "README.md").read_text(encoding="utf-8")
    names = [f"parts/{m}.fmu" for m in PARTS]
    plants = [name.split(".")[-1] for name in load_library(root / "modelica").exported_models()]
    assert plants
    names += [f"fmi{v}/{m}.fmu" for v in (2, 3) for m in plants]
    missing = [n for n in names if f"`{n}`" not in text]
    assert missing == []


@pytest.mark.parametrize("model", ["CovarianceMonitor", "IdealObserver", "Supervisor"])
def test_an_fmu_state_restores_the_run_and_travels_to_another_instance(model):
    """Get a state after 40 steps, run 60 more; set the state and run the 60 again: the same
    outputs to the bit; the serialized state deserialized in a second instance runs them too.
    A state of another part is refused (its token)."""
    md = read_model_description(str(part_fmu_path(model)))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    params = {f"{inputs[0]}_delay": 0.06} if inputs else {}
    if model == "IdealObserver":
        params.update(noise_std=0.01, seed=7.0)

    def run(part, n0, n):
        rows = []
        for k in range(n0, n0 + n):
            values = {name: 1.0 + 0.1 * math.sin(0.3 * k + j) for j, name in enumerate(inputs)}
            part.step(0.01, **values)
            rows.append(part.get(outputs))
        return rows

    a = PartSlave(part_fmu_path(model), params)
    b = PartSlave(part_fmu_path(model), params, name="second")
    other = PartSlave(part_fmu_path("LowPassFilter"), {})
    try:
        run(a, 0, 40)
        state = a.slave.getFMUstate()
        first = run(a, 40, 60)
        a.slave.setFMUstate(state)
        a.n = 40
        assert run(a, 40, 60) == first
        data = a.slave.serializeFMUstate(state)
        moved = b.slave.deSerializeFMUstate(data)
        b.slave.setFMUstate(moved)
        b.n = 40
        assert run(b, 40, 60) == first
        with pytest.raises(FMICallException):
            other.slave.deSerializeFMUstate(data)
        assert any("not one of this LowPassFilter binary" in m for m in other.log)
        a.slave.freeFMUstate(state)
        b.slave.freeFMUstate(moved)
    finally:
        for p in (a, b, other):
            p.close()


def test_a_plant_fmu_traces_calls_only_with_logcalls_too():
    """The plants' glue (instance.c) follows the same rule: loggingOn at instantiation logs no call."""
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "fmus" / "fmi2" / "VerticalQuadrotor.fmu"
    md = read_model_description(str(path))
    unzipped = fmpy.extract(str(path))
    log: list[str] = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: log.append(msg.decode()))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    slave = FMU2Slave(
        guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plant"
    )
    try:
        slave.instantiate(loggingOn=True, callbacks=cb)
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        for n in range(10):
            slave.doStep(currentCommunicationPoint=n * 0.01, communicationStepSize=0.01)
        assert log == []
        slave.setDebugLogging(True, ["logCalls"])
        slave.doStep(currentCommunicationPoint=0.1, communicationStepSize=0.01)
        assert any("fmi2DoStep" in m for m in log)
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)


def test_the_supervisor_latches_final_landing_where_the_python_supervisor_stops():
    """The Supervisor FMU's final_landing is 0 in the hover and the landing, 1 from the sample where
    the Python supervisor asks pyco to stop with final_landing (the detection in the landing), and
    stays 1 (phase 2 is never left)."""
    from pyco.components.supervisor import Supervisor

    params = {"period": 0.03, "has_start_cov": True, "start_cov": 0.2, "landing": True, "min_hover_time": 0.0}
    part = PartSlave(part_fmu_path("Supervisor"), params)
    py = Supervisor("supervisor", 0.03, start_cov=0.2, landing=True, min_hover_time=0.0)
    py.reset()
    inputs = [(0.1, 0), (0.3, 0), (0.1, 0), (0.1, 1), (0.1, 0), (0.1, 0)]  # (cov, detected) per sample
    flags, stop_at = [], None
    try:
        for k, (cov, detected) in enumerate(inputs):
            u = {"cov": cov, "gain": 2.0, "theta": -0.1, "z": 1.0, "detected": float(detected)}
            for _ in range(3):  # three steps of 0.01 s per period
                part.step(0.01, **u)
            flags.append(part.get(["final_landing"])[0])
            py.step(k * 0.03, [u[n] for n in py.inputs])
            if stop_at is None and getattr(py, "stop_request", None) == "final_landing":
                stop_at = k
    finally:
        part.close()
    assert stop_at == 3
    assert flags == [0.0] * stop_at + [1.0] * (len(inputs) - stop_at)
