"""Leftovers of killed processes: found and removed by the next run, never those of a live process.

A process killed with SIGKILL runs no ``finally``: it leaves its unzipped FMU
(``<tmp>/pyco-fmu-<pid>-*``), the rows a streamed run recorded
(``<tmp>/pyco-recording-<pid>-*.f64``, :mod:`pyco.recorder`) and the temporary files of its atomic writes
(``.<name>.pyco-<pid>.*.tmp``, beside the file written) or its staging folder
(``.pyco-run-<pid>-*.tmp``).  Each of these names carries the pid of its writer,
so the next run that meets one removes it when no process of that pid lives on
this machine; a live writer's files are never touched.  (A pid reused by an
unrelated process keeps its leftovers until that process ends: the safe side.)
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

#: prefix of the folder an FMU is unzipped into (``tempfile.mkdtemp(prefix=fmu_temp_prefix())``)
FMU_TEMP = "pyco-fmu-"
#: prefix of the file a streamed recording writes in the temp folder (``recording_temp_prefix()``)
RECORDING_TEMP = "pyco-recording-"
#: the leftovers that live in the temp folder (not beside a result)
_TEMP_FOLDER = (FMU_TEMP, RECORDING_TEMP)
_PID = re.compile(r"^(?:pyco-fmu-|pyco-recording-|\.pyco-run-|\.[^/]*?\.pyco-)(\d+)[.-]")


def fmu_temp_prefix() -> str:
    """``pyco-fmu-<pid>-``: the prefix of this process's unzipped FMUs."""
    return f"{FMU_TEMP}{os.getpid()}-"


def recording_temp_prefix() -> str:
    """``pyco-recording-<pid>-``: the prefix of this process's streamed recordings."""
    return f"{RECORDING_TEMP}{os.getpid()}-"


def tmp_prefix(name: str) -> str:
    """``.<name>.pyco-<pid>.``: the prefix of this process's temporary file for an atomic write of ``name``."""
    return f".{name}.pyco-{os.getpid()}."


def alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this machine (one we may not signal counts as alive)."""
    if pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: it exists
        return True
    return True


def writer_pid(name: str) -> int | None:
    """The pid a leftover's name carries, or None if it is not one of pyco's temporary names."""
    m = _PID.match(name)
    if m is None or not (name.startswith(_TEMP_FOLDER) or name.endswith(".tmp")):
        return None
    return int(m.group(1))


def remove_stale(folder, *, fmu_folders: bool = False) -> list[str]:
    """Remove the leftovers of dead pyco processes directly in ``folder``; return their names.

    ``fmu_folders`` selects the leftovers of the temp folder: unzipped FMUs (``pyco-fmu-<pid>-*``)
    and streamed recordings (``pyco-recording-<pid>-*``);
    otherwise the temporary files and staging folders of atomic writes (``.*.pyco-<pid>.*.tmp``,
    ``.pyco-run-<pid>-*.tmp``).
    Errors (a folder that cannot be listed, a file removed meanwhile) are ignored: cleaning
    is a courtesy, never a reason for a run to fail.
    """
    removed: list[str] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for e in entries:
        if fmu_folders != e.name.startswith(_TEMP_FOLDER):
            continue
        pid = writer_pid(e.name)
        if pid is None or pid == os.getpid() or alive(pid):
            continue
        try:
            if e.is_dir(follow_symlinks=False):
                shutil.rmtree(e.path)
            else:
                os.unlink(e.path)
            removed.append(e.name)
        except OSError:
            pass
    return removed


def remove_stale_fmu_temps() -> list[str]:
    """Remove the unzipped FMUs and streamed recordings of dead pyco processes from the temp folder."""
    try:
        return remove_stale(tempfile.gettempdir(), fmu_folders=True)
    except OSError:  # no usable temp folder: unzip_fmu reports it
        return []


def remove_stale_tree(root, *, depth: int = 2) -> list[str]:
    """:func:`remove_stale` in ``root`` and its sub-folders down to ``depth`` levels (a sweep's ``runs/<id>/``)."""
    root = Path(root)
    removed = remove_stale(root)
    if depth > 0:
        try:
            subs = [e.path for e in os.scandir(root) if e.is_dir(follow_symlinks=False) and not e.name.startswith(".")]
        except OSError:
            return removed
        for sub in subs:
            removed += [f"{Path(sub).name}/{n}" for n in remove_stale_tree(sub, depth=depth - 1)]
    return removed
