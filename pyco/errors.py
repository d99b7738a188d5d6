"""Exceptions of pyco.

Every user-facing mistake raises a subclass of :class:`PycoError` (itself a
``ValueError``); the CLI prints its one-line message and exits with
:attr:`PycoError.exit_code` without a traceback.
"""


class PycoError(ValueError):
    """A user-facing error with a one-line message."""

    exit_code = 2


class ScenarioError(PycoError):
    """A scenario file (or ``--set`` override) is invalid."""


class BuildError(PycoError):
    """``pyco build`` failed (Modelica error, unsupported construct, compiler)."""

    exit_code = 1


class ResourceError(PycoError):
    """The machine cannot do the work: no space left on a device, a temp folder that cannot be written.

    Exit code 1 (the work was started and could not be done), one line naming the folder.
    """

    exit_code = 1


class SystemBuildError(PycoError):
    """A co-simulation system is inconsistent (unknown signal, algebraic loop, ...)."""


class SimulationError(RuntimeError):
    """A co-simulation failed at run time (FMU status, NaN/inf in a signal)."""

    def __init__(self, message, time=None, component=None, signal=None):
        super().__init__(message)
        self.time = time
        self.component = component
        self.signal = signal


#: characters that must not reach a terminal raw in a one-line message: C0/C1 controls (newline,
#: carriage return, escape, ...), DEL and the Unicode line and paragraph separators
_UNSAFE = {c for c in range(0x20)} | {0x7F} | set(range(0x80, 0xA0)) | {0x2028, 0x2029}


def printable(text: str) -> str:
    """``text`` with control and line-separator characters escaped (``\\n``, ``\\x1b``, ``\\u2028``).

    Keys, values and paths quoted in a message go through this, so that every error stays
    one line on the terminal whatever the input holds.

    >>> printable("a\\nb\\u2028c")
    'a\\\\nb\\\\u2028c'
    """
    if not any(ord(c) in _UNSAFE for c in text):
        return text
    out = []
    for c in text:
        o = ord(c)
        if o not in _UNSAFE:
            out.append(c)
        elif c in "\n\r\t":
            out.append({"\n": "\\n", "\r": "\\r", "\t": "\\t"}[c])
        elif o < 0x100:
            out.append(f"\\x{o:02x}")
        else:
            out.append(f"\\u{o:04x}")
    return "".join(out)
