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
from .output import check_out_dir, echo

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
    built = build_fmus(args.modelica, args.out, args.models or None, progress=echo, windows=args.windows)
    models = sorted({b.model for b in built})
    echo(f"built {len(built)} FMUs ({', '.join(models)}) in {time.perf_counter() - t0:.2f} s")
    if own_sources and not args.models:  # the discrete parts too (pyco/export/parts.py), into <out>/parts
        from ..export.parts import build_parts

        t0 = time.perf_counter()
        parts = build_parts(Path(args.out) / "parts", progress=echo, windows=args.windows)
        echo(f"built {len(parts)} part FMUs in {time.perf_counter() - t0:.2f} s")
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
    from ..errors import printable
    from ..export.inspect import fmusim_runs, validate_fmus
    from ..paths import fmu_spec

    fmusim = _fmusim_of(args)
    paths = [fmu_spec(p) for p in args.fmus] or shipped_fmus()
    if not paths:
        raise PycoError("no FMU to validate (none given and none shipped; run pyco build)")
    for given, path in zip(args.fmus, paths, strict=False):
        _check_exists(given, path)  # an FMU that is not there is an input error (exit 2), as in pyco info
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
        shown = printable(str(path))
        if problems:
            echo(f"{shown}: {len(problems)} problem{'s' if len(problems) != 1 else ''}")
            for p in problems:  # FMPy's text quotes names of the FMU: escaped, one line each
                echo(f"  {printable(str(p))}")
        else:
            echo(f"{shown}: OK ({checked[path]})")
        total += len(problems)
    echo(f"{total} problem{'s' if total != 1 else ''} in {len(paths)} FMU{'s' if len(paths) != 1 else ''}")
    return 1 if total else 0


def _check_exists(given, path) -> None:
    """An FMU named that is not a file: an input error (exit 2), one line."""
    from ..errors import printable
    from ..safeio import is_file

    if not is_file(path):
        names = sorted({p.stem for p in shipped_fmus()})
        raise PycoError(
            f"no such FMU: {printable(str(given))} (a .fmu file, or a shipped model: {', '.join(names)}; "
            "fmi3/NAME for FMI 3)"
        )


def cmd_info(args) -> int:
    """Print the FMU's interfaces and a table of its variables."""
    from ..errors import printable
    from ..paths import fmu_spec

    path = fmu_spec(args.fmu)
    _check_exists(args.fmu, path)
    from ..export.inspect import variable_table

    try:
        header, rows = variable_table(path)
    except PycoError:  # (the archive refused: its message names the FMU)
        raise
    except Exception as exc:
        raise PycoError(f"cannot read {printable(str(path))}: {exc}") from None
    header = {k: printable(str(v)) for k, v in header.items()}  # the FMU's own text: escaped
    rows = [{k: printable(str(v)) for k, v in r.items()} for r in rows]
    echo(f"{header['model']}  (FMI {header['fmi']}: {header['interfaces']})")
    echo(f"token: {header['token']}   states: {header['states']}   tool: {header['tool']}")
    echo()
    cols = ["name", "causality", "variability", "unit", "start", "description"]
    widths = {c: max([len(c), *(len(r[c]) for r in rows)]) for c in cols[:-1]}
    echo("  ".join(c.ljust(widths[c]) for c in cols[:-1]) + "  description")
    echo("  ".join("-" * widths[c] for c in cols[:-1]) + "  " + "-" * 11)
    for r in rows:
        echo("  ".join(r[c].ljust(widths[c]) for c in cols[:-1]) + "  " + r["description"])
    return 0
