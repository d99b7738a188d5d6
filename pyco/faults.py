"""Faults of the environment, not of a run: a full disk, a file size limit, a read-only file system.

Such a fault stops the whole command (a sweep does not fail its points one by one) in one line
that names the file and the errno (:func:`environment_fault`).
"""

from __future__ import annotations

import errno
import os

from .errors import printable

#: the errors of the environment a write can meet: no space, no quota, the file size limit, read-only
ENVIRONMENT_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS})


def errno_text(number: int | None) -> str:
    """``"errno 28 ENOSPC"`` (or ``""`` for none)."""
    if not number:
        return ""
    return f"errno {number} {errno.errorcode.get(number, '?')}"


def environment_fault(exc: BaseException) -> str | None:
    """``FILE: no space left on device [errno 28 ENOSPC]`` for an environment fault, else None."""
    if not isinstance(exc, OSError) or exc.errno not in ENVIRONMENT_ERRNOS:
        return None
    name = exc.filename
    where = f"{printable(os.fsdecode(name) if isinstance(name, bytes) else str(name))}: " if name else ""
    return f"{where}{os.strerror(exc.errno).lower()} [{errno_text(exc.errno)}]"
