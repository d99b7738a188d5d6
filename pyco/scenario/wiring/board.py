"""The board the parts of a scenario are wired on: plant, components, connections, main signals."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ...errors import PycoError, ScenarioError, SystemBuildError
from ...master import Connection, System

if TYPE_CHECKING:
    from ...fmu import FmuPlant
    from ..load import Scenario


def stream_seed(seed: int, stream: int) -> int:
    """An independent, reproducible seed per random stream of a run."""
    return int(np.random.SeedSequence([seed, stream]).generate_state(1)[0])


#: random streams of a run (a new stream gets a new number; existing ones never change)
NOISE_STREAM, TEXTURE_STREAM, PIXEL_STREAM = 1, 2, 3


@dataclass
class Board:
    """What the parts of a scenario share while they are wired.

    Attributes
    ----------
    scn : Scenario
    plant : FmuPlant
    period : float
        The control period T in s.
    mass, g : float
        The robot's mass and gravity in the efference copy.
    planar : bool
        The scenario has a horizontal loop.
    measurement : str
        The signal the vertical loop controls on (observer or filter output).
    measurement_x : str
        The horizontal measurement (planar plant).
    stamp : str
        The capture time of the measurement.
    command : str
        The vertical loop's efference copy (``controller.thrust`` or ``controller.vz_cmd``).
    """

    scn: Scenario
    plant: FmuPlant
    period: float
    mass: float
    g: float
    planar: bool
    components: list = field(default_factory=list)
    connections: list = field(default_factory=list)
    main: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    measurement: str = ""
    measurement_x: str = ""
    stamp: str = ""
    command: str = ""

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

    def add(self, *components) -> None:
        self.components.extend(components)

    def connect(self, target: str, source: str, delay: float = 0.0) -> None:
        self.connections.append(Connection(target, source, delay))

    def where(self, table: str, key: str | None = None) -> str:
        return f"{self.scn.where}: [{table}]" + (f" {key}" if key else "")

    def system(self) -> System:
        try:
            return System(
                self.plant,
                self.components,
                self.connections,
                ticks_per_second=self.scn.run.ticks_per_second,
                main=self.main,
                settings=self.settings,
            )
        except SystemBuildError as exc:
            # the one way a valid scenario fails here: a period or delay that is not whole ticks
            raise ScenarioError(
                f"{self.scn.where}: [run] ticks_per_second = {self.scn.run.ticks_per_second}: {exc}"
            ) from None


def build_board(scn) -> Board:
    """Create the plant of a scenario and the board its parts are wired on."""
    from ...fmu import FmuPlant
    from ..load import effective_loop, resolve_fmu

    fmu = resolve_fmu(scn)
    try:
        plant = FmuPlant(fmu, parameters=scn.plant.parameters)
    except PycoError as exc:
        raise ScenarioError(f"{scn.where}: [plant]: {exc}") from None
    planar = scn.has("horizontal")
    if planar and "thrust_x" not in plant.inputs:
        raise ScenarioError(
            f"{scn.where}: [horizontal]: needs a planar plant (PlanarQuadrotor), {fmu.name} has no input thrust_x"
        )
    if planar and "thrust" not in plant.inputs:
        raise ScenarioError(f"{scn.where}: [horizontal]: needs a thrust-controlled planar plant")
    for needed in ("z", "vz"):
        if needed not in plant.outputs:
            raise ScenarioError(
                f"{scn.where}: [plant] fmu: {fmu.name} has no output {needed!r}, expected a "
                "quadrotor plant with outputs z and vz"
            )
    ob = scn.observer
    loop = effective_loop(scn)
    period, mass = loop["period"], loop["mass"]
    board = Board(scn=scn, plant=plant, period=period, mass=mass, g=plant.parameter("g"), planar=planar)
    board.main.update({"z": "plant.z", "vz": "plant.vz"})
    if planar:
        board.main.update({"x": "plant.x", "vx": "plant.vx"})
    board.settings.update(
        {
            "plant": fmu.stem,
            **{k: v for k, v in scn.plant.parameters.items()},
            "observer": ob.kind,
            "observer_period": ob.period,
            "delay": ob.delay,
            "period": period,
            "mass": mass,
        }
    )
    return board
