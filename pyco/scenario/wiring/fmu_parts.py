"""``fmu = "my_part.fmu"`` in a part's table: the part taken from a user's FMU.

After every table has wired its parts, each component whose table names an FMU is replaced by
a :class:`~pyco.components.fmu_part.FmuPart` of the same name, period, offset, inputs and
outputs; the connections and their delays stay, so pyco's master steps the FMU exactly where
it stepped the Python part.  The FMU's variables are checked against the part's inputs and
outputs here, before anything runs (one line, exit 2, for a missing or mistyped variable).
Which components a table's keys replace is declared by its part (``PartSpec.fmu_slots``,
``PartSpec.fmu_component``): ``fmu`` for its main component, ``<prefix>fmu`` for the others
of a table of several (``[estimators] thrust_fmu``, ``[observer] filter_fmu``); a slot's
adapter turns the FMU's outputs into the part's events and stop requests.  The run's record
names each FMU (:func:`record_fmu`).
"""

from __future__ import annotations

from ...components.fmu_part import FmuPart, FmuPartError
from ...errors import ScenarioError
from ...parts import Board, FmuSlot, all_parts

KEYS = ("fmu", "fmu_variables", "fmu_parameters")


def fmu_slots() -> dict[str, tuple[FmuSlot, ...]]:
    """The tables whose components can come from an FMU, and their slots."""
    return {p.name: p.all_fmu_slots for p in all_parts() if p.all_fmu_slots}


def fmu_tables() -> dict[str, str]:
    """The tables whose main part can come from an FMU (key ``fmu``), and the component it replaces."""
    return {t: s.component for t, slots in fmu_slots().items() for s in slots if not s.prefix}


def replace(b: Board) -> None:
    """Each component whose table names an FMU becomes an :class:`FmuPart` wrapping the Python part."""
    for table, slots in fmu_slots().items():
        t = b.scn.tables.get(table)
        if t is None:
            continue
        for slot in slots:
            if getattr(t, slot.key()) is None:
                _no_fmu_keys(b, table, t, slot)
            else:
                _replace_one(b, table, slot, t)


def _no_fmu_keys(b: Board, table: str, t, slot: FmuSlot) -> None:
    for key in KEYS[1:]:
        if getattr(t, slot.key(key)):
            where = b.where(table, slot.key(key))
            raise ScenarioError(f"{where}: needs [{table}] {slot.key()} (the FMU they describe)")


def _replace_one(b: Board, table: str, slot: FmuSlot, t) -> None:
    name = slot.component
    index = next((k for k, c in enumerate(b.components) if c.name == name), None)
    if index is None:
        raise ScenarioError(f"{b.where(table, slot.key())}: replaces the {name}, which this scenario does not wire")
    if slot.check is not None:
        slot.check(b)
    old = b.components[index]
    connected = {c.target for c in b.connections}
    read = {c.source for c in b.connections}
    try:
        b.components[index] = FmuPart(
            old,
            getattr(t, slot.key()),
            variables=getattr(t, slot.key("fmu_variables")),
            parameters=getattr(t, slot.key("fmu_parameters")),
            optional_inputs=[i for i in old.inputs if f"{name}.{i}" not in connected],
            # stamp: pyco stamps the sample time, as every part does
            optional_outputs=[o for o in old.outputs if f"{name}.{o}" not in read or o == "stamp"],
            adapter=slot.adapter(old) if slot.adapter is not None else None,
        )
    except FmuPartError as exc:
        raise ScenarioError(f"{b.where(table, slot.key(exc.key))}: {exc}") from None
    record_fmu(b, name, b.components[index].path, b.components[index].md)


def record_fmu(b: Board, component: str, path, md) -> None:
    """Name the FMU a component comes from in the run's settings (``summary["settings"]["fmus"]``:
    file, model, GUID, SHA-256; :func:`pyco.fmu.identity`), which the printout and the plot's title show."""
    from ...fmu import identity

    b.settings.setdefault("fmus", {})[component] = identity(path, md)
