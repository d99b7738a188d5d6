"""The plant of a scenario: its FMU, and the names under which pyco's parts read it.

pyco's parts read a plant by the names of the shipped models (modelica/QuadrotorOF): the
inputs ``thrust`` (or ``vz_cmd``; ``thrust_x`` of the planar plant), the outputs ``z``,
``vz``, ``thrust_effective``, ..., the parameters ``m``, ``g``, ``z0``, ...  Those names are
read from the shipped FMUs themselves (:func:`pyco_names`), so they have one definition.

A plant FMU from another tool (Dymola, OpenModelica, Simulink, pythonfmu) names them its own
way.  ``[plant] fmu_variables`` maps pyco's signal to the FMU's variable
(``{z = "altitude", thrust = "F_thrust"}``); ``[plant] fmu_parameters`` maps pyco's
parameter to the FMU's (``{m = "mass"}``) or gives the value of one the FMU does not expose
(``{A = 0.04}``: pyco's parts use it; the FMU keeps its own).  ``[plant] parameters`` then
takes pyco's name of a mapped parameter (so ``plant.parameters.z0`` sweeps any plant), or
the FMU's own name of one that is not mapped.  A mapped FMU variable is read by pyco's name
only; an FMU variable whose name is the pyco name of a mapped signal or parameter is not read.

Every mapping error is one line naming the FMU and the variable (:class:`PlantMapError`):
an unknown pyco name, an FMU variable that is missing or of another type or causality, two
pyco names on one variable, a value for a parameter the FMU has, and a plant without the
signals the loop needs (``z`` and ``vz``, and ``thrust`` or ``vz_cmd``) or without the gravity
``g`` its parts read.

Model Exchange: pyco's master steps a plant as Co-Simulation (the FMU's own solver); a
plant FMU with Model Exchange only is refused in one line (pyco integrates a Model Exchange
FMU in its analyses, :mod:`pyco.analysis.linearize`, not in a run).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

from ..errors import PycoError

#: the types of a real variable (FMI 2 and FMI 3)
REAL = ("Real", "Float64")
#: the plant signals every loop reads
REQUIRED_OUTPUTS = ("z", "vz")
#: a plant takes one of these commands
COMMANDS = ("thrust", "vz_cmd")
#: the plant parameters every loop reads (the efference copy's gravity; the mass has [controller] mass beside it)
REQUIRED_PARAMETERS = ("g",)


class PlantMapError(PycoError):
    """A plant FMU whose names cannot be mapped to pyco's (one line); ``key`` is the
    ``[plant]`` key it concerns (``fmu``, ``fmu_variables`` or ``fmu_parameters``)."""

    def __init__(self, message: str, key: str = "fmu_variables"):
        super().__init__(message)
        self.key = key


@functools.lru_cache(maxsize=1)
def pyco_names() -> dict[str, tuple[str, ...]]:
    """pyco's plant names by causality (``input``, ``output``, ``parameter``): those of the
    shipped plant FMUs (FMI 2), in their order."""
    from ..fmu import read_description
    from ..paths import fmu_dir

    names: dict[str, dict[str, None]] = {"input": {}, "output": {}, "parameter": {}}
    for path in sorted((fmu_dir() / "fmi2").glob("*.fmu")):
        for v in read_description(path).modelVariables:
            if v.causality in names:
                names[v.causality][v.name] = None
    return {c: tuple(n) for c, n in names.items()}


@dataclass(frozen=True)
class PlantMapping:
    """pyco's names of a plant FMU: ``names`` pyco name -> FMU variable (signals and parameters),
    ``constants`` pyco parameter -> value the FMU does not expose."""

    names: dict[str, str] = field(default_factory=dict)
    constants: dict[str, float] = field(default_factory=dict)

    def fmu_name(self, name: str) -> str:
        """The FMU's name of a pyco name (itself when not mapped)."""
        return self.names.get(name, name)


def check_mapping(md, label: str, variables: dict, parameters: dict) -> PlantMapping:
    """The checked mapping of a plant FMU (``md`` its model description, ``label`` its file name).

    ``variables``: ``[plant] fmu_variables``; ``parameters``: ``[plant] fmu_parameters``.
    Raises :class:`PlantMapError` (one line) at the first problem.
    """
    if md.coSimulation is None:
        raise PlantMapError(
            f"{label}: Model Exchange only, expected a Co-Simulation FMU (FMI 2.0 or 3.0): pyco's master steps "
            "a plant with the FMU's own solver",
            "fmu",
        )
    by_name = {v.name: v for v in md.modelVariables}
    known = pyco_names()
    names: dict[str, str] = {}
    taken: dict[str, str] = {}
    for pyco, var in variables.items():
        causalities = [c for c in ("input", "output") if pyco in known[c]]
        if not causalities:
            raise PlantMapError(
                f"{label}: {pyco!r} is not a signal of pyco's plants (inputs: {', '.join(known['input'])}; "
                f"outputs: {', '.join(known['output'])})"
            )
        _check_variable(by_name.get(var), var, pyco, causalities, label, "fmu_variables")
        _take(taken, var, pyco, label, "fmu_variables")
        names[pyco] = var
    constants: dict[str, float] = {}
    for pyco, target in parameters.items():
        if pyco not in known["parameter"]:
            raise PlantMapError(
                f"{label}: {pyco!r} is not a parameter of pyco's plants (parameters: {', '.join(known['parameter'])})",
                "fmu_parameters",
            )
        if isinstance(target, str):
            _check_variable(by_name.get(target), target, pyco, ["parameter"], label, "fmu_parameters")
            _take(taken, target, pyco, label, "fmu_parameters")
            names[pyco] = target
        elif pyco in by_name and by_name[pyco].causality == "parameter":
            raise PlantMapError(
                f"{label}: {pyco} = {target:g}: the FMU has a parameter {pyco}, expected it mapped "
                f'({pyco} = "{pyco}") or left out, not a second value',
                "fmu_parameters",
            )
        else:
            constants[pyco] = float(target)
    mapping = PlantMapping(names, constants)
    _check_required(mapping, by_name, label)
    return mapping


def _check_variable(v, var: str, pyco: str, causalities: list[str], label: str, key: str) -> None:
    """``v`` (the FMU's variable ``var``, or None) is a real of one of ``causalities``."""
    want = " or ".join(f"a Real {c}" for c in causalities)
    if v is None:
        raise PlantMapError(f"{label} has no variable {var!r} (mapped from pyco's {pyco}), expected {want}", key)
    if v.type not in REAL or v.causality not in causalities:
        raise PlantMapError(
            f"{label}: variable {var!r} (mapped from pyco's {pyco}) is a {v.type} {v.causality}, expected {want}", key
        )


def _take(taken: dict, var: str, pyco: str, label: str, key: str) -> None:
    if var in taken:
        raise PlantMapError(f"{label}: variable {var!r} is mapped from both {taken[var]} and {pyco}", key)
    taken[var] = pyco


def _pyco_view(mapping: PlantMapping, by_name: dict) -> dict:
    """pyco name -> the FMU variable it reads: a mapped one by pyco's name only, another by its own
    name unless a mapping took that name (as :class:`pyco.fmu.FmuPlant` reads them)."""
    taken = set(mapping.names) | set(mapping.names.values())
    view = {n: v for n, v in by_name.items() if n not in taken}
    view.update({pyco: by_name[var] for pyco, var in mapping.names.items()})
    return view


def _check_required(mapping: PlantMapping, by_name: dict, label: str) -> None:
    """The plant gives ``z`` and ``vz``, has ``g`` and takes ``thrust`` or ``vz_cmd`` (after the mapping)."""
    view = _pyco_view(mapping, by_name)

    def has(name: str, causality: str) -> bool:
        v = view.get(name)
        return v is not None and v.causality == causality and v.type in REAL

    for name in REQUIRED_OUTPUTS:
        if not has(name, "output"):
            raise PlantMapError(
                f'{label}: no output for pyco\'s {name} (map one with fmu_variables = {{{name} = "<output>"}}), '
                f"expected a quadrotor plant with outputs {' and '.join(REQUIRED_OUTPUTS)}"
            )
    for name in REQUIRED_PARAMETERS:
        if not has(name, "parameter") and name not in mapping.constants:
            raise PlantMapError(
                f"{label}: no parameter for pyco's {name} (map one with fmu_parameters = {{{name} = "
                f'"<parameter>"}}, or give its value there), expected the value pyco\'s parts read from the plant',
                "fmu_parameters",
            )
    if not any(has(c, "input") for c in COMMANDS):
        raise PlantMapError(
            f"{label}: no input for pyco's {' or '.join(COMMANDS)} (map one with fmu_variables = "
            f'{{thrust = "<input>"}}), expected a quadrotor plant commanded by a thrust or a velocity'
        )


def mapping_of(scn, md, label: str) -> PlantMapping:
    """The checked mapping of a scenario's plant (its ``[plant] fmu_variables`` and ``fmu_parameters``)."""
    return check_mapping(md, label, scn.plant.fmu_variables, scn.plant.fmu_parameters)
