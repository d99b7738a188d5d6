"""``pyco build``, ``pyco validate`` and ``pyco info``: thin layers over the library."""
from __future__ import annotations

import time
from pathlib import Path

from ..errors import BuildError, PycoError

__all__ = ["cmd_build", "cmd_validate", "cmd_info", "validate_fmus", "variable_table"]


def cmd_build(args) -> int:
    """Export the Modelica models as FMUs; prints each FMU written and the time taken."""
    from .build import build_fmus

    t0 = time.perf_counter()
    built = build_fmus(args.modelica, args.out, args.models or None, progress=print)
    models = sorted({b.model for b in built})
    print(f"built {len(built)} FMUs ({', '.join(models)}) in {time.perf_counter() - t0:.2f} s")
    return 0


def _default_fmus() -> list[Path]:
    from ..paths import shipped_fmus

    return shipped_fmus()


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


def cmd_validate(args) -> int:
    """Validate FMUs with FMPy; prints every problem; exit code 1 if there is any, else 0."""
    paths = [Path(p) for p in args.fmus] or _default_fmus()
    if not paths:
        raise PycoError("no FMU to validate (none given and none shipped; run pyco build)")
    total = 0
    for path, problems in validate_fmus(paths).items():
        if problems:
            print(f"{path}: {len(problems)} problem{'s' if len(problems) != 1 else ''}")
            for p in problems:
                print(f"  {p}")
        else:
            print(f"{path}: OK")
        total += len(problems)
    print(f"{total} problem{'s' if total != 1 else ''} in {len(paths)} FMU"
          f"{'s' if len(paths) != 1 else ''}")
    return 1 if total else 0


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
        rows.append({
            "name": v.name,
            "causality": v.causality or "local",
            "variability": v.variability or "",
            "unit": v.unit or (v.declaredType.unit if v.declaredType is not None else "") or "",
            "start": "" if v.start is None else str(v.start),
            "description": v.description or "",
        })
    return header, rows


def cmd_info(args) -> int:
    """Print the FMU's interfaces and a table of its variables."""
    path = Path(args.fmu)
    if not path.is_file():  # input errors: exit 2, like every command
        raise PycoError(f"no such FMU: {path}")
    try:
        header, rows = variable_table(path)
    except Exception as exc:
        raise PycoError(f"cannot read {path}: {exc}") from None
    print(f"{header['model']}  (FMI {header['fmi']}: {header['interfaces']})")
    print(f"token: {header['token']}   states: {header['states']}   tool: {header['tool']}")
    print()
    cols = ["name", "causality", "variability", "unit", "start", "description"]
    widths = {c: max(len(c), *(len(r[c]) for r in rows)) for c in cols[:-1]}
    print("  ".join(c.ljust(widths[c]) for c in cols[:-1]) + "  description")
    print("  ".join("-" * widths[c] for c in cols[:-1]) + "  " + "-" * 11)
    for r in rows:
        print("  ".join(r[c].ljust(widths[c]) for c in cols[:-1]) + "  " + r["description"])
    return 0
