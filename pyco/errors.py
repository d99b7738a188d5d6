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
#: carriage return, escape, CSI U+009B, ...), DEL, the Unicode line and paragraph separators and the
#: bidirectional marks, embeddings, overrides and isolates (U+202E shows the rest of a line reversed)
_UNSAFE = (
    set(range(0x20))
    | {0x7F}
    | set(range(0x80, 0xA0))
    | {0x2028, 0x2029}
    | {0x061C, 0x200E, 0x200F}
    | set(range(0x202A, 0x202F))
    | set(range(0x2066, 0x206A))
)


def printable(text: str) -> str:
    """``text`` with control, line-separator and bidi characters escaped (``\\n``, ``\\x1b``, ``\\u202e``).

    The one escaping function of pyco: keys, values, paths, FMU names and descriptions, zip entry
    names and FMPy's messages quoted in a message or printed go through this, so that every error
    stays one line on the terminal and no input can forge a line, move the cursor or reverse text.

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


def printable_lines(text: str) -> str:
    """``text`` with its newlines kept and every line made :func:`printable` (for multi-line printouts)."""
    return "\n".join(printable(line) for line in text.split("\n"))
