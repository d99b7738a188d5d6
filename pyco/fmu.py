"""Loading and stepping plant FMUs (FMI 2.0 and 3.0) through FMPy.

:class:`FmuSession` is one instance of an FMU and the only place pyco makes one
(the master's plant and the analyses' Model Exchange evaluations alike): a
context manager that unzips, loads, instantiates, sets parameters and
initializes, refuses a second start, and on close terminates, frees and removes
the unzipped folder -- on every path, reporting what failed.  FMPy changes the
process's working folder while it loads a binary; sessions hold a lock around
that moment, so threads of one process (Dask workers) load FMUs one at a time
and get their working folder back (pyco itself only uses absolute paths there).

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
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .archive import check_archive
from .errors import PycoError, ResourceError, SimulationError, printable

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
    check_archive(path)  # size, entries, names: before anything is read from it
    try:
        return fmpy.read_model_description(str(path))
    except Exception as exc:  # FMPy raises plain exceptions for broken archives
        raise PycoError(f"{path}: not a readable FMU ({exc})") from None


def sha256_of(path: str | os.PathLike) -> str:
    """The SHA-256 of a file's bytes, in hex."""
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def identity(path: str | os.PathLike, md=None) -> dict:
    """What names an FMU in a run's record: ``file`` (its absolute path), ``model`` (its model
    name), ``guid`` (FMI 2 GUID or FMI 3 instantiation token), ``fmi_version`` and ``sha256``
    (of the file: two FMUs of one GUID but other contents differ here)."""
    md = md if md is not None else read_description(path)
    token = md.guid if md.fmiVersion.startswith("2") else md.instantiationToken
    return {
        "file": str(Path(path).resolve()),
        "model": md.modelName,
        "guid": token,
        "fmi_version": md.fmiVersion,
        "sha256": sha256_of(path),
    }


def identity_text(name: str, record: dict) -> str:
    """One line naming a component's FMU: ``controller: PController.fmu (model PController, GUID ..., sha256 ...)``."""
    return (
        f"{name}: {Path(record['file']).name} (model {record['model']}, GUID {record['guid']}, "
        f"sha256 {record['sha256'][:12]})"
    )


def unzip_fmu(path: str | os.PathLike) -> str:
    """Unzip an FMU into a new temporary folder (``pyco-fmu-<pid>-*``) and return the folder.

    A temp folder that is full or cannot be written is a one-line
    :class:`~pyco.errors.ResourceError` naming it, and nothing is left behind.
    """
    import fmpy

    check_archive(path)  # size, entries, names: nothing unzipped from an archive refused
    tmp = None
    try:
        from .leftovers import fmu_temp_prefix, remove_stale_fmu_temps

        remove_stale_fmu_temps()  # those of killed processes (their pid is in the name)
        tmp = tempfile.mkdtemp(prefix=fmu_temp_prefix())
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


#: held while FMPy loads a binary (it changes the process's working folder meanwhile)
_LOAD_LOCK = threading.Lock()
#: the FMPy classes of a session: (FMI major version, interface) -> (module, class)
_CLASSES = {
    ("2", "CoSimulation"): ("fmpy.fmi2", "FMU2Slave"),
    ("2", "ModelExchange"): ("fmpy.fmi2", "FMU2Model"),
    ("3", "CoSimulation"): ("fmpy.fmi3", "FMU3Slave"),
}


class FmuSession:
    """One instance of an FMU: a context manager (``with FmuSession(...) as s: s.fmu...``).

    Parameters
    ----------
    path : path-like
        The ``.fmu`` file.
    interface : {"CoSimulation", "ModelExchange"}
        Model Exchange is offered for FMI 2.0.
    parameters : mapping, optional
        Real (FMI 3: Float64) values set by value reference before initialization (``{vr: value}``).
    values : sequence of (type, vr, value), optional
        Values of other types set before initialization, after ``parameters``, each with
        ``set<type>`` (FMI 2: ``"Real"``, ``"Integer"``, ``"Boolean"``).
    instance_name : str
    start_time : float
    md : model description, optional
        The FMU's, if read already.
    callbacks : optional
        FMPy's callback structure for ``instantiate`` (a logger of one's own); default FMPy's.

    :meth:`start` (or entering the ``with``) makes the instance, once: a second
    start is a :class:`~pyco.errors.PycoError`.  :meth:`close` terminates (if
    initialized), frees and removes the unzipped folder, each even if an
    earlier one failed, then raises one :class:`~pyco.errors.SimulationError`
    naming every failure.  A failure while starting leaves nothing behind, and
    :attr:`phase` says which step it was in (``"unzip"``, ``"load"`` the binary,
    ``"instantiate"``, ``"initialize"``; ``"started"`` once started).
    """

    def __init__(
        self,
        path,
        *,
        interface: str = "CoSimulation",
        parameters: Mapping[int, float] | None = None,
        instance_name: str = "pyco",
        start_time: float = 0.0,
        md=None,
        values: Sequence[tuple[str, int, Any]] = (),
        callbacks=None,
    ):
        self.path = Path(path)
        self.md = md if md is not None else read_description(self.path)
        self.major = self.md.fmiVersion[0]
        if (self.major, interface) not in _CLASSES:
            raise PycoError(f"{self.path.name}: FMI {self.md.fmiVersion} {interface} is not supported here")
        self.interface = interface
        self.parameters = dict(parameters or {})
        self.values = list(values)
        self.callbacks = callbacks
        self.phase: str | None = None
        self.instance_name = instance_name
        self.start_time = float(start_time)
        self.fmu: Any = None
        self._tmp: str | None = None
        #: the folder the FMU was unzipped into (removed by now), to name files in messages as in the FMU
        self.unzipped: str | None = None
        self._state = "new"  # new -> instantiated -> initialized -> closed
        self._started = False

    @property
    def model_identifier(self) -> str:
        part = self.md.coSimulation if self.interface == "CoSimulation" else self.md.modelExchange
        if part is None:
            raise PycoError(f"{self.path.name}: the FMU has no {self.interface} interface")
        return part.modelIdentifier

    def start(self):
        """Unzip, load, instantiate, set the parameters and initialize; return the FMPy instance."""
        if self._started:
            raise PycoError(f"{self.path.name}: this FMU session was started already; make a new one")
        self._started = True
        ident = self.model_identifier
        try:
            self.phase = "unzip"
            self._tmp = self.unzipped = unzip_fmu(self.path)
            self.phase = "load"
            self.fmu = self._load(ident)
            self.phase = "instantiate"
            self._instantiate()
            self._state = "instantiated"
            self.phase = "initialize"
            self._initialize()
            self._state = "initialized"
            self.phase = "started"
        except BaseException:
            self._cleanup()
            raise
        return self.fmu

    def _load(self, ident: str):
        import importlib

        module, name = _CLASSES[(self.major, self.interface)]
        cls = getattr(importlib.import_module(module), name)
        token = self.md.guid if self.major == "2" else self.md.instantiationToken
        with _LOAD_LOCK:
            cwd = os.getcwd()
            try:
                return cls(guid=token, unzipDirectory=self._tmp, modelIdentifier=ident, instanceName=self.instance_name)
            finally:
                if os.getcwd() != cwd:  # FMPy does not change back when loading fails
                    os.chdir(cwd)

    def _instantiate(self) -> None:
        """Instantiate with a logger that prints the binary's messages escaped (FMPy's prints them raw)."""
        from .fmulog import fmi2_callbacks, fmi3_logger

        if self.major == "2":
            if self.callbacks is None:
                self.callbacks = fmi2_callbacks(self.instance_name)
            self.fmu.instantiate(callbacks=self.callbacks)
        else:
            self.fmu.instantiate(logMessage=fmi3_logger(self.instance_name))

    def _initialize(self) -> None:
        fmu, vrs, vals = self.fmu, list(self.parameters), [float(v) for v in self.parameters.values()]
        if self.major == "2":
            fmu.setupExperiment(startTime=self.start_time)
            if vrs:
                fmu.setReal(vrs, vals)
            self._set_values()
            fmu.enterInitializationMode()
        else:
            if vrs:
                fmu.setFloat64(vrs, vals)
            self._set_values()
            fmu.enterInitializationMode(startTime=self.start_time)
        fmu.exitInitializationMode()

    def _set_values(self) -> None:
        for kind, vr, value in self.values:
            getattr(self.fmu, f"set{kind}")([vr], [value])

    def function(self, name: str):
        """The FMU's C function ``name`` (e.g. ``"fmi2DoStep"``) as FMPy typed it, for a hot loop."""
        return getattr(self.fmu.dll, name)

    def _cleanup(self) -> list[str]:
        """Terminate, free, remove the folder: each attempted; the failures, in words."""
        failures = []
        fmu, self.fmu = self.fmu, None
        if fmu is not None and self._state == "initialized":
            try:
                fmu.terminate()
            except Exception as exc:
                failures.append(f"terminate: {exc}")
        if fmu is not None and self._state in ("instantiated", "initialized"):
            try:
                fmu.freeInstance()
            except Exception as exc:
                failures.append(f"freeInstance: {exc}")
        self._state = "closed"
        if self._tmp is not None:
            try:
                shutil.rmtree(self._tmp)
            except FileNotFoundError:
                pass
            except OSError as exc:
                failures.append(f"removing the unzipped folder: {exc}")
            self._tmp = None
        return failures

    def close(self) -> None:
        """End the session (see the class); a failure raises after everything was attempted."""
        failures = self._cleanup()
        if failures:
            raise SimulationError(f"{self.path.name}: closing the FMU failed: {'; '.join(failures)}", component="plant")

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc is None:
            self.close()
            return False
        failures = self._cleanup()  # the error in flight stays the error; the failures are attached
        if failures and hasattr(exc, "add_note"):
            exc.add_note(f"{self.path.name}: closing the FMU also failed: {'; '.join(failures)}")
        return False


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
        Parameter values set before initialization (by the plant's names, see ``names``).
    instance_name : str, optional
    names : mapping, optional
        The plant's name -> the FMU's variable, for an FMU that names its variables otherwise
        (``{"z": "altitude", "m": "mass"}``; :mod:`pyco.scenario.plant` checks them).  The
        plant's inputs, outputs, :attr:`variables` and parameters are by the plant's names; a
        mapped FMU variable is read by the plant's name only, and one whose name a mapping took
        is not read.
    constants : mapping, optional
        Parameters the FMU does not expose, by the plant's name -> value (:meth:`parameter`
        gives them).

    Notes
    -----
    :meth:`start` opens an :class:`FmuSession` (the FMU unzipped into a
    temporary folder); :meth:`close` ends it (terminate, free, remove the
    folder, every step attempted, a failure reported); use the plant as a
    context manager or call :meth:`close` in a ``finally``.
    """

    def __init__(
        self,
        path,
        inputs=None,
        outputs=None,
        parameters: Mapping[str, float] | None = None,
        instance_name: str = "plant",
        *,
        names: Mapping[str, str] | None = None,
        constants: Mapping[str, float] | None = None,
    ):
        self.path = Path(path)
        self.md = read_description(self.path)
        if self.md.coSimulation is None:
            raise PycoError(f"{self.path}: the FMU has no Co-Simulation interface")
        self.fmi_version = self.md.fmiVersion
        self.token = self.md.guid if self.fmi_version.startswith("2") else self.md.instantiationToken
        #: the plant's name -> the FMU's variable name, where they differ
        self.names = dict(names or {})
        self.constants = {k: float(v) for k, v in (constants or {}).items()}
        #: the FMU's variables by the plant's names
        self.variables = self._variables_by_name()
        real_types = ("Real", "Float64")
        if inputs is None:
            inputs = [n for n, v in self.variables.items() if v.causality == "input" and v.type in real_types]
        if outputs is None:
            outputs = [n for n, v in self.variables.items() if v.causality == "output" and v.type in real_types]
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
        self._session: FmuSession | None = None

    # -- description ---------------------------------------------------------------
    def _variables_by_name(self) -> dict:
        """The FMU's variables by the plant's names: mapped ones by their mapped name, the others by
        their own unless a mapping took that name or that variable."""
        by_fmu = {v.name: v for v in self.md.modelVariables}
        taken = set(self.names) | set(self.names.values())
        view = {n: v for n, v in by_fmu.items() if n not in taken}
        for name, var in self.names.items():
            if var not in by_fmu:
                raise PycoError(f"{self.path.name}: no variable {var!r} (mapped from {name})")
            view[name] = by_fmu[var]
        return view

    def has_parameter(self, name: str) -> bool:
        """The plant has the parameter ``name`` (the FMU's, or a constant given for it)."""
        v = self.variables.get(name)
        return name in self.constants or (v is not None and v.causality == "parameter")

    def _var(self, name, causality=None):
        v = self.variables.get(name)
        if v is None:
            known = printable(", ".join(sorted(self.variables)))  # the FMU's names: one line
            raise PycoError(f"{self.path.name}: no variable {name!r} (known: {known})")
        if causality and v.causality not in causality:
            raise PycoError(f"{self.path.name}: {name!r} is a {v.causality}, expected {' or '.join(causality)}")
        return v

    def start_value(self, name: str) -> float:
        """The start value of a variable as declared in the model description."""
        v = self._var(name)
        return float(v.start) if v.start is not None else float("nan")

    def parameter(self, name: str) -> float:
        """The value a parameter will have: the override given, else its start value (a constant given
        for a parameter the FMU does not expose: that value)."""
        if name in self.constants:
            return self.constants[name]
        return float(self.parameters[name]) if name in self.parameters else self.start_value(name)

    # -- life cycle ----------------------------------------------------------------
    def start(self, start_time: float = 0.0) -> None:
        """Start a new :class:`FmuSession` at ``start_time`` (one at a time: close it first)."""
        if self._session is not None:
            raise PycoError(f"{self.path.name}: the plant is started already; close it before starting it again")
        session = FmuSession(
            self.path,
            parameters={self.variables[n].valueReference: float(v) for n, v in self.parameters.items()},
            instance_name=self.instance_name,
            start_time=start_time,
            md=self.md,
        )
        try:
            session.start()
        except (SimulationError, PycoError):
            raise
        except Exception as exc:
            # the unzipped folder is gone: name the files as in the FMU (binaries/linux64/...)
            text = str(exc).replace(session.unzipped + os.sep, "") if session.unzipped else str(exc)
            msg = " ".join(text.split())
            if len(msg) > 300:
                msg = msg[:300] + "..."
            raise SimulationError(f"{self.path.name}: initialization failed: {msg}") from exc
        self._session = session
        self._fmu = session.fmu
        self._bind(session)

    @property
    def folder(self) -> str | None:
        """The folder the running session unzipped the FMU into (None when not started)."""
        return self._session.unzipped if self._session is not None else None

    def _bind(self, session: FmuSession) -> None:
        """Pre-allocated buffers and the C functions of the hot path."""
        v3 = self.fmi_version.startswith("3")
        names = (
            ("fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep") if v3 else ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep")
        )
        self._c_set, self._c_get, self._c_step = (session.function(n) for n in names)
        self._comp = self._fmu.component
        nin, nout = len(self.inputs), len(self.outputs)
        self._vr_in = (ctypes.c_uint32 * nin)(*[self.variables[n].valueReference for n in self.inputs])
        self._val_in = (ctypes.c_double * nin)()
        self._vr_out = (ctypes.c_uint32 * nout)(*[self.variables[n].valueReference for n in self.outputs])
        self._val_out = (ctypes.c_double * nout)()
        self._nin, self._nout = nin, nout
        self._step_args: tuple
        self._get_args: tuple
        self._set_args: tuple
        if v3:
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
        """End the session: terminate, free, remove the unzipped files; a failure is a :class:`SimulationError`."""
        session, self._session, self._fmu = self._session, None, None
        if session is not None:
            session.close()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc is None:
            self.close()
        else:  # the error in flight stays the error
            try:
                self.close()
            except SimulationError as close_error:
                if hasattr(exc, "add_note"):
                    exc.add_note(str(close_error))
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
