"""Output folders of the commands that write: checked before the work starts.

Every command that writes (``run``, ``sweep``, ``reproduce``, ``build``,
``stability --out``) calls :func:`output_dir` before its first simulation, so a
folder that cannot be written is one line and exit 2 in a fraction of a second,
not a traceback after the work.  The check creates the folder and writes (and
removes) a probe file in it: that is the only test that also holds for root,
read-only mounts and pseudo file systems such as ``/proc``.
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from ..errors import PycoError, printable, printable_lines


def check_out_dir(path, option: str = "--out") -> Path:
    """Make sure ``path`` can be created (if missing) and written into; leave no trace.

    Raises :class:`~pyco.errors.PycoError` (exit 2) naming ``option`` when ``path``
    is a file, lies under a file, or cannot be created or written.  Folders the
    check had to create are removed again, so that a command that fails later on
    its input leaves nothing behind; the command creates them when it writes.
    """
    path = Path(path)
    where = f"{option} {printable(str(path))}"
    try:
        return _check_out_dir(path, where)
    except OSError as exc:  # a name too long, a loop of links, ...: the path given is unusable
        raise PycoError(f"{where}: {(exc.strerror or str(exc)).lower()}") from None


def _check_out_dir(path: Path, where: str) -> Path:
    if path.exists() and not path.is_dir():
        raise PycoError(f"{where}: exists and is not a folder")
    missing = []
    for parent in (path, *path.parents):
        if parent.exists():
            if not parent.is_dir():
                raise PycoError(f"{where}: {parent} is a file, not a folder")
            break
        missing.append(parent)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _remove(missing)
        top = missing[-1] if missing else path
        raise PycoError(f"{where}: cannot create {top} ({exc.strerror or exc})") from None
    try:
        fd, probe = tempfile.mkstemp(dir=path, prefix=".pyco-write-check-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise PycoError(f"{where}: cannot write into the folder ({exc.strerror or exc})") from None
    finally:
        _remove(missing)
    return path


def _remove(created) -> None:
    for p in created:  # deepest first
        try:
            p.rmdir()
        except OSError:
            pass


def output_dir(out, default_name: str, option: str = "--out") -> Path:
    """The checked ``--out`` folder, or a new ``results/<default_name>-<timestamp>`` one."""
    from ..paths import new_output_dir

    if out:
        return check_out_dir(out, option)
    try:
        new = new_output_dir(default_name)
    except OSError as exc:
        raise PycoError(
            f"cannot create an output folder under results/ ({exc.strerror or exc}); give {option} DIR"
        ) from None
    return check_out_dir(new, option)


#: the errors of a full device: a one-line ``pyco: error: FILE: no space left on device (...)``, exit 1
DISK_FULL = (errno.ENOSPC, errno.EDQUOT)


def disk_full_message(exc: OSError) -> str | None:
    """The one-line message of a write that failed on a full device (``ENOSPC``, ``EDQUOT``), else None."""
    if exc.errno not in DISK_FULL:
        return None
    where = f"{exc.filename}: " if exc.filename else ""
    return f"{where}{os.strerror(exc.errno).lower()} (free some space, or write elsewhere with --out)"


def echo(text: str = "", *, err: bool = False, flush: bool = False) -> None:
    """Print ``text`` on stdout (``err``: stderr), every line made printable (:func:`pyco.errors.printable`).

    The commands print only through this (and :func:`warn`): whatever a scenario, an FMU, a zip
    entry, FMPy or a path holds, no control, line-separator or bidi character reaches the terminal
    raw.  A value that could hold a newline is escaped where it is formatted, so that it cannot
    start a line of its own.  A stream that is closed (``>&-``: ``sys.stdout`` is None) gets nothing.
    """
    import sys

    stream = sys.stderr if err else sys.stdout
    if stream is None:
        return
    print(printable_lines(text), file=stream, flush=flush)


def warn(text: str, kind: str = "warning") -> None:
    """``pyco: warning: TEXT`` on stderr, one line per line of ``text`` (each line prefixed)."""
    for line in str(text).split("\n") or [""]:
        try:
            echo(f"pyco: {kind}: {line}", err=True, flush=True)
        except (OSError, ValueError):  # a stderr that is a closed pipe or a full device
            pass
