"""``modelDescription.xml`` (FMI 2.0 and 3.0) and ``buildDescription.xml`` (FMI 3.0).

Value references: 0 is ``time`` (the independent variable), then the
parameters, inputs, states, state derivatives, outputs and event indicators
(local variables), in that order —
the layout of the glue's value array (``pyco/export/c/model.h``).  The
variables are listed in value-reference order.  FMI 3 requires the
independent variable; the FMI 2 description leaves it out (it is optional
there, and the FMI Library used by libcosim rejects an independent variable
without a start value), so an FMI 2 index is the value reference.
"""

from __future__ import annotations

import re
from xml.sax.saxutils import quoteattr

from .modelica import ExplicitModel, Variable

__all__ = [
    "model_description",
    "build_description",
    "dependencies",
    "si_base_units",
    "unit_definitions",
    "LOG_CATEGORIES",
]

#: log categories of the glue (pyco/export/c/instance.c)
LOG_CATEGORIES = [
    ("logStatusError", "Errors: illegal call sequences, invalid arguments, failed steps"),
    ("logStatusWarning", "Warnings"),
    ("logCalls", "Trace of the FMI function calls (debug logging)"),
]

_SI = {  # symbol -> exponents of (kg, m, s, A, K, mol, cd, rad)
    "kg": {"kg": 1},
    "g": {"kg": 1},
    "m": {"m": 1},
    "s": {"s": 1},
    "A": {"A": 1},
    "K": {"K": 1},
    "mol": {"mol": 1},
    "cd": {"cd": 1},
    "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Hz": {"s": -1},
    "1": {},
}
_FACTOR = {"g": 1e-3}
_BASE_ORDER = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def si_base_units(unit: str) -> tuple[dict[str, int], float]:
    """Exponents of the SI base units and the factor of a Modelica unit string.

    >>> si_base_units("N.s/m")
    ({'kg': 1, 's': -1}, 1.0)
    """
    exps: dict[str, int] = {}
    factor = 1.0
    parts = unit.split("/")
    for k, part in enumerate(parts):
        sign = 1 if k == 0 else -1
        for token in part.split("."):
            m = re.fullmatch(r"([A-Za-z]+|1)(-?\d+)?", token.strip())
            if not m or m.group(1) not in _SI:
                raise ValueError(f"unit {unit!r}: unknown unit symbol {token!r}")
            power = sign * int(m.group(2) or 1)
            for base, e in _SI[m.group(1)].items():
                exps[base] = exps.get(base, 0) + e * power
            factor *= _FACTOR.get(m.group(1), 1.0) ** power
    return {b: exps[b] for b in _BASE_ORDER if exps.get(b)}, factor


def _fmt(x: float) -> str:
    x = float(x)
    return str(int(x)) if x.is_integer() and abs(x) < 1e15 else repr(x)


def dependencies(model: ExplicitModel) -> dict[str, list[str]]:
    """Names of the knowns (time, states, inputs) each derivative, output and event indicator
    depends on (on any branch of the kinks)."""
    import casadi as ca

    ode = model.ode
    t, x, u, p, mode = ode.sx_in()
    xdot, y, z = ode.call([t, x, u, p, mode])
    knowns = (
        [("time", t)]
        + [(v.name, x[i]) for i, v in enumerate(model.states)]
        + [(v.name, u[i]) for i, v in enumerate(model.inputs)]
    )
    result = {}
    unknowns = (
        [(v.name, xdot[i]) for i, v in enumerate(model.derivatives)]
        + [(v.name, y[i]) for i, v in enumerate(model.outputs)]
        + [(v.name, z[i]) for i, v in enumerate(model.indicators)]
    )
    for name, expr in unknowns:
        result[name] = [k for k, sym in knowns if ca.depends_on(expr, sym)]
    for v in model.states:  # a state output depends on itself only
        result[v.name] = [v.name]
    return result


def _units(model: ExplicitModel) -> list[str]:
    return unit_definitions({v.unit for v in model.variables if v.unit} | {"s"})


def unit_definitions(units) -> list[str]:
    """``<UnitDefinitions>`` of a model description: each unit with its SI ``BaseUnit``."""
    names = sorted(units)
    lines = ["  <UnitDefinitions>"]
    for name in names:
        exps, factor = si_base_units(name)
        attrs = " ".join(f'{b}="{e}"' for b, e in exps.items())
        if factor != 1.0:
            attrs += f' factor="{factor!r}"'
        lines.append(f"    <Unit name={quoteattr(name)}>")
        lines.append(f"      <BaseUnit {attrs}/>" if attrs else "      <BaseUnit/>")
        lines.append("    </Unit>")
    lines.append("  </UnitDefinitions>")
    return lines


def _experiment(model: ExplicitModel) -> str:
    from .codegen import DEFAULT_TOLERANCE

    e = model.experiment
    attrs = [f'startTime="{_fmt(e.get("StartTime", 0.0))}"']
    if "StopTime" in e:
        attrs.append(f'stopTime="{_fmt(e["StopTime"])}"')
    attrs.append(f'tolerance="{e.get("Tolerance", DEFAULT_TOLERANCE)!r}"')
    if "Interval" in e:
        attrs.append(f'stepSize="{_fmt(e["Interval"])}"')
    return f"  <DefaultExperiment {' '.join(attrs)}/>"


def _solver_note() -> str:
    from .codegen import DEFAULT_TOLERANCE

    return (
        " Co-Simulation: inputs are held constant over a communication step (zero-order "
        "hold); the states are integrated by an embedded Dormand-Prince 5(4) Runge-Kutta "
        "method with error control, relative and absolute tolerance = the experiment "
        f"tolerance given by the master (default {DEFAULT_TOLERANCE:g}), landing exactly on "
        "the end of the step."
    )


def _generation_tool() -> str:
    import casadi
    import pymoca

    from .._version import __version__

    return f"pyco {__version__} (pymoca {pymoca.__version__}, CasADi {casadi.__version__})"


def _variable_rows(model: ExplicitModel):
    """(value reference, Variable, causality, variability, initial) in value-reference order."""
    rows: list[tuple[int, Variable, str, str, str | None]] = [
        (0, Variable("time", "time", "s", "Simulation time"), "independent", "continuous", None)
    ]
    for vr, v in enumerate(model.variables, start=1):
        if v.kind == "parameter":
            rows.append((vr, v, "parameter", "fixed", "exact"))
        elif v.kind == "input":
            rows.append((vr, v, "input", "continuous", None))
        elif v.kind == "indicator":
            rows.append((vr, v, "local", "continuous", "calculated"))
        elif v.kind == "output" or (v.kind == "state" and "." not in v.name):
            rows.append((vr, v, "output", "continuous", "calculated"))
        else:
            rows.append((vr, v, "local", "continuous", "calculated"))
    return rows


def model_description(model: ExplicitModel, fmi_version: int, token: str, source_files: list[str]) -> str:
    """The ``modelDescription.xml`` text of ``model`` for FMI ``fmi_version`` (2 or 3)."""
    rows = _variable_rows(model)
    if fmi_version == 2:
        rows = [r for r in rows if r[2] != "independent"]
    vr_of = {v.name: vr for vr, v, *_ in rows}
    index_of = {v.name: i for i, (_, v, *_) in enumerate(rows, start=1)}
    deps = dependencies(model)
    description = model.description.rstrip(".") + "." + _solver_note()
    tool = _generation_tool()
    out = ['<?xml version="1.0" encoding="UTF-8"?>']
    caps = 'canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"'
    if fmi_version == 2:
        out.append(
            f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(model.qualified_name)} '
            f"guid={quoteattr(token)} description={quoteattr(description)} "
            f'generationTool={quoteattr(tool)} variableNamingConvention="structured" '
            f'numberOfEventIndicators="{len(model.indicators)}">'
        )
        files = "".join(f"\n      <File name={quoteattr(f)}/>" for f in source_files if f.endswith(".c"))
        out.append(
            f'  <ModelExchange modelIdentifier="{model.name}" '
            f'completedIntegratorStepNotNeeded="true" {caps}>'
            f"\n    <SourceFiles>{files.replace(chr(10), chr(10) + '  ')}\n    </SourceFiles>"
            "\n  </ModelExchange>"
        )
        out.append(
            f'  <CoSimulation modelIdentifier="{model.name}" '
            f'canHandleVariableCommunicationStepSize="true" {caps}>'
            f"\n    <SourceFiles>{files.replace(chr(10), chr(10) + '  ')}\n    </SourceFiles>"
            "\n  </CoSimulation>"
        )
    else:
        caps3 = 'canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true"'
        out.append(
            f'<fmiModelDescription fmiVersion="3.0" modelName={quoteattr(model.qualified_name)} '
            f"instantiationToken={quoteattr(token)} description={quoteattr(description)} "
            f'generationTool={quoteattr(tool)} variableNamingConvention="structured">'
        )
        out.append(f'  <ModelExchange modelIdentifier="{model.name}" needsCompletedIntegratorStep="false" {caps3}/>')
        out.append(
            f'  <CoSimulation modelIdentifier="{model.name}" '
            f'canHandleVariableCommunicationStepSize="true" hasEventMode="false" {caps3}/>'
        )
    out += _units(model)
    out.append("  <LogCategories>")
    for name, text in LOG_CATEGORIES:
        out.append(f"    <Category name={quoteattr(name)} description={quoteattr(text)}/>")
    out.append("  </LogCategories>")
    out.append(_experiment(model))
    out.append("  <ModelVariables>")
    for vr, v, causality, variability, initial in rows:
        attrs = [f"name={quoteattr(v.name)}", f'valueReference="{vr}"']
        if v.description:
            attrs.append(f"description={quoteattr(v.description)}")
        attrs += [f'causality="{causality}"', f'variability="{variability}"']
        if initial:
            attrs.append(f'initial="{initial}"')
        type_attrs = []
        if v.unit:
            type_attrs.append(f"unit={quoteattr(v.unit)}")
        if v.state:
            of_state = index_of[v.state] if fmi_version == 2 else vr_of[v.state]
            type_attrs.append(f'derivative="{of_state}"')
        if v.min is not None:
            type_attrs.append(f'min="{v.min!r}"')
        if v.max is not None:
            type_attrs.append(f'max="{v.max!r}"')
        if v.start is not None:
            type_attrs.append(f'start="{v.start!r}"')
        if fmi_version == 2:
            out.append(f"    <!-- index {index_of[v.name]} -->")
            out.append(f"    <ScalarVariable {' '.join(attrs)}>")
            out.append(f"      <Real {' '.join(type_attrs)}/>".replace("<Real />", "<Real/>"))
            out.append("    </ScalarVariable>")
        else:
            out.append(f"    <Float64 {' '.join(attrs + type_attrs)}/>")
    out.append("  </ModelVariables>")

    def ref(name):
        return str(index_of[name] if fmi_version == 2 else vr_of[name])

    def dep(name):
        return " ".join(sorted((ref(k) for k in deps[name] if k in vr_of), key=int))

    outputs = [v for _, v, causality, *_ in rows if causality == "output"]
    initial_unknowns = [v for _, v, causality, _, initial in rows if initial == "calculated" and v.kind != "indicator"]
    out.append("  <ModelStructure>")
    if fmi_version == 2:
        out.append("    <Outputs>")
        out += [f'      <Unknown index="{ref(v.name)}" dependencies="{dep(v.name)}"/>' for v in outputs]
        out.append("    </Outputs>")
        out.append("    <Derivatives>")
        out += [f'      <Unknown index="{ref(v.name)}" dependencies="{dep(v.name)}"/>' for v in model.derivatives]
        out.append("    </Derivatives>")
        out.append("    <InitialUnknowns>")
        out += [f'      <Unknown index="{ref(v.name)}"/>' for v in initial_unknowns]
        out.append("    </InitialUnknowns>")
    else:
        out += [f'    <Output valueReference="{ref(v.name)}" dependencies="{dep(v.name)}"/>' for v in outputs]
        out += [
            f'    <ContinuousStateDerivative valueReference="{ref(v.name)}" dependencies="{dep(v.name)}"/>'
            for v in model.derivatives
        ]
        out += [f'    <InitialUnknown valueReference="{ref(v.name)}"/>' for v in initial_unknowns]
        out += [
            f'    <EventIndicator valueReference="{ref(v.name)}" dependencies="{dep(v.name)}"/>'
            for v in model.indicators
        ]
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def build_description(model: ExplicitModel, source_files: list[str]) -> str:
    """``sources/buildDescription.xml`` of an FMI 3 source-code FMU."""
    files = "\n".join(f"      <SourceFile name={quoteattr(f)}/>" for f in source_files if f.endswith(".c"))
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<fmiBuildDescription fmiVersion="3.0">\n'
        f'  <BuildConfiguration modelIdentifier="{model.name}" '
        'description="Compile every source file into one shared library; link libm">\n'
        '    <SourceFileSet language="C99">\n'
        f"{files}\n"
        "    </SourceFileSet>\n"
        '    <Library name="m" description="C math library"/>\n'
        "  </BuildConfiguration>\n"
        "</fmiBuildDescription>\n"
    )
