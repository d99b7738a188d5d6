"""From a validated scenario to a :class:`~pyco.master.System`: one small module per table.

:func:`build` creates the plant and a :class:`Board`, then lets each part that
the scenario has add its components, its connections and the main signals it
provides, in the order of the data flow:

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

from ...errors import ScenarioError
from . import (
    adaptive,
    controller,
    covariance,
    detector,
    envelope,
    estimators,
    fmu_parts,
    horizontal,
    observer,
    supervisor,
)
from .board import Board, build_board

#: the parts, in the order they are wired
PARTS = (
    ("observer", observer.wire),
    ("controller", controller.wire),
    ("horizontal", horizontal.wire),
    ("covariance", covariance.wire),
    ("adaptive", adaptive.wire),
    ("detector", detector.wire),
    ("supervisor", supervisor.wire),
    ("estimators", estimators.wire),
    ("envelope", envelope.wire),
)


def build(scn):
    """The :class:`~pyco.master.System` of a scenario (its main signals and settings declared)."""
    board = build_board(scn)
    for table, wire in PARTS:
        if scn.has(table):
            try:
                wire(board)
            except ScenarioError:
                raise
            except ValueError as exc:  # a component's own check (e.g. a plant mass beyond its bounds)
                raise ScenarioError(f"{scn.where}: [{table}] {exc}") from None
    fmu_parts.replace(board)  # a part taken from a user's FMU (``fmu = ...`` in its table)
    return board.system()


__all__ = ["Board", "build", "PARTS"]
