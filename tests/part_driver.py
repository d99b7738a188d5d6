"""A small FMI 2 Co-Simulation driver for the part FMUs (FMPy's FMU2Slave), used by the tests."""

from __future__ import annotations

import shutil

import fmpy
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave


class PartSlave:
    """One instance of a part FMU: parameters set by name and type, inputs set before each step."""

    def __init__(self, path, params=None, name="part", start_time=0.0):
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        self.md = read_model_description(str(path))
        self.dir = fmpy.extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        #: the messages the FMU logged
        self.log: list[str] = []

        def logger(env, instance, status, category, message):
            self.log.append(message.decode())

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks = cb  # kept alive as long as the instance
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(callbacks=cb)
        self.slave.setupExperiment(startTime=start_time)
        self.set_parameters(params or {})
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.start = start_time
        self.n = 0

    def set_parameters(self, params):
        for key, value in params.items():
            v = self.vars[key]
            if v.type == "Real":
                self.slave.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.slave.setInteger([v.valueReference], [int(value)])
            else:
                self.slave.setBoolean([v.valueReference], [bool(value)])

    def get(self, names):
        return self.slave.getReal([self.vars[n].valueReference for n in names])

    def step(self, h, **inputs):
        """Set ``inputs`` at the current communication point, then step by ``h``."""
        if inputs:
            self.slave.setReal([self.vars[k].valueReference for k in inputs], [float(x) for x in inputs.values()])
        self.slave.doStep(currentCommunicationPoint=self.start + self.n * h, communicationStepSize=h)
        self.n += 1

    def runner(self, inputs, outputs):
        """A fast stepper for fixed input and output lists: ``run(h, values) -> outputs``
        (the raw FMI calls through FMPy's checked wrappers, with preallocated arrays)."""
        from ctypes import c_double, c_uint

        vin = (c_uint * len(inputs))(*[self.vars[n].valueReference for n in inputs])
        vout = (c_uint * len(outputs))(*[self.vars[n].valueReference for n in outputs])
        u = (c_double * len(inputs))()
        y = (c_double * len(outputs))()
        s, comp = self.slave, self.slave.component

        def run(h, values):
            u[:] = values
            s.fmi2SetReal(comp, vin, len(inputs), u)
            s.fmi2DoStep(comp, self.start + self.n * h, h, 1)
            self.n += 1
            s.fmi2GetReal(comp, vout, len(outputs), y)
            return y[:]

        return run

    def close(self):
        try:
            self.slave.terminate()
        except Exception:  # an instance left in the error state cannot terminate
            pass
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)
