"""``pyco scenarios --copy NAME DIR``: a shipped scenario and every file it references, to edit.

A shipped scenario names files relative to itself (``[estimators] calibration =
"calibrations/hover_ideal.json"``, ``[observer] texture``, a part's or the plant's ``fmu``).
:func:`copy_scenario` writes the scenario into ``DIR`` with each of those files beside it, at
its path within the shipped scenarios' folder (``DIR/calibrations/hover_ideal.json``; a file
from elsewhere directly in ``DIR``), and rewrites a reference that changes with that move
(``"../calibrations/..."`` of ``paper/edge_landing``), so the copy runs from ``DIR``.  A
shipped plant named by its model (``fmu = "VerticalQuadrotor"``) stays a name.

Refusals are one line and leave nothing behind: an unknown scenario, a ``DIR`` that is a
file, a file in ``DIR`` that the copy would replace with other contents (a file of the same
contents is left as it is), and a copy that does not load.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import PycoError, printable
from . import schema as S


@dataclass(frozen=True)
class Reference:
    """A file a scenario names: ``table``, ``key``, the value as written, the file and where it goes in ``DIR``."""

    table: str
    key: str
    written: str
    source: Path
    target: str


def _is_file_reference(table: str, key: str, value) -> bool:
    if not isinstance(value, str) or not value:
        return False
    spec = S.TABLES[table].specs().get(key) if table in S.TABLES else None
    if table == "plant" and key == "fmu":
        return value.endswith(".fmu") or "/" in value or "\\" in value
    return spec is not None and spec.kind == "path"


def references(path: Path, raw: dict) -> list[Reference]:
    """The files the scenario ``path`` (parsed: ``raw``) names, with where each goes in a copy."""
    from ..paths import scenario_dir

    base = scenario_dir().resolve()
    out = []
    for table, content in raw.items():
        if not isinstance(content, dict):
            continue
        for key, value in content.items():
            if not _is_file_reference(table, key, value):
                continue
            source = (path.resolve().parent / value).resolve()
            try:
                target = source.relative_to(base).as_posix()
            except ValueError:
                target = source.name
            out.append(Reference(table, key, value, source, target))
    return out


def _rewrite(text: str, ref: Reference, where: str) -> str:
    """The scenario text with the value of ``ref`` replaced by its place in the copy."""
    if ref.written == ref.target:
        return text
    pattern = re.compile(rf"^(\s*{re.escape(ref.key)}\s*=\s*)([\"']){re.escape(ref.written)}\2", re.MULTILINE)
    found = pattern.findall(text)
    if len(found) != 1:
        raise PycoError(f"{where}: [{ref.table}] {ref.key}: cannot rewrite {ref.written!r} for the copy")
    return pattern.sub(lambda m: f"{m.group(1)}{m.group(2)}{ref.target}{m.group(2)}", text)


def _plan(path: Path, dest: Path) -> dict[Path, bytes]:
    """Every file of the copy (its path in ``dest`` -> its bytes), checked before anything is written."""
    from .load import parse_toml

    where = printable(str(path))
    text = path.read_text(encoding="utf-8")
    raw = parse_toml(text, where)
    files: dict[Path, bytes] = {}
    for ref in references(path, raw):
        if not ref.source.is_file():
            raise PycoError(f"{where}: [{ref.table}] {ref.key}: file not found: {printable(str(ref.source))}")
        text = _rewrite(text, ref, where)
        files[dest / ref.target] = ref.source.read_bytes()
    files = {dest / path.name: text.encode("utf-8"), **files}
    return files


def _check_targets(files: dict[Path, bytes], dest: Path) -> dict[Path, bytes]:
    """The files to write (those that are not there with these contents); a different file there is refused."""
    if dest.exists() and not dest.is_dir():
        raise PycoError(f"{printable(str(dest))}: exists and is not a folder")
    todo = {}
    for target, data in files.items():
        if target.is_dir() or (target.exists() and not target.is_file()):
            raise PycoError(f"{printable(str(target))}: exists and is not a file; copy into another folder")
        if target.is_file():
            if target.read_bytes() != data:
                raise PycoError(
                    f"{printable(str(target))}: exists with other contents; not overwritten (copy into another folder)"
                )
            continue
        todo[target] = data
    return todo


def copy_scenario(name: str, dest) -> list[Path]:
    """Copy the shipped scenario ``name`` (or a scenario file) with its files into ``dest``; return
    the scenario copy, then its files.  Raises :class:`~pyco.errors.PycoError` (one line), leaving
    nothing behind."""
    from ..atomic import write_atomic
    from ..paths import scenario_path
    from .load import load

    path = scenario_path(name)
    if not path.is_file():
        raise PycoError(f"{printable(str(name))}: no such scenario (pyco scenarios lists them)")
    dest = Path(dest)
    files = _plan(path, dest)
    todo = _check_targets(files, dest)
    made: list[Path] = []
    try:
        for target, data in todo.items():
            _make_parents(target.parent, dest, made)
            write_atomic(target, data)
            made.append(target)
        load(dest / path.name)  # the copy runs from dest
    except BaseException:
        for p in reversed(made):  # files, then the folders made for them
            (p.rmdir if p.is_dir() else p.unlink)()
        raise
    return list(files)


def _make_parents(folder: Path, dest: Path, made: list[Path]) -> None:
    """Create ``folder`` (and missing parents), noting each folder made in ``made``."""
    missing = [p for p in (folder, *folder.parents) if not p.exists()]
    for p in reversed(missing):
        os.mkdir(p)
        made.append(p)
