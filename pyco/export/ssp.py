"""A scenario's closed loop as an SSP 1.0 archive: the plant FMU and the part FMUs, wired.

``pyco export SCENARIO --out DIR`` writes ``DIR/<scenario>.ssp`` (:func:`export_ssp`):

``SystemStructure.ssd``
    one ``ssd:Component`` per part of the system, named as pyco names it (``plant``,
    ``observer``, ``controller``, ``cov``, ``adaptive``, ``detector``, ``supervisor``,
    ``thrust_estimator``, ``gain_estimator``, ``filter``, ``horizontal``), its connectors
    named as its signals (``plant.z`` is the connector ``z`` of ``plant``), its parameter
    values inline (``ssd:ParameterBindings``: the values the pyco component runs with,
    read from the built system, the plant's from ``[plant] parameters``, and the value of
    every input pyco leaves unconnected), one ``ssd:Connection`` per connection of pyco's
    system.  A connection's transport delay is the receiver's parameter
    ``<input>_delay`` (the part FMUs delay their inputs on the grid of communication
    points).  Timing (``timing``): an SSP importer such as libcosim or FMPy's ``simulate_ssp``
    steps every FMU from the same communication point (Jacobi), so a part's new outputs are
    seen one base step after it fired; with ``timing="pyco"`` (the default) every delay is
    shortened by that base step, so a receiver gets the sample of ``t - delay`` as in pyco
    (zero-delay links cannot be shortened: they arrive one base step late, and a sampled
    receiver sees them one period late); ``timing="jacobi"`` keeps the delays as they are:
    the scenario under pyco's ``[run] exchange = "jacobi"`` semantics.  The base step
    (:func:`export_ticks`): with the jacobi timing the system's tick; with the pyco timing the
    tick divided until it is at most :data:`PYCO_TIMING_MAX_STEP` (the lag of one base step on
    each link without delay is then small against the loop's delay); or ``base_step``.  It is
    written in the form libcosim reads
    (``ssd:DefaultExperiment`` / ``ssc:Annotation type="com.opensimulationplatform"`` /
    ``osp:Algorithm`` / ``osp:FixedStepAlgorithm baseStepSize``).
``resources/<Model>.fmu``
    the plant's FMI 2.0 FMU and the part FMUs (``fmus/parts``).

A part taken from a user's FMU (``fmu =`` in its table) is embedded from the user's file, its
connectors its variables as ``fmu_variables`` maps them, its parameters ``fmu_parameters``,
when an SSP importer steps it as pyco does: a self-timed FMU (:func:`self_timed`: a pyco part
FMU, given the part's period, offset and input delays), or another FMU whose part's period is
the base step and offset 0 and that has no delayed input; otherwise it is refused in one line
naming the part, the FMU and the reason.

The XML is written with :mod:`xml.etree.ElementTree` under the prefixes the standard uses
(``ssd``, ``ssc``, ``ssv``; libcosim reads the prefixed names).  The archive is written
atomically; every check (camera, a part without an FMU, a delay into the plant, a user's FMU
that would be stepped otherwise) runs before anything is written.

``docs/ssp.md`` describes the layout, the semantics and their measured difference to pyco.
"""

from __future__ import annotations

import math
import os
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import PycoError

__all__ = [
    "NS",
    "PYCO_TIMING_MAX_STEP",
    "TIMINGS",
    "BaseStepError",
    "ExportError",
    "ExportedSSP",
    "system_description",
    "export_ssp",
    "write_ssp",
    "export_ticks",
    "export_base_step",
    "timing_error",
    "FIT_TOL",
    "fmpy_parameters",
    "self_timed",
]

#: the namespaces of SSP 1.0 and of the OSP annotation libcosim reads
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


class ExportError(PycoError):
    """A scenario that cannot be exported (exit 2, one line, nothing written)."""


class BaseStepError(ExportError):
    """A base step that is not the scenario's tick divided by a whole number: ``base step:`` and
    :attr:`detail`, what was got and expected (the command names its option instead)."""

    def __init__(self, detail: str):
        super().__init__(f"base step: {detail}")
        self.detail = detail


@dataclass(frozen=True)
class ExportedSSP:
    """What :func:`export_ssp` wrote."""

    path: Path
    components: tuple[str, ...]
    base_step: float
    fmus: tuple[str, ...]
    #: the largest distance (s) between a part's tick and the communication point its FMU acts at,
    #: per importer's clock (:func:`timing_error`)
    timing_error: dict[str, float]


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _number(x) -> str:
    x = float(x)
    return repr(x) if not x.is_integer() or abs(x) >= 1e15 else str(int(x))


def _value(parent, kind: str, value) -> None:
    el = ET.SubElement(parent, _q("ssv", kind))
    if kind == "Boolean":
        el.set("value", "true" if value else "false")
    elif kind == "Integer":
        el.set("value", str(int(value)))
    else:
        el.set("value", _number(value))


def _parameters(component, name: str, values: dict, kinds: dict) -> None:
    """``ssd:ParameterBindings`` with one inline parameter set of ``values``."""
    if not values:
        return
    bindings = ET.SubElement(component, _q("ssd", "ParameterBindings"))
    binding = ET.SubElement(bindings, _q("ssd", "ParameterBinding"))
    pv = ET.SubElement(binding, _q("ssd", "ParameterValues"))
    pset = ET.SubElement(pv, _q("ssv", "ParameterSet"), {"version": "1.0", "name": f"{name}_parameters"})
    params = ET.SubElement(pset, _q("ssv", "Parameters"))
    for key, value in values.items():
        p = ET.SubElement(params, _q("ssv", "Parameter"), {"name": key})
        _value(p, kinds[key], value)


def _scenario_name(scn) -> str:
    return Path(scn.path).stem if scn.path else "scenario"


TIMINGS = ("pyco", "jacobi")


@dataclass
class _Embedded:
    """One component of the SSD: its FMU, connectors and parameter values.

    ``inputs`` / ``outputs``: pyco's name of each input / output -> the FMU's connector (None:
    the FMU does not have it); ``delays``: input -> the FMU parameter that delays it;
    ``kinds``: FMU parameter (or input given a value) -> ``Real``, ``Integer``, ``Boolean``.
    """

    path: Path
    inputs: dict
    outputs: dict
    delays: dict
    kinds: dict
    values: dict


def _pyco_part(comp, where: str) -> _Embedded:
    """A pyco part as the part FMU of ``fmus/parts``."""
    from .parts import part_fmu_path, part_for, part_values

    try:
        part = part_for(comp)
    except KeyError:
        raise ExportError(f"{where}: {comp.name}: {type(comp).__name__} has no part FMU") from None
    path = part_fmu_path(part.model)
    if not path.is_file():
        raise ExportError(f"{where}: {comp.name}: the part FMU {path} is missing (run pyco build)")
    kinds = {p.name: p.kind for p in part.real_params() + part.int_params() + part.bool_params()}
    kinds.update({s.name: "Real" for s in part.inputs})
    return _Embedded(
        path,
        {s.name: s.name for s in part.inputs},
        {s.name: s.name for s in part.outputs},
        {s.name: f"{s.name}_delay" for s in part.inputs},
        kinds,
        part_values(comp),
    )


def self_timed(md) -> bool:
    """Whether an FMU's model description is a pyco part FMU's (``generationTool`` pyco, Real
    parameters ``period`` and ``offset``): it fires at ``offset + k period`` whatever base step
    an importer uses, and delays an input ``v`` by its parameter ``v_delay``."""
    params = {v.name for v in md.modelVariables if v.causality == "parameter" and v.type == "Real"}
    return (md.generationTool or "").startswith("pyco ") and {"period", "offset"} <= params


def _user_part(comp, where: str, base: float) -> _Embedded:
    """A part taken from a user's FMU (``fmu =``), embedded as it is: its variables are the
    connectors (``fmu_variables``), its parameters ``fmu_parameters``; refused (one line) when an
    SSP importer would not step it as pyco does."""
    md, label = comp.md, f"{where}: {comp.name}: the FMU {comp.path.name}"
    by_name = {v.name: v for v in md.modelVariables}
    kinds = {n: {"Enumeration": "Integer"}.get(v.type, v.type) for n, v in by_name.items()}
    values = dict(comp.parameters)
    if self_timed(md):  # it fires at its own period and offset: those pyco steps it at
        for key, own in (("period", comp.period), ("offset", comp.offset)):
            if key in values and float(values[key]) != own:
                raise ExportError(
                    f"{label}: fmu_parameters {key} = {values[key]!r}, but pyco steps the part at its {key} "
                    f"{own!r} s; an SSP importer would let it fire at its own {key} (expected {own!r} or unset)"
                )
        values.update(period=comp.period, offset=comp.offset)
    elif abs(comp.period - base) > 1e-12 * base or comp.offset != 0.0:
        raise ExportError(
            f"{label} is not self-timed (not a pyco part FMU): an SSP importer would step it at every base "
            f"step of {base:g} s, pyco steps it every {comp.period:g} s from {comp.offset:g} s; export the "
            "scenario with pyco's part, or give the part an FMU that keeps its own period"
        )
    names = comp.variables
    timed = self_timed(md)  # only a pyco part FMU's ``<input>_delay`` is known to be a delay
    delays = {i: f"{names[i]}_delay" for i in comp.inputs if timed and names[i] and f"{names[i]}_delay" in by_name}
    outputs = {o: names[o] for o in (*comp.outputs, *comp.extras)}
    return _Embedded(comp.path, {i: names[i] for i in comp.inputs}, outputs, delays, kinds, values)


#: the longest default base step of an export with the pyco timing (s): a Jacobi importer delivers
#: each link without delay (controller -> plant, ...) one base step late, which lengthens the loop's
#: delay by that step (docs/ssp.md measures its effect on the detection height)
PYCO_TIMING_MAX_STEP = 0.0005


#: what a part FMU accepts between a length (its period, offset, a delay) and a whole number j of
#: communication steps h: ``|x - j h| <= j FIT_TOL`` (s); one nanosecond, the resolution of
#: libcosim's clock (pyco/export/c/part/part_fmi2.c, ``FIT_TOL``)
FIT_TOL = 1e-9


def export_ticks(ticks_per_second: int, timing: str = "pyco", base_step: float | None = None) -> int:
    """The whole number k of base steps in the system's tick (``1 / ticks_per_second``).

    ``base_step`` (s), if given, must be the tick divided by a whole number k (within k
    :data:`FIT_TOL`).  By default the jacobi timing keeps the tick (k = 1: pyco's Jacobi exchange
    steps at it) and the pyco timing divides it by the k, from the smallest that makes it at most
    :data:`PYCO_TIMING_MAX_STEP` to twice that (excluded), whose step in whole nanoseconds misses the
    tick by the least (:func:`_tick_residual_ns`; 0 for a tick of whole nanoseconds, e.g. 10 ms: k = 20;
    1/60 s is not: k = 36, 462963 ns, 4/3 ns per tick, against 8/3 ns at k = 34).

    >>> export_ticks(100), export_ticks(100, "jacobi"), export_ticks(100, base_step=0.005), export_ticks(60)
    (20, 1, 2, 36)
    """
    n = int(ticks_per_second)
    if base_step is None:
        if timing == "jacobi":
            return 1
        k0 = max(1, math.ceil(1.0 / (n * PYCO_TIMING_MAX_STEP) - 1e-9))
        return min(range(k0, 2 * k0), key=lambda k: (_tick_residual_ns(n, k), k))
    if not (isinstance(base_step, (int, float)) and math.isfinite(base_step) and base_step > 0):
        raise BaseStepError(f"got {base_step!r}, expected a positive number of seconds")
    k = round(1.0 / (n * base_step)) if base_step * n > 1e-12 else 0
    if k < 1 or abs(1.0 / n - k * base_step) > k * FIT_TOL + 1e-15:
        raise BaseStepError(
            f"got {base_step:g} s, expected the scenario's tick 1/{n} s divided by a whole number "
            f"(e.g. {1.0 / n:g} s or {1.0 / (10 * n):g} s): every period, offset and delay must stay a whole "
            "number of base steps"
        )
    return k


def _tick_residual_ns(ticks_per_second: int, k: int):
    """How far k base steps of whole nanoseconds (the tick / k, rounded) miss the tick, in ns."""
    from fractions import Fraction

    tick = Fraction(10**9, ticks_per_second)
    return abs(tick - k * round(tick / k))


def export_base_step(ticks_per_second: int, timing: str = "pyco", base_step: float | None = None) -> float:
    """The SSD's base step (s): ``base_step`` as given, else the tick divided by
    :func:`export_ticks`, in whole nanoseconds -- the step libcosim's integer-nanosecond clock
    represents exactly (it truncates any other to whole nanoseconds) and FMPy's ``t += h`` takes as
    written, so both importers run on the same grid.

    >>> export_base_step(100), export_base_step(60), export_base_step(60, "jacobi")
    (0.0005, 0.000462963, 0.016666667)
    """
    k = export_ticks(ticks_per_second, timing, base_step)
    if base_step is not None:
        return float(base_step)
    return round(1e9 / (int(ticks_per_second) * k)) / 1e9


def _libcosim_clock(h: float, steps: int):
    """libcosim's communication points: whole nanoseconds, ``n h_ns``, as seconds."""
    import numpy as np

    h_ns = int(h * 1e9 + 1e-6)  # libcosim truncates the base step to whole nanoseconds
    return np.arange(steps + 1, dtype=np.int64) * h_ns / 1e9


def _fmpy_clock(h: float, steps: int):
    """FMPy's ``simulate_ssp`` communication points: ``t += h`` from 0 (numpy's accumulate adds in order)."""
    import numpy as np

    t = np.empty(steps + 1)
    t[0] = 0.0
    t[1:] = np.full(steps, h)
    return np.add.accumulate(t)


def timing_error(system, base: float, end_time: float) -> dict[str, float]:
    """The largest distance (s) between a tick of a part (``offset + k period`` up to ``end_time``)
    and the communication point at which its part FMU acts on it (the first at or after
    ``tick - base / 2``, pyco/export/c/part/part_fmi2.c), on libcosim's clock and on FMPy's."""
    import numpy as np

    steps = int(math.ceil(end_time / base)) + 1
    out = {}
    for tool, clock in (("libcosim", _libcosim_clock), ("FMPy", _fmpy_clock)):
        t = clock(base, steps)
        worst = 0.0
        for comp in system.components:
            ticks = comp.offset + np.arange(int(end_time / comp.period) + 1) * comp.period
            ticks = ticks[ticks <= end_time]
            at = np.minimum(np.searchsorted(t, ticks - base / 2, "left"), len(t) - 1)
            worst = max(worst, float(np.max(np.abs(t[at] - ticks))) if len(ticks) else 0.0)
        out[tool] = worst
    return out


def _plan(scn, timing="pyco", base_step=None):
    """The system of a scenario as SSP pieces and the export's ticks per second; every refusal
    happens here, before writing."""
    from ..scenario import build

    if timing not in TIMINGS:
        raise ExportError(f"timing: got {timing!r}, expected one of {', '.join(TIMINGS)}")
    where = scn.where
    if scn.observer.kind != "ideal":
        raise ExportError(
            f'{where}: [observer] kind: got "{scn.observer.kind}", expected "ideal": the camera '
            "(rendering and OpenCV flow) is not an FMU; export the scenario with the ideal observer "
            '(--set observer.kind="ideal" and its noise_std)'
        )
    system = build(scn)
    plant = system.plant
    plant_fmu = Path(plant.path)
    if scn.plant.fmi_version == "3" and plant_fmu.parent.name == "fmi3":
        plant_fmu = plant_fmu.parent.parent / "fmi2" / plant_fmu.name  # SSP importers take FMI 2
    base = export_base_step(system.ticks_per_second, timing, base_step)
    parts = {}
    for comp in system.components:
        user = type(comp).__name__ == "FmuPart"
        parts[comp.name] = _user_part(comp, where, base) if user else _pyco_part(comp, where)
    for con in system.connections:
        _plan_connection(con, parts, where, base if timing == "pyco" else 0.0)
    _first_samples(system, parts)
    for tgt, value in system.input_constants.items():
        comp, inp = tgt.split(".")
        connector = parts[comp].inputs.get(inp)
        if connector is not None:  # (a user's FMU without that input: mapped to "")
            parts[comp].values[connector] = value
            parts[comp].kinds[connector] = "Real"
    return system, plant_fmu, parts, base


#: the parameters of a part FMU that give its first sample from the plant's initial outputs:
#: model -> (flag, {parameter: plant output})
_FIRST_SAMPLE = {
    "IdealObserver": ("has_start", {"z_start": "z", "vz_start": "vz", "vx_start": "vx"}),
    "Envelope": ("has_z_start", {"z_start_value": "z"}),
}


def _first_samples(system, parts) -> None:
    """The first sample of the observer and of the envelope from the plant's initial outputs (what
    pyco's parts sample at t = 0), not from inputs an importer may leave at 0 before its first step
    (FMPy's ``simulate_ssp`` does): for each such pyco part whose first sample is at t = 0."""
    wanted = {
        c.name: _FIRST_SAMPLE[parts[c.name].path.stem]
        for c in system.components
        if type(c).__name__ != "FmuPart" and parts[c.name].path.stem in _FIRST_SAMPLE and c.offset == 0
    }
    if not wanted:
        return
    plant = system.plant
    plant.start(0.0)
    try:
        initial = dict(zip(plant.outputs, plant.get_outputs(0.0), strict=True))
    finally:
        plant.close()
    for cname, (flag, params) in wanted.items():
        part = parts[cname]
        for param, output in params.items():
            part.values[param], part.kinds[param] = float(initial.get(output, 0.0)), "Real"
        part.values[flag], part.kinds[flag] = True, "Boolean"


def _plan_connection(con, parts, where: str, lag: float) -> None:
    """A connection's delay as the receiver's parameter; a link the receiver or source cannot carry is refused."""
    (target, inp), (source, out) = con.target.split("."), con.source.split(".")
    if con.delay > 0 and target == "plant":
        raise ExportError(
            f"{where}: [controller] actuator_delay: got {con.delay!r} s, expected 0 for pyco export "
            "(a delay into the plant FMU is not exported)"
        )
    if source in parts and parts[source].outputs.get(out) is None:
        raise ExportError(
            f'{where}: {source}: the FMU {parts[source].path.name} has no {out} (fmu_variables {out} = ""), '
            f"which {con.target} reads: pyco fills it in its run, an SSP importer cannot"
        )
    if con.delay > 0:
        # pyco timing: the Jacobi lag of one base step is taken off the delay, so the receiver
        # reads the source's sample of t - delay, visible one base step after it was taken
        receiver = parts[target]
        if inp not in receiver.delays:
            raise ExportError(
                f"{where}: {target}: the FMU {receiver.path.name} cannot take the {con.delay:g} s delay of its "
                f"input {inp}: an SSP connection has no delay, a pyco part FMU delays an input v by its parameter "
                f"v_delay, this FMU has no parameter {receiver.inputs[inp]}_delay; export the scenario with pyco's part"
            )
        receiver.values[receiver.delays[inp]] = con.delay - lag
        receiver.kinds[receiver.delays[inp]] = "Real"


#: the units of the signals whose unit is the loop's, by loop: the covariance monitor's thrust
#: input, the gain, the covariance and its set point, the adaptive gain's integral gain i (the part
#: FMUs that serve both loops declare them without a unit; the SSD's connectors carry these)
LOOP_UNITS = {
    "thrust": {"thrust": "N", "gain": "m/s", "cov": "N/s", "i": "s/N"},
    "velocity": {"thrust": "m/s", "gain": "m", "cov": "m/s2", "i": "s2/m"},
}
_LOOP_KIND = {
    "thrust": "thrust",
    "gain": "gain",
    "gain_state": "gain",
    "detection_gain": "gain",
    "cov": "cov",
    "cov_ref": "cov",
    "cov_error": "cov",
    "i": "i",
}


def _loop(system) -> dict[str, str]:
    """The units of the system's loop (:data:`LOOP_UNITS`): a velocity loop with the robot's velocity
    controller, else a thrust loop."""
    velocity = any(type(c).__name__ == "VelocityController" for c in system.components)
    return LOOP_UNITS["velocity" if velocity else "thrust"]


def _declared_units(path: Path) -> dict[str, str]:
    """The unit each variable of an FMU declares ("" for none)."""
    from fmpy import read_model_description

    return {v.name: v.unit or "" for v in read_model_description(str(path)).modelVariables}


def _connector_unit(declared: dict, connector: str, signal: str, loop: dict) -> str:
    """A connector's unit: its FMU variable's, or where that declares none, the loop's for the signal."""
    return declared.get(connector) or loop.get(_LOOP_KIND.get(signal, ""), "")


def _units_element(root, units) -> None:
    """``ssd:Units``: every unit a connector names, with its SI base units."""
    from .description import si_base_units

    if not units:
        return
    el = ET.SubElement(root, _q("ssd", "Units"))
    for name in sorted(units):
        exps, factor = si_base_units(name)
        unit = ET.SubElement(el, _q("ssc", "Unit"), {"name": name})
        attrs = {b: str(e) for b, e in exps.items()}
        if factor != 1.0:
            attrs["factor"] = repr(factor)
        ET.SubElement(unit, _q("ssc", "BaseUnit"), attrs)


def _resource(resources: dict, path: Path, cname: str) -> str:
    """The archive name of an FMU: ``resources/<file>``, or ``resources/<component>_<file>``
    when another FMU of that file name is already there."""
    arc = f"resources/{path.name}"
    if arc in resources and Path(resources[arc]).read_bytes() != path.read_bytes():
        arc = f"resources/{cname}_{path.name}"
    resources[arc] = path
    return arc


def system_description(
    scn, timing: str = "pyco", base_step: float | None = None
) -> tuple[bytes, dict[str, Path], float, tuple[str, ...], dict[str, float]]:
    """``SystemStructure.ssd`` of a scenario, the FMUs it names (resource -> file), its base step
    (:func:`export_base_step`), its component names and its :func:`timing_error` over the run."""
    from .. import __version__

    system, plant_fmu, parts, base = _plan(scn, timing, base_step)
    name = _scenario_name(scn)
    root = ET.Element(_q("ssd", "SystemStructureDescription"), {"name": name, "version": "1.0"})
    sys_el = ET.SubElement(
        root,
        _q("ssd", "System"),
        {
            "name": name,
            "description": f"{scn.run.name or name}: exported by pyco {__version__} from {scn.where}",
        },
    )
    elements = ET.SubElement(sys_el, _q("ssd", "Elements"))
    resources = {f"resources/{plant_fmu.name}": plant_fmu}
    connected_inputs = {c.target for c in system.connections}
    loop, used_units = _loop(system), set()

    def component(cname, source, path, outputs, inputs):
        """``outputs``, ``inputs``: (connector, pyco signal) pairs."""
        el = ET.SubElement(
            elements,
            _q("ssd", "Component"),
            {"name": cname, "source": source, "type": "application/x-fmu-sharedlibrary"},
        )
        connectors = ET.SubElement(el, _q("ssd", "Connectors"))
        declared = _declared_units(path)
        for kind, pairs in (("input", inputs), ("output", outputs)):
            for n, signal in pairs:
                c = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": n, "kind": kind})
                unit = _connector_unit(declared, n, signal, loop)
                ET.SubElement(c, _q("ssc", "Real"), {"unit": unit} if unit else {})
                if unit:
                    used_units.add(unit)
        return el

    plant = system.plant
    el = component(
        "plant",
        f"resources/{plant_fmu.name}",
        plant_fmu,
        [(o, o) for o in plant.outputs],
        [(i, i) for i in plant.inputs if f"plant.{i}" in connected_inputs],
    )
    plant_values = dict(scn.plant.parameters)
    _parameters(el, "plant", plant_values, dict.fromkeys(plant_values, "Real"))
    for cname, part in parts.items():
        el = component(
            cname,
            _resource(resources, part.path, cname),
            part.path,
            [(c, o) for o, c in part.outputs.items() if c is not None],
            [(c, i) for i, c in part.inputs.items() if c is not None and f"{cname}.{i}" in connected_inputs],
        )
        _parameters(el, cname, part.values, part.kinds)
    conns = ET.SubElement(sys_el, _q("ssd", "Connections"))
    for con in system.connections:
        (tc, ti), (sc, so) = con.target.split("."), con.source.split(".")
        ti = parts[tc].inputs[ti] if tc in parts else ti
        so = parts[sc].outputs[so] if sc in parts else so
        ET.SubElement(
            conns,
            _q("ssd", "Connection"),
            {"startElement": sc, "startConnector": so, "endElement": tc, "endConnector": ti},
        )
    _units_element(root, used_units)
    exp = ET.SubElement(root, _q("ssd", "DefaultExperiment"), {"startTime": "0", "stopTime": _number(scn.run.end_time)})
    ann = ET.SubElement(ET.SubElement(exp, _q("ssd", "Annotations")), _q("ssc", "Annotation"))
    ann.set("type", "com.opensimulationplatform")
    algo = ET.SubElement(ann, _q("osp", "Algorithm"))
    ET.SubElement(algo, _q("osp", "FixedStepAlgorithm"), {"baseStepSize": _number(base)})
    ET.indent(root)
    xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    return xml, resources, base, ("plant", *parts), timing_error(system, base, scn.run.end_time)


def export_ssp(scn, out_dir, timing: str = "pyco", base_step: float | None = None) -> ExportedSSP:
    """Write ``out_dir/<scenario>.ssp`` (atomically) and return what was written.

    Raises
    ------
    ExportError
        A camera scenario, a part without an FMU, a delay into the plant (nothing written).
    """
    return write_ssp(scn, out_dir, system_description(scn, timing, base_step))


def write_ssp(scn, out_dir, description) -> ExportedSSP:
    """Write ``out_dir/<scenario>.ssp`` (atomically) from the scenario's :func:`system_description`
    (made first, so that every refusal comes before the output folder is touched)."""
    xml, resources, base, components, errors = description
    out_dir = Path(out_dir)
    target = out_dir / f"{_scenario_name(scn)}.ssp"
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=f".{target.name}.", suffix=".partial")
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr(zipfile.ZipInfo("SystemStructure.ssd", date_time=_ZIP_DATE), xml, zipfile.ZIP_DEFLATED)
            for arc, path in sorted(resources.items()):
                zf.writestr(zipfile.ZipInfo(arc, date_time=_ZIP_DATE), path.read_bytes(), zipfile.ZIP_STORED)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError) and exc.filename in (None, tmp):  # name the archive asked for
            exc.filename = str(target)
        raise
    return ExportedSSP(target, components, base, tuple(sorted(resources)), errors)


def fmpy_parameters(ssp):
    """The parameter bindings of an exported SSD as FMPy's ``simulate_ssp`` takes them.

    FMPy (0.3.32) does not apply an SSD's ``ssd:ParameterBindings`` itself and reads a
    Boolean value ``"false"`` as true; this returns one ``fmpy.ssp.ssd.ParameterSet`` with
    every binding named ``component.variable``, Booleans as 0/1, to pass as
    ``simulate_ssp(..., parameter_set=fmpy_parameters(ssp))``.
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    out = ParameterSet(name="bindings")
    for comp in read_ssd(str(ssp)).system.elements:
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    q = Parameter(name=f"{comp.name}.{p.name}")
                    q.type = p.type
                    q.value = float(p.value == "true") if p.type == "Boolean" else p.value
                    out.parameters.append(q)
    return out
