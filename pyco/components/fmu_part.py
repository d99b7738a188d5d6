"""A part of the loop taken from a user's FMU: an FMI 2.0 Co-Simulation FMU stepped as a component.

A controller exported from Simulink, Dymola or OpenModelica (or one of pyco's own part FMUs,
``fmus/parts``) takes the place of a pyco part (``[controller] fmu = "my_controller.fmu"``).
The FMU replaces the part, not the loop: it has the part's name, inputs, outputs, period and
offset, and pyco's master keeps every connection and its delay, so the FMU sees at each
sample exactly what the Python part would see.

Stepping.  At each sample ``t = offset + k period`` the master calls :meth:`FmuPart.step`:
the inputs are set, the FMU does one communication step ``doStep(t, period)`` and the outputs
it has then are the part's outputs at ``t``, held until the next sample (the ZOH of every
pyco part).  The experiment starts at ``offset``; the outputs before the first sample are
the FMU's after its initialization.

Variables.  Each input and output of the part is the FMU variable of the same name, or the
one :attr:`variables` maps it to; it must be a Real with causality ``input`` (``output``).
An input that nothing drives in the scenario (held at its table's value) or an output no
part reads may be mapped to ``""``: the FMU does not have it; such an output holds the
replaced part's initial value, except ``stamp``, which is the sample time (what every pyco
part stamps).  :func:`check_variables` finds every mismatch before a run and says it in
one line.  ``parameters`` sets the FMU's own parameters (Real, Integer, Boolean).

Events and stops.  An FMU cannot stop pyco's run nor report pyco's events: a part that does
(the detector, the supervisor, the envelope) declares an :class:`FmuAdapter` for its FMU
(``PartSpec.fmu_slots``), which reads the FMU's outputs after each step (the part's own and
the extra ones it names, e.g. the envelope's ``runaway``) and turns them into the events and
the stop request the Python part gives at that sample.

An FMU call that fails stops the run with ``stop_reason = "error"`` and the FMU's message.

Lifetime.  Each :meth:`FmuPart.reset` (once before a run) makes a new instance through
:class:`pyco.fmu.FmuSession` (unzipped into a temp folder of pyco's, loaded under the lock
that keeps the working folder of threaded workers, instantiated with a logger of the part's,
parameters set, initialized), closing the previous one first; :meth:`FmuPart.close` closes it
and reports what failed; a part that is collected closes its instance quietly.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import PycoError, SimulationError
from .base import Component

__all__ = ["FmuAdapter", "FmuPartError", "FmuPart", "read_part_fmu", "check_variables"]


class FmuPartError(PycoError):
    """An FMU that cannot be the part (one line: the file and what is wrong); ``key`` is the
    scenario key it concerns (``fmu``, ``fmu_variables`` or ``fmu_parameters``)."""

    def __init__(self, message: str, key: str = "fmu"):
        super().__init__(message)
        self.key = key


def read_part_fmu(path):
    """The model description of an FMI 2.0 Co-Simulation FMU, or :class:`FmuPartError`."""
    import zipfile

    from fmpy import read_model_description

    from ..archive import check_archive

    path = Path(path)
    if not zipfile.is_zipfile(path):
        raise FmuPartError(f"{path}: not an FMU (not a zip archive)")
    try:
        check_archive(path)
    except PycoError as exc:
        raise FmuPartError(str(exc)) from None
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises many kinds for a broken description
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FmuPartError(f"{path}: cannot read its modelDescription.xml ({first})") from None
    if md.fmiVersion != "2.0":
        raise FmuPartError(f"{path}: FMI {md.fmiVersion}, expected an FMI 2.0 Co-Simulation FMU")
    if md.coSimulation is None:
        raise FmuPartError(f"{path}: no Co-Simulation interface, expected an FMI 2.0 Co-Simulation FMU")
    return md


def _describe(v) -> str:
    return f"{v.type} {v.causality}"


def check_variables(
    md, part: str, inputs, outputs, variables, optional_inputs=(), optional_outputs=(), label="the FMU", needed=None
):
    """The FMU variable of each input and output of ``part`` (``None``: mapped to ``""``).

    ``variables`` maps a part input or output to an FMU variable name; ``optional_*`` are
    the ones that may be mapped to ``""``; ``needed`` says why another one may not (by name;
    default: it is connected / read by another part).  Raises :class:`FmuPartError` (one line) for an
    unknown key, a missing variable, a variable of another type or causality, or two part
    signals on one FMU variable.
    """
    by_name = {v.name: v for v in md.modelVariables}
    own = list(inputs) + list(outputs)
    for k in variables:
        if k not in own:
            raise FmuPartError(
                f"{k!r} is not an input or output of the {part} "
                f"(inputs: {', '.join(inputs)}; outputs: {', '.join(outputs)})",
                "fmu_variables",
            )
    found: dict[str, str | None] = {}
    taken: dict[str, str] = {}
    for name, causality, optional in [(i, "input", optional_inputs) for i in inputs] + [
        (o, "output", optional_outputs) for o in outputs
    ]:
        var = variables.get(name, name)
        if var == "":
            if name not in optional:
                why = (needed or {}).get(name) or (
                    "is connected" if causality == "input" else "is read by another part"
                )
                raise FmuPartError(f'{name} = "": the {part}\'s {causality} {name} {why}', "fmu_variables")
            found[name] = None
            continue
        _check_variable(by_name.get(var), var, name, causality, part, label)
        if var in taken:
            raise FmuPartError(
                f"variable {var!r} of {label} is mapped from both {taken[var]} and {name}", "fmu_variables"
            )
        taken[var] = name
        found[name] = var
    return found


def _check_variable(v, var: str, name: str, causality: str, part: str, label: str) -> None:
    """``v`` (the FMU's variable ``var``, or None) is a Real of ``causality``, or :class:`FmuPartError`."""
    mapped = f" (mapped from the {part}'s {name})" if var != name else ""
    if v is None:
        hint = "" if mapped else f' (map it with fmu_variables = {{{name} = "<variable>"}})'
        raise FmuPartError(f"{label} has no variable {var!r}{mapped}, expected a Real {causality}{hint}")
    if v.type != "Real" or v.causality != causality:
        raise FmuPartError(f"{label}: variable {var!r}{mapped} is a {_describe(v)}, expected a Real {causality}")


def check_parameters(md, parameters) -> list[tuple[int, str, object]]:
    """``(value reference, type, value)`` of each FMU parameter to set, or :class:`FmuPartError`."""
    by_name = {v.name: v for v in md.modelVariables}
    out: list[tuple[int, str, object]] = []
    for name, value in parameters.items():
        v = by_name.get(name)
        if v is None or v.causality != "parameter" or v.variability not in ("fixed", "tunable"):
            what = "no variable" if v is None else f"the {_describe(v)} (not a parameter)"
            raise FmuPartError(f"{name}: the FMU has {what}, expected one of its parameters", "fmu_parameters")
        if v.type == "Real":
            out.append((v.valueReference, "Real", float(value)))
        elif v.type in ("Integer", "Enumeration"):
            if not float(value).is_integer():
                raise FmuPartError(f"{name}: got {value!r}, expected an integer ({v.type})", "fmu_parameters")
            out.append((v.valueReference, "Integer", int(value)))
        elif v.type == "Boolean":
            if value not in (0, 1):
                raise FmuPartError(f"{name}: got {value!r}, expected 0 or 1 (Boolean)", "fmu_parameters")
            out.append((v.valueReference, "Boolean", bool(value)))
        else:
            raise FmuPartError(f"{name}: a {v.type} parameter, expected Real, Integer or Boolean", "fmu_parameters")
    return out


class FmuAdapter:
    """What the FMU of a part that reports events or stops a run gives to pyco's run.

    Declared by the part (``PartSpec.fmu_slots``) and made for the Python part it replaces
    (``adapter(replaced)``: the table's values, e.g. the detector's ``stop``).  After each step
    :meth:`after_step` sees the sample time, the inputs, the part's outputs and the
    :attr:`extra_outputs` (by name; ``None`` for one mapped to ``""``) and appends to
    ``part.events`` / sets ``part.stop_request`` as the Python part does at that sample.
    """

    #: FMU outputs read beside the part's outputs (mapped by ``fmu_variables`` as they are)
    extra_outputs: tuple[str, ...] = ()
    #: the extra outputs that may be mapped to ``""`` (the FMU does not have them)
    optional_extras: tuple[str, ...] = ()

    def __init__(self, replaced: Component):
        #: the Python part replaced (its table's values), typed loosely: each adapter knows its part
        self.replaced: Any = replaced

    def reset(self) -> None:
        """Forget the previous run (called with the part's reset)."""

    def after_step(self, part: Component, t: float, u: dict, y: dict, extra: dict) -> None:
        """Events and stop request of the sample at ``t`` (``u``, ``y``, ``extra``: by name)."""


def _close_quietly(session) -> None:
    """Close a session whose part is gone (garbage collection, interpreter exit): nothing to report to."""
    try:
        session.close()
    except Exception:
        pass


class FmuPart(Component):
    """A part stepped from an FMI 2.0 Co-Simulation FMU.

    Parameters
    ----------
    replaced : Component
        The pyco part it replaces: its name, period, offset, inputs, outputs, units, input
        defaults and initial outputs (those of dropped outputs) are taken over.
    fmu : path
        The FMU.
    variables : dict, optional
        Part input or output -> FMU variable name (``""``: the FMU does not have it).
    parameters : dict, optional
        FMU parameter -> value.
    optional_inputs, optional_outputs : sequence of str
        The part's inputs and outputs that may be mapped to ``""``.
    adapter : FmuAdapter, optional
        Turns the FMU's outputs into the replaced part's events and stop requests.
    """

    def __init__(
        self,
        replaced: Component,
        fmu,
        *,
        variables=None,
        parameters=None,
        optional_inputs=(),
        optional_outputs=(),
        adapter: FmuAdapter | None = None,
    ):
        super().__init__(replaced.name, replaced.period, replaced.offset)
        self.adapter = adapter
        self.path = Path(fmu)
        self.inputs = tuple(replaced.inputs)
        self.outputs = tuple(replaced.outputs)
        self.units = dict(replaced.units)
        self.input_defaults = dict(getattr(replaced, "input_defaults", {}) or {})
        self.input_units = dict(getattr(replaced, "input_units", {}) or {})
        self.replaced = type(replaced).__name__
        self._held = list(replaced.initial_outputs())
        self.md = read_part_fmu(self.path)
        names = self._variables(dict(variables or {}), optional_inputs, optional_outputs)
        #: the FMU variable of each input, output and extra output (None: mapped to "")
        self.variables: dict[str, str | None] = names
        #: the FMU parameters set (name -> value), as the scenario gave them
        self.parameters = dict(parameters or {})
        self._params = check_parameters(self.md, self.parameters)
        vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self._in = [(k, vr[names[i]]) for k, i in enumerate(self.inputs) if names[i] is not None]
        self._out = [(k, vr[names[o]]) for k, o in enumerate(self.outputs) if names[o] is not None]
        self._stamp = [k for k, o in enumerate(self.outputs) if names[o] is None and o == "stamp"]
        self._extra = [(e, vr[names[e]]) for e in self.extras if names[e] is not None]
        self._slave: Any = None
        self._session: Any = None
        self._finalizer: weakref.finalize | None = None
        self._initial: list[float] = list(self._held)

    def _variables(self, variables, optional_inputs, optional_outputs) -> dict[str, str | None]:
        """The FMU variable of each input, output and extra output of the adapter (:func:`check_variables`)."""
        ad = self.adapter
        #: the adapter's extra outputs, read after each step beside the part's
        self.extras = tuple(ad.extra_outputs) if ad is not None else ()
        return check_variables(
            self.md,
            self.name,
            self.inputs,
            self.outputs + self.extras,
            variables,
            optional_inputs,
            tuple(optional_outputs) + (tuple(ad.optional_extras) if ad is not None else ()),
            label=self.path.name,
            needed=dict.fromkeys(self.extras, f"gives the {self.name}'s events and stop to pyco's run"),
        )

    def _error(self, what, exc, t=None):
        messages = getattr(self, "_log", [])
        said = messages[-1] if messages else str(exc)
        return SimulationError(
            f"{self.name}: the FMU {self.path.name} failed in {what}: {said}", time=t, component=self.name
        )

    def reset(self) -> None:
        """A new FMU instance (:class:`pyco.fmu.FmuSession`), the previous one closed first."""
        super().reset()
        self.close()
        self._log: list[str] = []
        self._failed: SimulationError | None = None
        session = self._session_of(self._make_callbacks(self._log))
        try:
            self._start(session)
        except SimulationError as exc:  # as for the plant: the run's error at the part's first step (exit 1)
            self._failed, self._initial = exc, list(self._held)
            return
        self._session = session
        self._slave = session.fmu
        self._finalizer = weakref.finalize(self, _close_quietly, session)
        self._read_initial(session.fmu)
        self._vin = [r for _, r in self._in]
        self._kin = [k for k, _ in self._in]
        self._vout = [r for _, r in self._out] + [r for _, r in self._extra]
        if self.adapter is not None:
            self.adapter.reset()

    def close(self) -> None:
        """Close the FMU instance, if any (terminate, free, remove its folder); failures raise
        one :class:`~pyco.errors.SimulationError` after everything was attempted."""
        session, self._session, self._slave = self._session, None, None
        if self._finalizer is not None:
            self._finalizer.detach()
            self._finalizer = None
        if session is not None:
            try:
                session.close()
            except SimulationError as exc:
                raise SimulationError(f"{self.name}: {exc}", component=self.name) from None

    @staticmethod
    def _make_callbacks(log: list[str]):
        """FMI 2 callbacks whose logger keeps the FMU's warnings and errors in ``log``."""
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        def logger(env, instance, status, category, message):
            if status > 1:  # warnings and errors
                log.append(message.decode(errors="replace"))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        return cb  # kept alive by the session as long as the instance

    def _session_of(self, callbacks):
        from ..fmu import FmuSession

        return FmuSession(
            self.path,
            interface="CoSimulation",
            instance_name=self.name,
            start_time=self.offset,
            md=self.md,
            values=[(kind, ref, value) for ref, kind, value in self._params],
            callbacks=callbacks,
        )

    def _start(self, session) -> None:
        """Start the session (it leaves nothing behind if it fails); a failure says which step."""
        try:
            session.start()
        except Exception as exc:
            if session.phase == "load":  # no binary for this platform, a library that does not load
                said = str(exc).replace(f"{session.unzipped}/", "") if session.unzipped else str(exc)
                raise SimulationError(
                    f"{self.name}: the FMU {self.path.name} cannot load its binary for this platform ({said})",
                    component=self.name,
                ) from None
            if session.phase == "instantiate":
                raise self._error("fmi2Instantiate", exc) from None
            if session.phase == "initialize":
                raise self._error("its initialization", exc) from None
            raise

    def _read_initial(self, slave) -> None:
        """The initial outputs, read after the initialization into ``self._initial``."""
        from fmpy.fmi1 import FMICallException

        try:
            y = slave.getReal([r for _, r in self._out]) if self._out else []
        except FMICallException as exc:
            raise self._error("its initialization", exc) from None
        out = list(self._held)
        for (k, _), v in zip(self._out, y, strict=True):
            out[k] = v
        for k in self._stamp:
            out[k] = 0.0
        self._initial = out

    def initial_outputs(self) -> Sequence[float]:
        if self._slave is None and getattr(self, "_failed", None) is None:
            self.reset()
        return tuple(self._initial)

    def step(self, t: float, u: Sequence[float]) -> Sequence[float]:
        from fmpy.fmi1 import FMICallException

        s = self._slave
        if s is None:
            failed = getattr(self, "_failed", None)
            if failed is not None:  # it could not start (reset): that is the run's error, at this step
                raise SimulationError(str(failed), time=t, component=self.name)
            raise SimulationError(f"{self.name}: the FMU was not initialized (reset)", time=t, component=self.name)
        try:
            if self._vin:
                s.setReal(self._vin, [float(u[k]) for k in self._kin])
            s.doStep(currentCommunicationPoint=t, communicationStepSize=self.period)
            y = s.getReal(self._vout) if self._vout else []
        except FMICallException as exc:
            raise self._error(f"its step at t = {t:.6g} s", exc, t) from None
        out = list(self._held)
        n = len(self._out)
        for (k, _), v in zip(self._out, y[:n], strict=True):
            if not math.isfinite(v):
                raise SimulationError(
                    f"{self.name}: the FMU {self.path.name} output {self.outputs[k]} is not finite ({v})",
                    time=t,
                    component=self.name,
                )
            out[k] = v
        for k in self._stamp:
            out[k] = t
        if self.adapter is not None:
            self._adapt(t, u, out, y[n:])
        return out

    def _adapt(self, t, u, out, extra_values) -> None:
        """The adapter's events and stop request of the sample at ``t``."""
        extra: dict[str, float | None] = dict.fromkeys(self.extras)
        extra.update({e: v for (e, _), v in zip(self._extra, extra_values, strict=True)})
        assert self.adapter is not None
        self.adapter.after_step(
            self, t, dict(zip(self.inputs, u, strict=True)), dict(zip(self.outputs, out, strict=True)), extra
        )

    def __repr__(self) -> str:
        return f"FmuPart(name={self.name!r}, fmu={str(self.path)!r}, period={self.period!r})"
