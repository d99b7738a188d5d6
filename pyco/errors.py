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
