"""From a validated scenario to a :class:`~pyco.master.System`: the parts wired on a board.

:func:`build` creates the plant and a :class:`~pyco.parts.board.Board`, then lets each part
(:func:`pyco.parts.all_parts`, in the order of the data flow) that the scenario has add its
components, its connections, the main signals it provides and its settings.  The built-in
parts, each in its own module of :mod:`pyco.parts`:

==============  ==========================================================
``observer``    ideal observer or camera (and the low-pass filter)
``controller``  the divergence controller and the actuator connection
``horizontal``  the horizontal loop (planar plant)
``covariance``  the covariance monitor of the loop named by ``axis``
``adaptive``    the adaptive gain driving that loop's ``gain`` input
``detector``    the oscillation detector
``supervisor``  the landing supervisor driving ``theta_ref``, ``cov_ref``, ``i``
``estimators``  thrust- and gain-based height estimates
``envelope``    the experiment's envelope: a run that leaves it stops as ``runaway``
==============  ==========================================================

Then a part whose table names an FMU (``[controller] fmu = "my_controller.fmu"``) is
replaced by that FMU, at the same period, offset and connections (:mod:`.fmu_parts`).

A component input that no part drives keeps its declared default (the
controller's gain without ``[adaptive]``, its set point without
``[supervisor]``): the master wires it to a recorded constant.
"""

from __future__ import annotations

from ...errors import PycoError, ScenarioError, SystemBuildError
from ...master import Connection, System
from ...parts import Board, all_parts
from . import fmu_parts


def build(scn) -> System:
    """The :class:`~pyco.master.System` of a scenario (its main signals and settings declared)."""
    board = build_board(scn)
    for part in all_parts():
        if scn.has(part.name):
            try:
                part.wire(board)
            except ScenarioError:
                raise
            except ValueError as exc:  # a component's own check (e.g. a plant mass beyond its bounds)
                raise ScenarioError(f"{scn.where}: [{part.name}] {exc}") from None
    fmu_parts.replace(board)  # a part taken from a user's FMU (``fmu = ...`` in its table)
    return system_of(board)


def system_of(b: Board) -> System:
    """The system of a wired board."""
    try:
        return System(
            b.plant,
            b.components,
            [Connection(*link) for link in b.connections],
            ticks_per_second=b.scn.run.ticks_per_second,
            main=b.main,
            settings=b.settings,
        )
    except SystemBuildError as exc:
        # the one way a valid scenario fails here: a period or delay that is not whole ticks
        raise ScenarioError(f"{b.scn.where}: [run] ticks_per_second = {b.scn.run.ticks_per_second}: {exc}") from None


def _check_plant(scn, plant, fmu, planar: bool) -> None:
    if planar and "thrust_x" not in plant.inputs:
        raise ScenarioError(
            f"{scn.where}: [horizontal]: needs a planar plant (PlanarQuadrotor), {fmu.name} has no input thrust_x"
        )
    if planar and "thrust" not in plant.inputs:
        raise ScenarioError(f"{scn.where}: [horizontal]: needs a thrust-controlled planar plant")


def build_board(scn) -> Board:
    """Create the plant of a scenario and the board its parts are wired on."""
    from ...fmu import FmuPlant
    from ..load import effective_loop, plant_mapping, resolve_fmu

    fmu = resolve_fmu(scn)
    names = plant_mapping(scn, fmu)  # pyco's names of the FMU's variables (z, thrust, m, ...)
    try:
        plant = FmuPlant(fmu, parameters=scn.plant.parameters, names=names.names, constants=names.constants)
    except PycoError as exc:
        raise ScenarioError(f"{scn.where}: [plant]: {exc}") from None
    planar = scn.has("horizontal")
    _check_plant(scn, plant, fmu, planar)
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
    if fmu.suffix == ".fmu" and not _shipped(fmu):
        fmu_parts.record_fmu(board, "plant", fmu, plant.md)
    return board


def _shipped(fmu) -> bool:
    """The FMU is one of pyco's shipped plants."""
    from ...paths import fmu_dir

    return fmu.resolve().parent.parent == fmu_dir().resolve()


__all__ = ["Board", "build", "build_board", "system_of"]
