"""``pyco build``, ``pyco validate`` and ``pyco info``: the FMU export and its checks.

The defaults come from :mod:`pyco.paths`: in a checkout (editable install),
``pyco build`` reads ``modelica/`` and rewrites ``fmus/`` of that checkout (and, without
``--modelica`` and without a model named, the part FMUs in ``fmus/parts``) and
``pyco validate`` checks them; installed, ``pyco validate`` checks the FMUs
shipped as package data and ``pyco build`` needs ``--modelica`` and ``--out``.
"""

from __future__ import annotations

import time
from pathlib import Path

from ..errors import PycoError
from ..paths import checkout, fmu_dir, modelica_dir, shipped_fmus
from .output import check_out_dir

__all__ = ["cmd_build", "cmd_info", "cmd_validate"]


def cmd_build(args) -> int:
    own_sources = args.modelica is None  # the checkout's: its part FMUs are rebuilt too
    if args.modelica is None:
        found = modelica_dir()
        if found is None:
            raise PycoError(
                "--modelica: required outside a source checkout (pyco is installed without its Modelica sources)"
            )
        args.modelica = str(found)
    if args.out is None:
        if checkout() is None:
            raise PycoError("--out: required outside a source checkout (the installed FMUs are package data)")
        args.out = str(fmu_dir())
    check_out_dir(args.out)
    from ..export.build import build_fmus

    t0 = time.perf_counter()
    built = build_fmus(args.modelica, args.out, args.models or None, progress=print, windows=args.windows)
    models = sorted({b.model for b in built})
    print(f"built {len(built)} FMUs ({', '.join(models)}) in {time.perf_counter() - t0:.2f} s")
    if own_sources and not args.models:  # the discrete parts too (pyco/export/parts.py), into <out>/parts
        from ..export.parts import build_parts

        t0 = time.perf_counter()
        parts = build_parts(Path(args.out) / "parts", progress=print, windows=args.windows)
        print(f"built {len(parts)} part FMUs in {time.perf_counter() - t0:.2f} s")
    return 0


def _fmusim_of(args) -> str | None:
    """The fmusim executable asked for (``--fmusim`` or ``$PYCO_FMUSIM``), checked; None if none."""
    import os

    from ..errors import printable

    given = getattr(args, "fmusim", None)
    if not given:
        return None
    if not (os.path.isfile(given) and os.access(given, os.X_OK)):
        raise PycoError(
            f"--fmusim {printable(str(given))}: not an executable file (expected fmusim, the FMI standard's "
            "importer built from modelica/Reference-FMUs; or unset $PYCO_FMUSIM)"
        )
    return given


def cmd_validate(args) -> int:
    """Validate FMUs with FMPy (and run them in fmusim if asked); prints every problem; exit code
    1 if there is any, else 0."""
    from ..export.inspect import fmusim_runs, validate_fmus
    from ..paths import fmu_spec

    fmusim = _fmusim_of(args)
    paths = [fmu_spec(p) for p in args.fmus] or shipped_fmus()
    if not paths:
        raise PycoError("no FMU to validate (none given and none shipped; run pyco build)")
    found = validate_fmus(paths)
    checked = dict.fromkeys(found, "FMPy")
    if fmusim is not None:
        for path, runs in fmusim_runs(fmusim, paths).items():
            found[path] = found[path] + [text for ok, text in runs if not ok]
            passed = [text for ok, text in runs if ok]
            if passed:
                checked[path] += "; fmusim " + ", ".join(passed)
    total = 0
    for path, problems in found.items():
        if problems:
            print(f"{path}: {len(problems)} problem{'s' if len(problems) != 1 else ''}")
            for p in problems:
                print(f"  {p}")
        else:
            print(f"{path}: OK ({checked[path]})")
        total += len(problems)
    print(f"{total} problem{'s' if total != 1 else ''} in {len(paths)} FMU{'s' if len(paths) != 1 else ''}")
    return 1 if total else 0


def cmd_info(args) -> int:
    """Print the FMU's interfaces and a table of its variables."""
    from ..errors import printable
    from ..paths import fmu_spec, shipped_fmus
    from ..safeio import is_file

    path = fmu_spec(args.fmu)
    if not is_file(path):  # input errors: exit 2, like every command
        names = sorted({p.stem for p in shipped_fmus()})
        raise PycoError(
            f"no such FMU: {printable(str(args.fmu))} (a .fmu file, or a shipped model: {', '.join(names)}; "
            "fmi3/NAME for FMI 3)"
        )
    from ..export.inspect import variable_table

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
