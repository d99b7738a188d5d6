"""FMU archives checked before anything is read or unzipped from them.

An FMU is a zip archive, and a zip archive can claim anything: a member that unzips to a
gibibyte from a megabyte, hundreds of thousands of entries, names that climb out of the
folder (``../x``, ``/etc/x``, ``C:x``), a file and a folder of one name.  :func:`check_archive`
reads the archive's directory (its count from the end record first, so that a huge directory
is refused before it is parsed) and refuses, in one line naming the FMU, an archive

* of more than :data:`MAX_ENTRIES` entries (``$PYCO_FMU_MAX_ENTRIES`` raises the limit),
* that unzips to more than :data:`MAX_BYTES` bytes (``$PYCO_FMU_MAX_BYTES``),
* holding a name that is absolute, has a drive, a ``..`` part, a backslash or a control
  character, two entries of one name, or a file and a folder of one name.

Nothing is unzipped by the check; every place pyco reads or unzips an FMU calls it first.
"""

from __future__ import annotations

import os
import struct
import zipfile
from pathlib import Path

from .errors import PycoError, printable

#: default limits; an FMU of pyco is a few hundred kB in a few dozen entries
MAX_BYTES = 256 * 1024 * 1024
MAX_ENTRIES = 10_000
#: the environment variables that raise them
BYTES_VAR, ENTRIES_VAR = "PYCO_FMU_MAX_BYTES", "PYCO_FMU_MAX_ENTRIES"

_EOCD, _EOCD64_LOCATOR = b"PK\x05\x06", b"PK\x06\x07"


class ArchiveError(PycoError):
    """An FMU archive that is refused before it is unzipped (exit 2)."""


def limit(var: str, default: int) -> int:
    """The limit ``$var`` sets (a positive integer), else ``default``."""
    text = os.environ.get(var, "").strip()
    if not text:
        return default
    try:
        value = int(text.replace("_", ""))
    except ValueError:
        value = 0
    if value < 1:
        raise PycoError(f"${var}: got {printable(text)!r}, expected a positive integer")
    return value


def entry_count(path: Path) -> int | None:
    """The number of entries the archive's end record declares (None: no end record found)."""
    with open(path, "rb") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        start = max(0, size - (22 + 65535))
        f.seek(start)
        tail = f.read()
        at = tail.rfind(_EOCD)
        if at < 0 or len(tail) - at < 22:
            return None
        count = struct.unpack_from("<H", tail, at + 10)[0]
        loc = at - 20
        if count == 0xFFFF and loc >= 0 and tail[loc : loc + 4] == _EOCD64_LOCATOR:
            offset = struct.unpack_from("<Q", tail, loc + 8)[0]
            f.seek(offset)
            record = f.read(56)
            if len(record) == 56 and record[:4] == b"PK\x06\x06":
                count = struct.unpack_from("<Q", record, 32)[0]
        return count


def _name_problem(name: str) -> str | None:
    if not name or "\x00" in name:
        return "an empty name or one holding NUL"
    if name.startswith("/") or (len(name) > 1 and name[1] == ":"):
        return "an absolute name"
    if "\\" in name or ":" in name:
        return "a backslash or colon in a name"
    if ".." in name.split("/"):
        return "a name with a .. part"
    if printable(name) != name:
        return "a control or line-separator character in a name"
    return None


def _names_problem(names: list[str]) -> str | None:
    """The first problem of the entry names: a bad name, a name twice, a file that is also a folder."""
    seen: set[str] = set()
    files: set[str] = set()
    folders: set[str] = set()
    for name in names:
        problem = _name_problem(name)
        if problem:
            return f"{problem}: '{printable(name)}'"
        if name in seen:
            return f"two entries named '{printable(name)}'"
        seen.add(name)
        parts = name.rstrip("/").split("/")
        folders.update("/".join(parts[:k]) for k in range(1, len(parts)))
        (folders if name.endswith("/") else files).add(name.rstrip("/"))
    clash = sorted(files & folders)
    if clash:
        return f"a file and a folder both named '{printable(clash[0])}'"
    return None


def check_archive(path) -> None:
    """Refuse an FMU archive (see the module) with an :class:`ArchiveError`; read nothing else of it."""
    path = Path(path)
    where = printable(str(path))
    max_entries, max_bytes = limit(ENTRIES_VAR, MAX_ENTRIES), limit(BYTES_VAR, MAX_BYTES)
    try:
        count = entry_count(path)
        if count is None:
            raise ArchiveError(f"{where}: not an FMU (not a zip archive)")
        if count > max_entries:
            raise ArchiveError(
                f"{where}: {count} entries, more than the limit of {max_entries} (${ENTRIES_VAR} raises it)"
            )
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, struct.error) as exc:
        raise ArchiveError(f"{where}: not a readable FMU ({printable(str(exc))})") from None
    if len(infos) > max_entries:
        raise ArchiveError(
            f"{where}: {len(infos)} entries, more than the limit of {max_entries} (${ENTRIES_VAR} raises it)"
        )
    total = sum(i.file_size for i in infos)
    if total > max_bytes:
        raise ArchiveError(
            f"{where}: unzips to {total} bytes, more than the limit of {max_bytes} (${BYTES_VAR} raises it)"
        )
    problem = _names_problem([i.filename for i in infos])
    if problem:
        raise ArchiveError(f"{where}: not a safe FMU archive: {problem}")
