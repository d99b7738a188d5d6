"""Inspecting built FMUs: FMPy's validation and the variable table (no printing)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["validate_fmus", "variable_table"]


def validate_fmus(paths) -> dict[Path, list[str]]:
    """Every problem FMPy's validation finds, per FMU (an empty list if none)."""
    from fmpy.validation import validate_fmu

    problems = {}
    for path in map(Path, paths):
        if not path.is_file():
            problems[path] = [f"no such file: {path}"]
            continue
        try:
            problems[path] = [str(p) for p in validate_fmu(str(path))]
        except Exception as exc:  # not a zip, no modelDescription.xml, ...
            problems[path] = [f"cannot read the FMU: {exc}"]
    return problems


def variable_table(path) -> tuple[dict, list[dict]]:
    """Header facts and one row per variable (name, causality, variability, unit, start, ...)."""
    from fmpy import read_model_description

    md = read_model_description(str(path), validate=False)
    kinds = []
    if md.modelExchange:
        kinds.append("ModelExchange")
    if md.coSimulation:
        kinds.append("CoSimulation")
    header = {
        "model": md.modelName,
        "fmi": md.fmiVersion,
        "interfaces": ", ".join(kinds),
        "token": md.guid if md.fmiVersion.startswith("2") else md.instantiationToken,
        "tool": md.generationTool or "",
        "states": md.numberOfContinuousStates,
    }
    rows = []
    for v in md.modelVariables:
        rows.append(
            {
                "name": v.name,
                "causality": v.causality or "local",
                "variability": v.variability or "",
                "unit": v.unit or (v.declaredType.unit if v.declaredType is not None else "") or "",
                "start": "" if v.start is None else str(v.start),
                "description": v.description or "",
            }
        )
    return header, rows
