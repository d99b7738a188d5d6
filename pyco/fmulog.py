"""The log messages of an FMU's binary, printed as pyco's own escaped lines.

FMPy's default logger prints whatever the binary sends (``[ERROR] ...``) raw on stdout: an
FMU could move the cursor, clear the screen or forge a ``pyco: error:`` line.  The sessions of
pyco (:class:`pyco.fmu.FmuSession`) give the binary this logger instead: every message is one
line ``pyco: note: FMU INSTANCE: [STATUS] MESSAGE`` on stderr, escaped by
:func:`pyco.errors.printable` (a newline in a message included).
"""

from __future__ import annotations

import sys

from .errors import printable

_LABELS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")


def say(instance: str, status: int, message) -> None:
    """Print one log message of an FMU (bytes or str) as one escaped note line on stderr."""
    text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message or "")
    label = _LABELS[status] if 0 <= status < len(_LABELS) else str(status)
    stream = sys.stderr
    if stream is None:
        return
    try:
        print(f"pyco: note: FMU {printable(instance)}: [{label}] {printable(text)}", file=stream, flush=True)
    except (OSError, ValueError):  # a stderr that is closed or full loses the message, nothing else
        pass


def fmi2_callbacks(instance: str):
    """FMI 2 callback functions whose logger is :func:`say` (keep them alive as long as the instance)."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    def logger(env, name, status, category, message):
        say(instance, status, message)

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return cb


def fmi3_logger(instance: str):
    """An FMI 3 ``logMessage`` callback (a Python function; FMPy wraps and keeps it)."""

    def log_message(env, status, category, message):
        say(instance, status, message)

    return log_message
