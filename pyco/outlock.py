"""One writer per result folder: ``<out>/.pyco.lock``, held (``flock``) by the command that writes ``out``.

Every command that writes an ``--out`` (run, sweep, calibrate, reproduce, export) holds the lock
for its whole life (:func:`hold`); a second command on the folder, or on a folder inside it, is
refused in one line naming the holder's pid and command (exit 2, nothing written), whichever
starts first.  :func:`refuse_if_held` is the same test without taking the lock, for a command to
run before it reads the folder.  The lock file is opened with ``O_NOFOLLOW`` (a link in its place
is refused, never followed) and removed when the holder ends; a file left by a killed holder is
not held and is taken over.  Holding a folder twice in one process is a no-op (a reproduction
that runs a sweep into its own folder).
"""

from __future__ import annotations

import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from .errors import PycoError, printable

LOCK_NAME = ".pyco.lock"
#: the folders this process holds (absolute paths) -> how many times
_HELD: dict[str, int] = {}
#: what the lock file says holds it (set by the command line; the interpreter's argv otherwise)
_COMMAND: list[str] = []


def set_command(argv) -> None:
    """Name the command that will hold locks (``pyco run ...``), as it is written in each lock file."""
    _COMMAND[:] = [" ".join(["pyco", *map(str, argv)])]


def _command() -> str:
    text = _COMMAND[0] if _COMMAND else " ".join(sys.argv)
    return printable(" ".join(text.split()))[:300]


def _key(out: Path) -> str:
    return os.path.abspath(out)


def _holder(fd: int) -> str:
    """``pid N (COMMAND)`` from an open lock file; the holder writes it just after taking the lock."""
    for _ in range(20):
        try:
            text = os.pread(fd, 4096, 0).decode(errors="replace")
        except OSError:
            text = ""
        pid, _, command = text.partition(" ")
        if pid.isdigit():
            return f"pid {pid} ({printable(command.strip())[:300]})"
        time.sleep(0.02)
    return "another process"


def _open(path: Path, create: bool) -> int | None:
    """The lock file open (never through a link), or None if it does not exist and ``create`` is false."""
    import stat

    flags = os.O_RDWR | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0) | (os.O_CREAT if create else 0)
    try:
        fd = os.open(path, flags, 0o644)
    except FileNotFoundError:
        if create:
            raise
        return None
    except OSError as exc:
        what = "a symbolic link" if os.path.islink(path) else f"unusable ({exc.strerror or exc})"
        raise PycoError(
            f"--out {printable(str(path.parent))}: {LOCK_NAME} is {what}, expected pyco's lock file; remove it"
        ) from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):  # a FIFO or a device opened without blocking
        os.close(fd)
        raise PycoError(
            f"--out {printable(str(path.parent))}: {LOCK_NAME} is not a regular file, expected pyco's lock file; "
            "remove it"
        )
    return fd


def _same_file(fd: int, path: Path) -> bool:
    try:
        a, b = os.fstat(fd), os.lstat(path)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _try_lock(fd: int) -> bool:
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


def _held_by_other(folder: Path, clear: bool) -> str | None:
    """The holder of ``folder``'s lock if another process holds it, else None (a stale file removed if ``clear``)."""
    if _HELD.get(_key(folder)):
        return None
    path = folder / LOCK_NAME
    fd = _open(path, create=False) if os.path.lexists(path) else None
    if fd is None:
        return None
    try:
        if not _try_lock(fd):
            return _holder(fd)
        if clear and _same_file(fd, path):  # a killed holder's file, not held: gone, so a folder check never sees it
            os.unlink(path)
        return None
    finally:
        os.close(fd)


def _refusal(out: Path, folder: Path, holder: str) -> PycoError:
    where = "" if folder == out else f" lies inside {printable(str(folder))}, which"
    return PycoError(
        f"--out {printable(str(out))}:{where} is being written by {holder}; nothing was written "
        "(wait for it to end, or give another --out)"
    )


def refuse_if_held(out) -> None:
    """Refuse ``out`` (one line, exit 2) if another process holds it or a folder above it; changes nothing."""
    if not hasattr(os, "O_NOFOLLOW"):  # pragma: no cover - not POSIX: no lock
        return
    out = Path(out)
    for folder in (out, *Path(os.path.abspath(out)).parents):
        holder = _held_by_other(folder, clear=folder == out)
        if holder:
            raise _refusal(out, folder, holder)


def check_unheld(out, check) -> None:
    """``check()`` (a folder check that reads only) with the holder named first: a folder another command
    writes is refused naming it, also when ``check`` refused what that command was writing meanwhile."""
    refuse_if_held(out)
    try:
        check()
    except PycoError:
        refuse_if_held(out)
        raise


def _acquire(out: Path) -> int:
    path = out / LOCK_NAME
    while True:
        fd = _open(path, create=True)
        assert fd is not None
        if not _try_lock(fd):
            holder = _holder(fd)
            os.close(fd)
            raise _refusal(out, out, holder)
        if _same_file(fd, path):  # else: its holder removed it as we opened it; open the new one
            break
        os.close(fd)
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()} {_command()}\n".encode())
    return fd


#: a folder below --out of more entries than this is not walked to its end (pyco writes far fewer)
MAX_ENTRIES = 1_000_000


def refuse_links_below(out, allow=()) -> None:
    """Refuse (one line, exit 2) a symbolic link anywhere below ``out``, but at the paths ``allow``
    (relative to ``out``, which the command moves aside itself): pyco never writes through one."""
    out = Path(out)
    stack, seen = [out], 0
    while stack:
        folder = stack.pop()
        try:
            entries = list(os.scandir(folder))
        except OSError as exc:
            raise PycoError(
                f"--out {printable(str(out))}: cannot list {printable(str(folder))} ({exc.strerror or exc})"
            ) from None
        for e in entries:
            seen += 1
            rel = os.path.relpath(e.path, out)
            if e.is_symlink() and rel not in allow:
                try:
                    target = os.readlink(e.path)
                except OSError:
                    target = "?"
                raise PycoError(
                    f"--out {printable(str(out))}: {printable(rel)} is a symbolic link (to {printable(target)}); "
                    "pyco never writes through a link below --out, nothing was written (remove the link)"
                )
            if e.is_dir(follow_symlinks=False) and seen < MAX_ENTRIES:
                stack.append(Path(e.path))


@contextmanager
def hold(out, allow_links=()):
    """Hold ``out``'s lock (creating the folder) while the block runs; refuse (exit 2) if another holds it,
    or if a symbolic link lies below ``out`` (:func:`refuse_links_below`).

    Folders it created and that are still empty at the end are removed again, so a command refused
    inside the block (its folder check) leaves nothing.
    """
    out = Path(out)
    key = _key(out)
    if _HELD.get(key) or not hasattr(os, "O_NOFOLLOW"):
        _HELD[key] = _HELD.get(key, 0) + 1
        try:
            yield out
        finally:
            _HELD[key] -= 1
        return
    refuse_if_held(out)
    created = [p for p in (out, *out.parents) if not os.path.lexists(p)]
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = _acquire(out)
    except BaseException:
        _remove_empty(created)
        raise
    _HELD[key] = 1
    try:
        refuse_links_below(out, allow_links)
        yield out
    finally:
        del _HELD[key]
        try:
            if _same_file(fd, out / LOCK_NAME):
                os.unlink(out / LOCK_NAME)
        except OSError:
            pass
        os.close(fd)  # releases the lock
        _remove_empty(created)


def _remove_empty(created) -> None:
    for p in created:  # deepest first
        try:
            p.rmdir()
        except OSError:
            break
