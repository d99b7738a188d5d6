"""``fmu = "my_part.fmu"`` in a part's table: the part taken from a user's FMU.

After every table has wired its parts, each part whose table names an FMU is replaced by a
:class:`~pyco.components.fmu_part.FmuPart` of the same name, period, offset, inputs and
outputs; the connections and their delays stay, so pyco's master steps the FMU exactly where
it stepped the Python part.  The FMU's variables are checked against the part's inputs and
outputs here, before anything runs (one line, exit 2, for a missing or mistyped variable).
Which component a table's ``fmu`` replaces is declared by its part (``PartSpec.fmu_component``).
"""

from __future__ import annotations

from ...components.fmu_part import FmuPart, FmuPartError
from ...errors import ScenarioError
from ...parts import Board, all_parts


def fmu_tables() -> dict[str, str]:
    """The tables whose part can come from an FMU, and the name of the component it replaces."""
    return {p.name: p.fmu_component for p in all_parts() if p.fmu_component}


def replace(b: Board) -> None:
    """Each part whose table names an ``fmu`` becomes an :class:`FmuPart` wrapping the Python part."""
    for table, name in fmu_tables().items():
        t = b.scn.tables.get(table)
        if t is None:
            continue
        if t.fmu is None:
            _no_fmu_keys(b, table, t)
            continue
        _replace_one(b, table, name, t)


def _no_fmu_keys(b: Board, table: str, t) -> None:
    for key in ("fmu_variables", "fmu_parameters"):
        if getattr(t, key):
            raise ScenarioError(f"{b.where(table, key)}: needs [{table}] fmu (the FMU they describe)")


def _replace_one(b: Board, table: str, name: str, t) -> None:
    index = next(k for k, c in enumerate(b.components) if c.name == name)
    old = b.components[index]
    connected = {c.target for c in b.connections}
    read = {c.source for c in b.connections}
    try:
        b.components[index] = FmuPart(
            old,
            t.fmu,
            variables=t.fmu_variables,
            parameters=t.fmu_parameters,
            optional_inputs=[i for i in old.inputs if f"{name}.{i}" not in connected],
            # stamp: pyco stamps the sample time, as every part does
            optional_outputs=[o for o in old.outputs if f"{name}.{o}" not in read or o == "stamp"],
        )
    except FmuPartError as exc:
        raise ScenarioError(f"{b.where(table, exc.key)}: {exc}") from None
