"""The interface between the co-simulation master and its discrete components.

A component is a sampled block: the master calls :meth:`Component.step` at
``offset, offset + period, offset + 2 period, ...`` (exact integer ticks), hands
it the current values of its inputs (in the order of :attr:`Component.inputs`)
and holds the returned outputs (zero-order hold) until the next call.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence


class Component(abc.ABC):
    """Base class of the master's discrete components.

    Subclasses set the class (or instance) attributes :attr:`inputs`,
    :attr:`outputs` and :attr:`units`, and implement :meth:`step`.

    Parameters
    ----------
    name : str
        Instance name; signals are addressed as ``"<name>.<output>"``.
    period : float
        Sample period in seconds (> 0).
    offset : float, optional
        Time of the first sample in seconds (default 0).
    """

    #: local names of the inputs, in the order :meth:`step` receives them
    inputs: tuple[str, ...] = ()
    #: names of the outputs, in the order :meth:`step` returns them
    outputs: tuple[str, ...] = ()
    #: unit of each output ("" or "1" for dimensionless)
    units: dict[str, str] = {}
    #: inputs that may be left unconnected, and the constant value they then hold
    input_defaults: dict[str, float] = {}
    #: unit of each input (for the recorded constant of an unconnected one)
    input_units: dict[str, str] = {}
    #: what each input and output means, by name (the part FMU's model description says the same)
    docs: dict[str, str] = {}

    def __init__(self, name: str, period: float, offset: float = 0.0):
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise ValueError(f"{name}: period must be a positive number of seconds, got {period!r}")
        if not (isinstance(offset, (int, float)) and math.isfinite(offset) and offset >= 0):
            raise ValueError(f"{name}: offset must be a non-negative number of seconds, got {offset!r}")
        self.name = name
        self.period = float(period)
        self.offset = float(offset)
        #: set to a stop reason (e.g. ``"detector"``) to ask the master to stop
        self.stop_request: str | None = None
        #: discrete events ``(time, kind, details)`` reported to the result
        self.events: list[tuple[float, str, dict]] = []

    def initial_outputs(self) -> Sequence[float]:
        """Outputs seen by other components before this one first fires."""
        return (0.0,) * len(self.outputs)

    def reset(self) -> None:
        """Restore the initial internal state (called once before a run)."""
        self.stop_request = None
        self.events = []

    def close(self) -> None:
        """Release what :meth:`reset` acquired (an FMU instance, a file); the master calls it
        after every run, also one that failed.  Nothing by default."""
        return None

    @abc.abstractmethod
    def step(self, t: float, u: Sequence[float]) -> Sequence[float]:
        """Fire at time ``t`` (s) with input values ``u``; return the outputs."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, period={self.period!r})"
