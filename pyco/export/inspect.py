"""Inspecting built FMUs: FMPy's validation, a run in fmusim, the variable table (no printing)."""

from __future__ import annotations

import math
import subprocess
import tempfile
from pathlib import Path

from ..errors import printable

__all__ = ["fmusim_runs", "validate_fmus", "variable_table"]

#: the runs in fmusim: long enough for several samples of every part (period 0.03 s by default),
#: with a communication step that divides it
FMUSIM_STOP_TIME = 1.0
FMUSIM_STEP = 0.01
#: seconds one fmusim run may take
FMUSIM_TIMEOUT = 120.0


def validate_fmus(paths) -> dict[Path, list[str]]:
    """Every problem FMPy's validation finds, per FMU (an empty list if none)."""
    from fmpy.validation import validate_fmu

    from ..archive import check_archive
    from ..errors import PycoError

    problems = {}
    for path in map(Path, paths):
        if not path.is_file():
            problems[path] = [f"no such file: {path}"]
            continue
        try:
            check_archive(path)
        except PycoError as exc:
            problems[path] = [str(exc).removeprefix(f"{printable(str(path))}: ")]
            continue
        try:
            problems[path] = [str(p) for p in validate_fmu(str(path))]
        except Exception as exc:  # not a zip, no modelDescription.xml, ...
            problems[path] = [f"cannot read the FMU: {exc}"]
    return problems


def variable_table(path) -> tuple[dict, list[dict]]:
    """Header facts and one row per variable (name, causality, variability, unit, start, ...)."""
    from fmpy import read_model_description

    from ..archive import check_archive

    check_archive(path)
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


def _interfaces(path: Path) -> list[str]:
    from fmpy import read_model_description

    from ..archive import check_archive

    check_archive(path)
    md = read_model_description(str(path), validate=False)
    return [k for k, present in (("cs", md.coSimulation), ("me", md.modelExchange)) if present]


def _last_line(text: str) -> str:
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return lines[-1][:300] if lines else "(no output)"


def _csv_problem(csv: Path) -> str | None:
    """None if ``csv`` has a header and at least two rows of finite numbers, else what is wrong."""
    try:
        lines = [line for line in csv.read_text(errors="replace").splitlines() if line.strip()]
    except OSError:
        return "wrote no output file"
    rows = lines[1:]
    if len(rows) < 2:
        return f"wrote {len(rows)} rows"
    for n, row in enumerate(rows, start=2):
        for cell in row.split(","):
            try:
                value = float(cell)
            except ValueError:
                continue  # a Boolean or string column
            if not math.isfinite(value):
                return f"output line {n} holds {cell.strip()}"
    return None


def fmusim_runs(fmusim, paths, stop_time=FMUSIM_STOP_TIME, step=FMUSIM_STEP) -> dict[Path, list[tuple[bool, str]]]:
    """Run every interface of each FMU in ``fmusim`` (the FMI standard's importer, built from
    modelica/Reference-FMUs) to ``stop_time`` at ``step``: per FMU, ``(ok, text)`` for each run.
    A run fails on a non-zero exit (with fmusim's last log line), fewer than two output rows or
    a non-finite value; the text of a run that passed is its interface (``cs``, ``me``)."""
    out: dict[Path, list[tuple[bool, str]]] = {}
    for path in map(Path, paths):
        try:
            interfaces = _interfaces(path)
        except Exception as exc:
            out[path] = [(False, f"cannot read the FMU: {exc}")]
            continue
        out[path] = [_fmusim_run(str(fmusim), path, it, stop_time, step) for it in interfaces]
    return out


def _fmusim_run(fmusim: str, path: Path, interface: str, stop_time: float, step: float) -> tuple[bool, str]:
    with tempfile.TemporaryDirectory(prefix="pyco-fmusim-") as tmp:
        csv = Path(tmp) / "out.csv"
        cmd = [fmusim, "--interface-type", interface, "--stop-time", repr(stop_time)]
        cmd += ["--output-interval", repr(step), "--output-file", str(csv), str(path.resolve())]
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=FMUSIM_TIMEOUT, cwd=tmp)
        except subprocess.TimeoutExpired:
            return False, f"fmusim {interface}: no result within {FMUSIM_TIMEOUT:g} s"
        except OSError as exc:
            return False, f"fmusim {interface}: cannot run {fmusim}: {exc.strerror or exc}"
        if done.returncode != 0:
            return False, f"fmusim {interface}: exit {done.returncode}: {_last_line(done.stdout + done.stderr)}"
        problem = _csv_problem(csv)
        if problem:
            return False, f"fmusim {interface}: {problem}"
        return True, interface
