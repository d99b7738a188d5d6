"""A ``pyco run`` folder: its files appear together, and another result is never replaced.

The files of a run (``timeseries.csv``, ``plot.png``, ``summary.json``) are written into a
staging folder ``<out>/.pyco-run-<pid>-*.tmp`` and moved into place when all of them are
written, ``summary.json`` last: ``summary.json`` is the run's completion marker.  Before the
first move the old ``summary.json`` is removed, so at every instant a folder either holds a
complete run (its ``summary.json`` lists its ``files``) or no ``summary.json`` at all; an
interrupted or failed write leaves only the staging folder, which is removed on the way out
(or, after a SIGKILL, by the next run into the folder: :mod:`pyco.leftovers`).  A run that
recorded no sample (an FMU that cannot be loaded) writes only its ``summary.json``, which
says ``stop_reason = "error"`` and why.

:func:`check_run_folder` refuses (one line, exit 2, nothing changed) a folder that holds
another scenario's run, a sweep, a reproduction or files of a run's names that no
``summary.json`` explains, unless ``overwrite``.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from .errors import PycoError, printable
from .leftovers import remove_stale
from .safeio import UnreadableFile, kind_of, read_json_object

RUN_FILES = ("timeseries.csv", "plot.png", "summary.json")
#: files that mark a folder as another command's result
OTHER_RESULTS = {
    "sweep.csv": "a sweep",
    "sweep.json": "a sweep",
    "runs": "a sweep",
    ".sweep.lock": "a sweep",
    "calibration.json": "a calibration",
    "results.json": "a reproduction",
    "report.md": "a reproduction",
}
#: a summary.json is at most this large
MAX_SUMMARY_BYTES = 16 * 1024 * 1024


def _refuse(out: Path, what: str, option: str) -> PycoError:
    return PycoError(
        f"{option} {printable(str(out))}: holds {what}; nothing was changed "
        f"(give another {option}, or add --overwrite to replace it)"
    )


def check_run_folder(out, scenario_file, *, overwrite: bool = False, option: str = "--out") -> None:
    """Refuse ``out`` if it holds anything but an earlier run of ``scenario_file`` (or nothing)."""
    out = Path(out)
    sweep = out.parent.parent
    if out.parent.name == "runs" and kind_of(sweep / "sweep.json") == "file":  # only that sweep writes it
        raise PycoError(
            f"{option} {printable(str(out))}: is a point of the sweep in {printable(str(sweep))}; nothing was "
            f"changed (pyco sweep --out {printable(str(sweep))} writes it; give another {option})"
        )
    if overwrite or kind_of(out) != "folder":
        return
    for name, what in OTHER_RESULTS.items():
        if kind_of(out / name) is not None:
            raise _refuse(out, f"{what} ({name})", option)
    present = [n for n in RUN_FILES if kind_of(out / n) is not None]
    if not present:
        return
    if "summary.json" not in present:
        raise _refuse(out, f"{', '.join(present)} without a summary.json (not a complete pyco run)", option)
    try:
        summary = read_json_object(out / "summary.json", limit=MAX_SUMMARY_BYTES, what="summary")
    except UnreadableFile as exc:
        raise _refuse(out, f"a summary.json that is not a pyco run's ({exc.why})", option) from None
    meta = summary.get("metadata")
    theirs = meta.get("scenario_file") if isinstance(meta, dict) else None
    if not isinstance(theirs, str):
        raise _refuse(out, "a summary.json that names no scenario file", option)
    if _same_file(theirs, scenario_file):
        return
    raise _refuse(out, f"the run of another scenario ({printable(theirs)})", option)


def _same_file(a, b) -> bool:
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return os.path.abspath(str(a)) == os.path.abspath(str(b))


def write_run(result, out, *, plot: bool = True) -> dict:
    """Write a result's files into ``out`` together (see the module text); return the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale(out)  # the staging folders and temp files of killed runs
    stage = Path(tempfile.mkdtemp(prefix=f".pyco-run-{os.getpid()}-", suffix=".tmp", dir=out))
    try:
        files = []
        if len(result):
            result.to_csv(stage / "timeseries.csv")
            files.append("timeseries.csv")
            if plot:
                result.plot(path=stage / "plot.png")
                files.append("plot.png")
        summary = result.summary()
        summary["files"] = files + ["summary.json"]
        (stage / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        os.chmod(stage / "summary.json", 0o644)
        _commit(stage, out, files)
        return summary
    except OSError as exc:  # name the file the user asked for, not its staging copy
        if isinstance(exc.filename, str) and exc.filename.startswith(str(stage)):
            exc.filename = str(out / os.path.relpath(exc.filename, stage))
        raise
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _commit(stage: Path, out: Path, files) -> None:
    """Move the staged files into ``out``: the old marker off first, the new marker last."""
    _remove(out / "summary.json")  # from here on, the folder says it holds no complete run
    for name in RUN_FILES:  # the old run's files this run does not replace
        if name != "summary.json" and name not in files:
            _remove(out / name)
    for name in files:
        os.replace(stage / name, out / name)
    os.replace(stage / "summary.json", out / "summary.json")


def _remove(path: Path) -> None:
    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()
    except FileNotFoundError:
        pass
