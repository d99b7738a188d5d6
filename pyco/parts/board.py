"""The board the parts of a scenario are wired on: plant, components, links, main signals.

The scenario's loader creates the plant and the board (:func:`pyco.scenario.wiring.build`),
each part's ``wire`` adds its components and links to it, and the loader turns it into a
:class:`~pyco.master.System`.  The board imports nothing from the master or the
scenarios, so that a part module (which the results, plots and sweeps read too) stays
below them.

What one part wires and a later one reads -- the vertical loop's measurement, its capture
time, the loop's efference copy -- is *provided* by the first (:meth:`Board.provide`) and
read by name (:meth:`Board.signal`); reading a signal that no part has provided yet is an
error that names the part order, instead of an empty string wired into the system.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from ..errors import SystemBuildError


def stream_seed(seed: int, stream: int) -> int:
    """An independent, reproducible seed per random stream of a run."""
    return int(np.random.SeedSequence([seed, stream]).generate_state(1)[0])


#: random streams of a run (a new stream gets a new number; existing ones never change)
NOISE_STREAM, TEXTURE_STREAM, PIXEL_STREAM = 1, 2, 3


class Link(NamedTuple):
    """A connection of the board: ``target`` (``"component.input"``) reads ``source``, ``delay`` s late."""

    target: str
    source: str
    delay: float = 0.0


@dataclass
class Board:
    """What the parts of a scenario share while they are wired.

    Attributes
    ----------
    scn : Scenario
        The validated scenario (``scn.controller.gain``, ``scn.has("adaptive")``).
    plant : FmuPlant
    period : float
        The control period T in s.
    mass, g : float
        The robot's mass and gravity in the efference copy.
    planar : bool
        The scenario has a horizontal loop.
    components, connections : list
        What the parts added (:meth:`add`, :meth:`connect`).
    main : dict
        Short name -> full signal name of the main signals (the first columns of
        ``timeseries.csv``, in this order).
    settings : dict
        The effective main settings (``summary["settings"]``).
    provided : dict
        The signals that parts provide to the parts wired after them (:meth:`provide`).
    """

    scn: Any
    plant: Any
    period: float
    mass: float
    g: float
    planar: bool
    components: list = field(default_factory=list)
    connections: list[Link] = field(default_factory=list)
    main: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    provided: dict[str, str] = field(default_factory=dict)

    # -- the signals one part provides to the parts after it --------------------------
    def provide(self, what: str, signal: str) -> None:
        """Offer ``signal`` under the name ``what`` to the parts wired after this one."""
        self.provided[what] = signal

    def signal(self, what: str) -> str:
        """The signal provided as ``what``; an error if no part wired before provides it."""
        if what not in self.provided:
            raise SystemBuildError(
                f"no part wired so far provides {what!r} (provided: {', '.join(self.provided) or 'nothing'}); "
                "a part that reads it must have a larger PartSpec.order than the part that provides it"
            )
        return self.provided[what]

    @property
    def measurement(self) -> str:
        """The signal the vertical loop controls on (observer or filter output; [observer])."""
        return self.signal("measurement")

    @property
    def measurement_x(self) -> str:
        """The horizontal measurement (planar plant; [observer])."""
        return self.signal("measurement_x")

    @property
    def stamp(self) -> str:
        """The capture time of the measurement ([observer])."""
        return self.signal("stamp")

    @property
    def command(self) -> str:
        """The vertical loop's efference copy (``controller.thrust`` or ``controller.vz_cmd``; [controller])."""
        return self.signal("command")

    # -- the monitored loop -----------------------------------------------------------
    @property
    def loop_command(self) -> str:
        """The efference copy of the monitored loop (thrust in N, or a velocity command in m/s)."""
        return self.command if self.axis == "z" else "horizontal.thrust"

    @property
    def axis(self) -> str:
        """The loop that the covariance, adaptive gain and supervisor act on."""
        cov = self.scn.covariance
        return cov.axis if cov is not None else "z"

    @property
    def loop(self) -> str:
        """The controller component of :attr:`axis`."""
        return "controller" if self.axis == "z" else "horizontal"

    @property
    def loop_measurement(self) -> str:
        return self.measurement if self.axis == "z" else self.measurement_x

    @property
    def delay(self) -> float:
        return self.scn.observer.delay

    # -- adding ------------------------------------------------------------------------
    def add(self, *components) -> None:
        self.components.extend(components)

    def connect(self, target: str, source: str, delay: float = 0.0) -> None:
        self.connections.append(Link(target, source, delay))

    def where(self, table: str, key: str | None = None) -> str:
        return f"{self.scn.where}: [{table}]" + (f" {key}" if key else "")
