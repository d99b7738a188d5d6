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
    the scenario under pyco's ``[run] exchange = "jacobi"`` semantics.  The base step is
    the system's tick, in the form libcosim reads
    (``ssd:DefaultExperiment`` / ``ssc:Annotation type="com.opensimulationplatform"`` /
    ``osp:Algorithm`` / ``osp:FixedStepAlgorithm baseStepSize``).
``resources/<Model>.fmu``
    the plant's FMI 2.0 FMU and the part FMUs (``fmus/parts``).

The XML is written with :mod:`xml.etree.ElementTree` under the prefixes the standard uses
(``ssd``, ``ssc``, ``ssv``; libcosim reads the prefixed names).  The archive is written
atomically; every check (camera, a part without an FMU, a delay into the plant) runs
before anything is written.

``docs/ssp.md`` describes the layout, the semantics and their measured difference to pyco.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import PycoError

__all__ = ["NS", "TIMINGS", "ExportError", "ExportedSSP", "system_description", "export_ssp", "fmpy_parameters"]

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


@dataclass(frozen=True)
class ExportedSSP:
    """What :func:`export_ssp` wrote."""

    path: Path
    components: tuple[str, ...]
    base_step: float
    fmus: tuple[str, ...]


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


def _plan(scn, timing="pyco"):
    """The system of a scenario as SSP pieces; every refusal happens here, before writing."""
    from ..scenario import build
    from .parts import part_fmu_path, part_for, part_values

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
    parts = {}
    for comp in system.components:
        if type(comp).__name__ == "FmuPart":
            raise ExportError(
                f"{where}: {comp.name}: a part taken from an FMU ({comp.path.name}) is not exported; "
                "export the scenario with pyco's part"
            )
        try:
            part = part_for(comp)
        except KeyError:
            raise ExportError(f"{where}: {comp.name}: {type(comp).__name__} has no part FMU") from None
        path = part_fmu_path(part.model)
        if not path.is_file():
            raise ExportError(f"{where}: {comp.name}: the part FMU {path} is missing (run pyco build)")
        parts[comp.name] = (comp, part, part_values(comp), path)
    for con in system.connections:
        if con.delay > 0 and con.target.split(".")[0] == "plant":
            raise ExportError(
                f"{where}: [controller] actuator_delay: got {con.delay!r} s, expected 0 for pyco export "
                "(a delay into the plant FMU is not exported)"
            )
        target, inp = con.target.split(".")
        if con.delay > 0:
            # pyco timing: the Jacobi lag of one base step is taken off the delay, so the receiver
            # reads the source's sample of t - delay, visible one base step after it was taken
            lag = 1.0 / system.ticks_per_second if timing == "pyco" else 0.0
            parts[target][2][f"{inp}_delay"] = con.delay - lag
    for tgt, value in system.input_constants.items():
        comp, inp = tgt.split(".")
        parts[comp][2][inp] = value
    return system, plant_fmu, parts


def system_description(scn, timing: str = "pyco") -> tuple[bytes, dict[str, Path], float, tuple[str, ...]]:
    """``SystemStructure.ssd`` of a scenario, the FMUs it names (resource -> file), its base step
    and its component names."""
    from fractions import Fraction

    from .. import __version__

    system, plant_fmu, parts = _plan(scn, timing)
    name = _scenario_name(scn)
    base = Fraction(1, system.ticks_per_second)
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

    def component(cname, source, outputs, inputs):
        el = ET.SubElement(
            elements,
            _q("ssd", "Component"),
            {"name": cname, "source": source, "type": "application/x-fmu-sharedlibrary"},
        )
        connectors = ET.SubElement(el, _q("ssd", "Connectors"))
        for n in inputs:
            c = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": n, "kind": "input"})
            ET.SubElement(c, _q("ssc", "Real"))
        for n in outputs:
            c = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": n, "kind": "output"})
            ET.SubElement(c, _q("ssc", "Real"))
        return el

    plant = system.plant
    el = component(
        "plant",
        f"resources/{plant_fmu.name}",
        list(plant.outputs),
        [i for i in plant.inputs if f"plant.{i}" in connected_inputs],
    )
    plant_values = dict(scn.plant.parameters)
    _parameters(el, "plant", plant_values, dict.fromkeys(plant_values, "Real"))
    for cname, (_comp, part, values, path) in parts.items():
        resources[f"resources/{path.name}"] = path
        el = component(
            cname,
            f"resources/{path.name}",
            [s.name for s in part.outputs],
            [s.name for s in part.inputs if f"{cname}.{s.name}" in connected_inputs],
        )
        kinds = {p.name: p.kind for p in part.real_params() + part.int_params() + part.bool_params()}
        kinds.update({s.name: "Real" for s in part.inputs})
        _parameters(el, cname, values, kinds)
    conns = ET.SubElement(sys_el, _q("ssd", "Connections"))
    for con in system.connections:
        (tc, ti), (sc, so) = con.target.split("."), con.source.split(".")
        ET.SubElement(
            conns,
            _q("ssd", "Connection"),
            {"startElement": sc, "startConnector": so, "endElement": tc, "endConnector": ti},
        )
    exp = ET.SubElement(root, _q("ssd", "DefaultExperiment"), {"startTime": "0", "stopTime": _number(scn.run.end_time)})
    ann = ET.SubElement(ET.SubElement(exp, _q("ssd", "Annotations")), _q("ssc", "Annotation"))
    ann.set("type", "com.opensimulationplatform")
    algo = ET.SubElement(ann, _q("osp", "Algorithm"))
    ET.SubElement(algo, _q("osp", "FixedStepAlgorithm"), {"baseStepSize": _number(float(base))})
    ET.indent(root)
    xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    return xml, resources, float(base), ("plant", *parts)


def export_ssp(scn, out_dir, timing: str = "pyco") -> ExportedSSP:
    """Write ``out_dir/<scenario>.ssp`` (atomically) and return what was written.

    Raises
    ------
    ExportError
        A camera scenario, a part without an FMU, a delay into the plant (nothing written).
    """
    xml, resources, base, components = system_description(scn, timing)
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
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return ExportedSSP(target, components, base, tuple(sorted(resources)))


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
