"""The system a master runs: a plant, its sampled components and their connections.

:class:`System` checks everything that can be checked before a run: names,
connection ends, delays, unconnected inputs (wired to their declared default),
the tick, and the firing order of the zero-delay graph (an algebraic loop among
components is rejected).  What it builds is read by
:func:`pyco.master.schedule.compile_schedule`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..components.base import Component
from ..errors import SystemBuildError
from ..timebase import check_all, choose_ticks_per_second

#: the name of the plant in signal names (``plant.z``)
PLANT = "plant"


@dataclass(frozen=True)
class Connection:
    """``target`` (``"comp.input"`` or ``"plant.input"``) reads ``source``
    (``"comp.output"`` or ``"plant.output"``), optionally ``delay`` seconds late."""

    target: str
    source: str
    delay: float = 0.0


@dataclass(frozen=True)
class StopBelow:
    """Stop the run after a plant step when ``signal <= threshold``, with ``reason``."""

    signal: str
    threshold: float = 0.0
    reason: str = "touchdown"


def touchdown(signal: str = "plant.z") -> StopBelow:
    """The touchdown stop: the height ``signal`` reaches 0."""
    return StopBelow(signal, 0.0, "touchdown")


def _split(ref: str, what: str) -> tuple[str, str]:
    if not isinstance(ref, str) or ref.count(".") != 1:
        raise SystemBuildError(f"{what} {ref!r}: expected 'component.signal'")
    a, b = ref.split(".")
    return a, b


class System:
    """A plant, its sampled components and their connections, checked when built.

    Parameters
    ----------
    plant : FmuPlant-like
        Has ``inputs``, ``outputs``, ``units``, ``start()``, ``set_inputs(values, t)``,
        ``do_step(t, h)``, ``get_outputs(t)``, ``close()``.
    components : sequence of Component
    connections : sequence of Connection
        Every component input must be connected exactly once; a plant input that
        is not connected keeps its start value.
    ticks_per_second : int, optional
        The tick; by default the coarsest one that represents every period,
        offset and delay exactly.
    main : dict, optional
        Short names of the main signals, e.g. ``{"z": "plant.z", "thrust":
        "controller.thrust"}``; by default the plant outputs under their own names.
    settings : dict, optional
        The main settings of the system (``{"gain": 20.0, ...}``), kept in the
        result as :attr:`~pyco.results.Result.settings` (``summary["settings"]``).
    """

    def __init__(
        self,
        plant,
        components: Sequence[Component],
        connections: Sequence[Connection],
        ticks_per_second: int | None = None,
        *,
        main: dict | None = None,
        settings: dict | None = None,
    ):
        self.plant = plant
        self.components = list(components)
        self.connections = list(connections)
        self.by_name = self._check_names()
        self.signals, self.units = self._signals()
        self.targets = self._check_connections()
        #: unconnected inputs wired to their declared default value
        self.input_constants = self._input_constants()
        index = set(self.signals)
        for tgt in list(self.targets) + list(self.input_constants):
            if tgt in index:
                raise SystemBuildError(f"{tgt} is both an input and an output name; rename one")
        #: every connection target -> the signal it reads (itself when delayed)
        self.target_source = {t: (t if con.delay > 0 else con.source) for t, con in self.targets.items()}
        self.settings = dict(settings or {})
        self.main = self._check_main(main)
        self.ticks_per_second, self.ticks = self._ticks(ticks_per_second)
        self.order = self._firing_order()

    # -- checks, one concern each ------------------------------------------------------
    def _check_names(self) -> dict[str, Component]:
        names = [c.name for c in self.components]
        for n in names:
            if n == PLANT or "." in n or not n:
                raise SystemBuildError(f"component name {n!r} is reserved or invalid")
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise SystemBuildError(f"duplicate component names: {sorted(dup)}")
        return {c.name: c for c in self.components}

    def _signals(self) -> tuple[list[str], dict[str, str]]:
        """Plant outputs, then every component's outputs, with their units."""
        plant = self.plant
        signals = [f"{PLANT}.{o}" for o in plant.outputs]
        units = {f"{PLANT}.{o}": plant.units.get(o, "") for o in plant.outputs}
        for c in self.components:
            if len(set(c.outputs)) != len(c.outputs):
                raise SystemBuildError(f"{c.name}: duplicate output names {c.outputs}")
            for o in c.outputs:
                signals.append(f"{c.name}.{o}")
                units[f"{c.name}.{o}"] = c.units.get(o, "")
        return signals, units

    def _check_target(self, con: Connection) -> None:
        tc, ti = _split(con.target, "connection target")
        if tc == PLANT:
            if ti not in self.plant.inputs:
                raise SystemBuildError(
                    f"connection target {con.target!r}: the plant has no input {ti!r} "
                    f"(inputs: {', '.join(self.plant.inputs)})"
                )
        elif tc not in self.by_name:
            raise SystemBuildError(f"connection target {con.target!r}: no component {tc!r}")
        elif ti not in self.by_name[tc].inputs:
            raise SystemBuildError(
                f"connection target {con.target!r}: {tc} has no input {ti!r} "
                f"(inputs: {', '.join(self.by_name[tc].inputs)})"
            )

    def _check_connections(self) -> dict[str, Connection]:
        targets: dict[str, Connection] = {}
        known = set(self.signals)
        for con in self.connections:
            self._check_target(con)
            sc, _ = _split(con.source, "connection source")
            if con.target in targets:
                raise SystemBuildError(f"{con.target} is connected twice")
            if con.source not in known:
                raise SystemBuildError(f"connection source {con.source!r} is not a signal of the system")
            if not (isinstance(con.delay, (int, float)) and math.isfinite(con.delay) and con.delay >= 0):
                raise SystemBuildError(f"{con.target}: delay must be >= 0 s, got {con.delay!r}")
            if con.delay > 0 and sc == PLANT:
                raise SystemBuildError(
                    f"{con.target}: a delay on a continuous plant output is not "
                    f"defined; sample it with a component first"
                )
            targets[con.target] = con
        return targets

    def _input_constants(self) -> dict[str, float]:
        constants: dict[str, float] = {}
        for c in self.components:
            defaults = getattr(c, "input_defaults", {}) or {}
            for i in c.inputs:
                tgt = f"{c.name}.{i}"
                if tgt not in self.targets:
                    if i not in defaults:
                        raise SystemBuildError(f"input {tgt} is not connected")
                    constants[tgt] = float(defaults[i])
        return constants

    def _check_main(self, main: dict | None) -> dict[str, str]:
        known = set(self.signals) | set(self.targets) | set(self.input_constants)
        if main is None:
            main = {o: f"{PLANT}.{o}" for o in self.plant.outputs}
        for alias, sig in main.items():
            if sig not in known:
                raise SystemBuildError(f"main signal {alias!r}: {sig!r} is not a signal of the system")
        return dict(main)

    def _ticks(self, ticks_per_second: int | None) -> tuple[int, dict[str, int]]:
        times = {}
        for c in self.components:
            times[f"{c.name}.period"] = c.period
            if c.offset:
                times[f"{c.name}.offset"] = c.offset
        for con in self.connections:
            if con.delay:
                times[f"{con.target} delay"] = con.delay
        if ticks_per_second is None:
            ticks_per_second = choose_ticks_per_second(times)
        elif not (isinstance(ticks_per_second, int) and ticks_per_second > 0):
            raise SystemBuildError(f"ticks_per_second must be a positive integer, got {ticks_per_second!r}")
        return ticks_per_second, check_all(times, ticks_per_second)

    def _dependencies(self) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
        """``(hard, soft)``: component -> the components it reads without delay / with a delay."""
        hard: dict[str, set[str]] = {c.name: set() for c in self.components}
        soft: dict[str, set[str]] = {c.name: set() for c in self.components}
        for con in self.connections:
            tc, _ = con.target.split(".")
            sc, _ = con.source.split(".")
            if tc == PLANT or sc == PLANT or (tc == sc and con.delay > 0):
                continue
            if tc == sc:
                raise SystemBuildError(f"algebraic loop: {con.source} -> {con.target} without delay")
            (soft if con.delay > 0 else hard)[tc].add(sc)
        return hard, soft

    def _firing_order(self) -> list[Component]:
        """Topological order of the zero-delay graph; delayed edges are honoured
        where they do not conflict (so receivers see a source's t = 0 value)."""
        hard, soft = self._dependencies()
        done: list[str] = []
        remaining = [c.name for c in self.components]
        while remaining:
            ready = [n for n in remaining if hard[n] <= set(done)]
            if not ready:
                raise SystemBuildError(
                    "algebraic loop without delay or sampling between " + " -> ".join(self._cycle(hard, remaining))
                )
            best = next((n for n in ready if soft[n] <= set(done)), ready[0])
            done.append(best)
            remaining.remove(best)
        return [self.by_name[n] for n in done]

    @staticmethod
    def _cycle(hard, remaining):
        # walk predecessors inside the remaining set until a node repeats
        node, path = remaining[0], []
        while node not in path:
            path.append(node)
            node = next(p for p in sorted(hard[node]) if p in remaining)
        return path[path.index(node) :] + [node]
