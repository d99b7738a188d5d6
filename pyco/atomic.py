"""Writing files atomically: through a temporary file in the same folder and ``os.replace``.

A reader sees the old file or the new one, never half of one; on failure the
temporary file is removed and the error names the file being written.
:func:`jsonable` makes a record JSON-ready (numpy numbers, non-finite floats).
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import IO, Any

import numpy as np


def _name_the_file(exc: BaseException, path: Path) -> None:
    """An OSError of a write (``ENOSPC`` from ``write``/``close``) names no file: name the one written."""
    if isinstance(exc, OSError) and exc.filename is None:
        exc.filename = str(path)


def write_atomic(path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and ``os.replace`` (mode 0644)."""
    write_chunks_atomic(path, [data])


def write_chunks_atomic(path, chunks) -> None:
    """Write ``chunks`` (all text or all bytes) to ``path`` through a temporary file and
    ``os.replace`` (mode 0644); on failure the temporary file is removed and the error names ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    from .leftovers import tmp_prefix  # the writer's pid in the name: a later run removes it if we are killed

    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=tmp_prefix(path.name), suffix=".tmp")
    try:
        it = iter(chunks)
        first = next(it, "")
        binary = isinstance(first, bytes)
        f: IO[Any] = os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", newline="", encoding="utf-8")
        with f:
            f.write(first)
            for c in it:
                f.write(c)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException as exc:
        _name_the_file(exc, path)
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def jsonable(v):
    """``v`` with numpy scalars made Python numbers, non-finite floats ``None`` and keys strings."""
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if math.isfinite(v) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    return v
