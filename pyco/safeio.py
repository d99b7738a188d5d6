"""Bounded, checked reading of the files pyco reads (summaries, calibrations, locks, results, TOML).

Every file pyco reads may be damaged or replaced by anything: a FIFO (``open`` would block
forever), a link to ``/dev/zero`` (an endless read), a folder, a JSON document nested a
million levels deep (``RecursionError`` in the parser), a path too long for the file
system.  :func:`read_bytes` opens without blocking and without following a last-component
FIFO's writer, checks that it is a regular file of at most ``limit`` bytes and reads at most
that many; :func:`read_json` also refuses nesting deeper than ``max_depth`` before parsing.
Every failure is an :class:`UnreadableFile` (a :class:`~pyco.errors.PycoError`) whose
one-line message names the file and says what was expected.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

from .errors import PycoError, printable

#: the default size limit of a JSON file pyco reads (summaries, calibrations, results)
MAX_JSON_BYTES = 16 * 1024 * 1024
#: JSON nested deeper than this is refused before parsing (pyco writes at most 5 levels)
MAX_JSON_DEPTH = 64


class UnreadableFile(PycoError):
    """A file that is not a regular file, too large, not UTF-8, not JSON or too deeply nested."""

    def __init__(self, path, why: str):
        self.path = str(path)
        self.why = why
        super().__init__(f"{printable(str(path))}: {why}")


def read_bytes(path, *, limit: int, what: str = "file") -> bytes:
    """The content of the regular file ``path``, at most ``limit`` bytes; else :class:`UnreadableFile`."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise UnreadableFile(path, f"no such {what}") from None
    except OSError as exc:
        raise UnreadableFile(path, f"cannot open the {what} ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise UnreadableFile(path, f"is a {_kind(st.st_mode)}, expected a regular {what}")
        if st.st_size > limit:
            raise UnreadableFile(path, f"{st.st_size} bytes, expected a {what} of at most {limit} bytes")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:  # grew while read
            raise UnreadableFile(path, f"more than {limit} bytes, expected a {what} of at most {limit} bytes")
        return b"".join(chunks)
    except OSError as exc:
        raise UnreadableFile(path, f"cannot read the {what} ({exc.strerror or exc})") from None
    finally:
        os.close(fd)


def read_text(path, *, limit: int, what: str = "file") -> str:
    """:func:`read_bytes` decoded as UTF-8."""
    data = read_bytes(path, limit=limit, what=what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UnreadableFile(path, f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def json_depth(text: str, stop: int) -> int:
    """The bracket nesting depth of JSON ``text`` (strings skipped), counted up to ``stop``."""
    depth = best = 0
    in_str = escaped = False
    for ch in text:
        if in_str:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "[{":
            depth += 1
            if depth > best:
                best = depth
                if best > stop:
                    return best
        elif ch in "]}":
            depth -= 1
    return best


def parse_json(text: str, where, *, max_depth: int = MAX_JSON_DEPTH) -> Any:
    """JSON ``text`` parsed, refusing nesting deeper than ``max_depth``; else :class:`UnreadableFile`."""
    if json_depth(text, max_depth) > max_depth:
        raise UnreadableFile(where, f"JSON nested deeper than {max_depth} levels")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise UnreadableFile(where, f"not JSON ({exc.msg} at line {exc.lineno})") from None
    except (RecursionError, ValueError, MemoryError) as exc:  # an integer of 10000 digits, ...
        raise UnreadableFile(where, f"not usable JSON ({type(exc).__name__})") from None


def read_json(path, *, limit: int = MAX_JSON_BYTES, max_depth: int = MAX_JSON_DEPTH, what: str = "JSON file"):
    """A JSON file read with :func:`read_text` and parsed with :func:`parse_json`."""
    return parse_json(read_text(path, limit=limit, what=what), path, max_depth=max_depth)


def read_json_object(path, **kw) -> dict:
    """:func:`read_json` of a file that must hold a JSON object."""
    value = read_json(path, **kw)
    if not isinstance(value, dict):
        raise UnreadableFile(path, f"holds a JSON {type(value).__name__}, expected an object")
    return value


def kind_of(path) -> str | None:
    """``"file"``, ``"folder"``, ``"link"`` (dangling or to a non-regular file), another kind, or None if absent.

    Never follows a link to decide more than its target's kind, never opens anything.
    """
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError:
        return "unreachable path"
    if stat.S_ISLNK(st.st_mode):
        try:
            target = os.stat(path)
        except OSError:
            return "link"
        return {stat.S_IFREG: "file", stat.S_IFDIR: "folder"}.get(stat.S_IFMT(target.st_mode), "link")
    return _kind(st.st_mode)


def _kind(mode: int) -> str:
    if stat.S_ISREG(mode):
        return "file"
    if stat.S_ISDIR(mode):
        return "folder"
    if stat.S_ISFIFO(mode):
        return "FIFO"
    if stat.S_ISCHR(mode):
        return "character device"
    if stat.S_ISBLK(mode):
        return "block device"
    if stat.S_ISSOCK(mode):
        return "socket"
    return "special file"


def is_file(path) -> bool:
    """``Path.is_file`` that answers False instead of raising (a name too long, a loop of links, ...)."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False
