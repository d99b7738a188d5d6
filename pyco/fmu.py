"""Loading and stepping plant FMUs (FMI 2.0 and 3.0 Co-Simulation) through FMPy.

:class:`FmuPlant` is the master's view of a plant: named inputs and outputs,
``set_inputs`` / ``do_step`` / ``get_outputs``.  The hot path calls the FMU's C
functions through FMPy's ctypes bindings with pre-allocated buffers; one choke
point, :meth:`FmuPlant._check`, turns every status above *warning* into a
:class:`~pyco.errors.SimulationError` naming the function and the status.
"""

from __future__ import annotations

import ctypes
import errno
import os
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .errors import PycoError, ResourceError, SimulationError

_STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}


def repo_root() -> Path:
    """The folder that holds ``pyco/``, ``fmus/`` and ``scenarios/``."""
    return Path(__file__).resolve().parent.parent


def read_description(path: str | os.PathLike):
    """Read an FMU's model description; a missing or broken file is a :class:`PycoError`."""
    import fmpy

    path = Path(path)
    if not path.is_file():
        raise PycoError(f"{path}: FMU not found")
    try:
        return fmpy.read_model_description(str(path))
    except Exception as exc:  # FMPy raises plain exceptions for broken archives
        raise PycoError(f"{path}: not a readable FMU ({exc})") from None


def unzip_fmu(path: str | os.PathLike) -> str:
    """Unzip an FMU into a new temporary folder (``pyco-fmu-*``) and return the folder.

    A temp folder that is full or cannot be written is a one-line
    :class:`~pyco.errors.ResourceError` naming it, and nothing is left behind.
    """
    import fmpy

    tmp = None
    try:
        tmp = tempfile.mkdtemp(prefix="pyco-fmu-")
        fmpy.extract(str(path), tmp)
    except OSError as exc:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        folder = os.path.dirname(tmp or exc.filename or "")
        if folder and exc.errno:
            where, reason = f"the temp folder {folder}", os.strerror(exc.errno).lower()
        else:  # tempfile found no usable folder at all: its message lists the candidates
            where, reason = "a temp folder", str(exc)
        full = exc.errno in (errno.ENOSPC, errno.EDQUOT)
        hint = "free some space there or set TMPDIR to another folder" if full else "set TMPDIR to a writable folder"
        raise ResourceError(f"{Path(path).name}: cannot unzip into {where}: {reason} ({hint})") from None
    return tmp


class FmuPlant:
    """A plant FMU instantiated for Co-Simulation.

    Parameters
    ----------
    path : path-like
        The ``.fmu`` file (FMI 2.0 or 3.0, with Co-Simulation).
    inputs : sequence of str
        Names of the real inputs the master sets (default: every input).
    outputs : sequence of str
        Names of the real variables read after every step (default: every output).
    parameters : mapping, optional
        Parameter values set before initialization (FMU names).
    instance_name : str, optional

    Notes
    -----
    The FMU is unzipped into a temporary folder on :meth:`start` and removed
    by :meth:`close`, which always terminates and frees the instance; use the
    plant as a context manager or call :meth:`close` in a ``finally``.
    """

    def __init__(
        self,
        path,
        inputs=None,
        outputs=None,
        parameters: Mapping[str, float] | None = None,
        instance_name: str = "plant",
    ):
        self.path = Path(path)
        self.md = read_description(self.path)
        if self.md.coSimulation is None:
            raise PycoError(f"{self.path}: the FMU has no Co-Simulation interface")
        self.fmi_version = self.md.fmiVersion
        self.token = self.md.guid if self.fmi_version.startswith("2") else self.md.instantiationToken
        self.variables = {v.name: v for v in self.md.modelVariables}
        real_types = ("Real", "Float64")
        if inputs is None:
            inputs = [v.name for v in self.md.modelVariables if v.causality == "input" and v.type in real_types]
        if outputs is None:
            outputs = [v.name for v in self.md.modelVariables if v.causality == "output" and v.type in real_types]
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)
        for name in self.inputs:
            self._var(name, causality=("input",))
        for name in self.outputs:
            self._var(name)
        self.parameters = dict(parameters or {})
        for name in self.parameters:
            self._var(name, causality=("parameter",))
        self.units = {name: (self.variables[name].unit or "") for name in self.inputs + self.outputs}
        self.instance_name = instance_name
        self._fmu: Any = None
        self._tmp: str | None = None

    # -- description ---------------------------------------------------------------
    def _var(self, name, causality=None):
        v = self.variables.get(name)
        if v is None:
            known = ", ".join(sorted(self.variables))
            raise PycoError(f"{self.path.name}: no variable {name!r} (known: {known})")
        if causality and v.causality not in causality:
            raise PycoError(f"{self.path.name}: {name!r} is a {v.causality}, expected {' or '.join(causality)}")
        return v

    def start_value(self, name: str) -> float:
        """The start value of a variable as declared in the model description."""
        v = self._var(name)
        return float(v.start) if v.start is not None else float("nan")

    def parameter(self, name: str) -> float:
        """The value a parameter will have: the override given, else its start value."""
        return float(self.parameters[name]) if name in self.parameters else self.start_value(name)

    # -- life cycle ----------------------------------------------------------------
    def start(self, start_time: float = 0.0) -> None:
        """Unzip, instantiate, set the parameters and initialize at ``start_time``."""
        self._tmp = unzip_fmu(self.path)
        cwd = os.getcwd()  # FMPy changes into the binary's folder to load it, and not back on failure
        try:
            ident = self.md.coSimulation.modelIdentifier
            kw = dict(unzipDirectory=self._tmp, modelIdentifier=ident, instanceName=self.instance_name)
            par_vr = [self.variables[n].valueReference for n in self.parameters]
            par_val = [float(self.parameters[n]) for n in self.parameters]
            if self.fmi_version.startswith("2"):
                from fmpy.fmi2 import FMU2Slave

                fmu = FMU2Slave(guid=self.md.guid, **kw)
                fmu.instantiate()
                self._fmu = fmu
                fmu.setupExperiment(startTime=start_time)
                if par_vr:
                    fmu.setReal(par_vr, par_val)
                fmu.enterInitializationMode()
                fmu.exitInitializationMode()
                f = fmu._functions
                self._c_set, self._c_get, self._c_step = f["fmi2SetReal"], f["fmi2GetReal"], f["fmi2DoStep"]
            else:
                from fmpy.fmi3 import FMU3Slave

                fmu = FMU3Slave(guid=self.md.instantiationToken, **kw)
                fmu.instantiate()
                self._fmu = fmu
                if par_vr:
                    fmu.setFloat64(par_vr, par_val)
                fmu.enterInitializationMode(startTime=start_time)
                fmu.exitInitializationMode()
                f = fmu._functions
                self._c_set, self._c_get, self._c_step = f["fmi3SetFloat64"], f["fmi3GetFloat64"], f["fmi3DoStep"]
        except SimulationError:
            os.chdir(cwd)
            self.close()
            raise
        except Exception as exc:
            os.chdir(cwd)
            unzipped = self._tmp
            self.close()
            # the unzipped folder is gone: name the files as in the FMU (binaries/linux64/...)
            msg = " ".join(str(exc).replace(unzipped + os.sep, "").split())
            if len(msg) > 300:
                msg = msg[:300] + "..."
            raise SimulationError(f"{self.path.name}: initialization failed: {msg}") from exc
        if os.getcwd() != cwd:
            os.chdir(cwd)
        self._comp = fmu.component
        nin, nout = len(self.inputs), len(self.outputs)
        self._vr_in = (ctypes.c_uint32 * nin)(*[self.variables[n].valueReference for n in self.inputs])
        self._val_in = (ctypes.c_double * nin)()
        self._vr_out = (ctypes.c_uint32 * nout)(*[self.variables[n].valueReference for n in self.outputs])
        self._val_out = (ctypes.c_double * nout)()
        self._nin, self._nout = nin, nout
        self._step_args: tuple
        self._get_args: tuple
        self._set_args: tuple
        if self.fmi_version.startswith("3"):
            self._b1, self._b2, self._b3 = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
            self._last = ctypes.c_double()
            self._step_args = (
                True,
                ctypes.byref(self._b1),
                ctypes.byref(self._b2),
                ctypes.byref(self._b3),
                ctypes.byref(self._last),
            )
            self._get_args = (self._comp, self._vr_out, nout, self._val_out, nout)
            self._set_args = (self._comp, self._vr_in, nin, self._val_in, nin)
        else:
            self._step_args = (1,)
            self._get_args = (self._comp, self._vr_out, nout, self._val_out)
            self._set_args = (self._comp, self._vr_in, nin, self._val_in)

    def close(self) -> None:
        """Terminate and free the instance, unload the library, remove the unzipped files."""
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            try:
                fmu.terminate()
            except Exception:
                pass
            try:
                fmu.freeInstance()
            except Exception:
                pass
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # -- hot path ------------------------------------------------------------------
    def _check(self, status: int, function: str, t: float) -> None:
        if status > 1:
            raise SimulationError(
                f"{function} returned {_STATUS.get(status, status)} at t = {t:.6g} s", time=t, component="plant"
            )

    def set_inputs(self, values: Sequence[float], t: float) -> None:
        """Set the inputs (in the order of :attr:`inputs`)."""
        buf = self._val_in
        for i in range(self._nin):
            buf[i] = values[i]
        status = self._c_set(*self._set_args)
        if status > 1:
            self._check(status, "setReal", t)

    def do_step(self, t: float, h: float) -> None:
        """Integrate from ``t`` over ``h`` seconds with the inputs held constant."""
        status = self._c_step(self._comp, t, h, *self._step_args)
        if status > 1:
            self._check(status, "doStep", t)

    def advance(self, values: Sequence[float], t: float, h: float) -> list:
        """:meth:`set_inputs`, :meth:`do_step` and :meth:`get_outputs` at ``t + h`` in one call (the hot loop's)."""
        buf = self._val_in
        for i in range(self._nin):
            buf[i] = values[i]
        status = self._c_set(*self._set_args)
        if status > 1:
            self._check(status, "setReal", t)
        status = self._c_step(self._comp, t, h, *self._step_args)
        if status > 1:
            self._check(status, "doStep", t)
        status = self._c_get(*self._get_args)
        if status > 1:
            self._check(status, "getReal", t + h)
        return self._val_out[:]

    def get_outputs(self, t: float) -> list:
        """The current values of :attr:`outputs`."""
        status = self._c_get(*self._get_args)
        if status > 1:
            self._check(status, "getReal", t)
        return self._val_out[:]
