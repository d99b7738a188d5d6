"""The scenario schema: every table, key, type, default, unit, constraint and meaning, once.

Each table of a scenario file is a dataclass -- ``[run]`` and ``[plant]`` below,
the parts' tables declared by the parts (:mod:`pyco.parts`; the built-in ones in
:mod:`pyco.components.options`), collected here -- and each
key is a field whose metadata is a :class:`~pyco.spec.Spec` (type, unit,
bounds, description; the machinery is :mod:`pyco.spec`).  The loader
(:mod:`pyco.scenario.load`) checks a file against these classes and collects
every problem; the components (:mod:`pyco.components`) take their defaults
from these classes and check their options with :func:`check_options`, so a
default or a constraint has one definition.  ``docs/scenarios.md`` is generated
from this module (:func:`markdown`).

Why dataclasses and a small validator rather than pydantic or msgspec: the
tables are flat, the checks are a handful of bounds and cross-key rules, and
the messages must follow the project's one-line format
(``FILE: [table] key: what was wrong, what is expected``); a hand-written
validator of 200 lines does that without a dependency that would itself need
its errors rewritten.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..components.options import (
    Adaptive,
    Controller,
    Covariance,
    Detector,
    Envelope,
    Estimators,
    Horizontal,
    Observer,
    Supervisor,
)
from ..fitting import MIN_FIT_POINTS
from ..parts import all_parts, builtin_parts
from ..spec import (
    MAX_END_TIME,
    MAX_INT,
    MAX_MAGNITUDE,
    MAX_STRING,
    MAX_TICKS_PER_SECOND,
    REQUIRED,
    Spec,
    Table,
    check_options,
    key,
)


@dataclass(kw_only=True)
class Run(Table):
    NAME = "run"
    DOC = "The run: end time, seed, stops."
    end_time: float = key(REQUIRED, "float", "simulated time", "s", lo=0.0, lo_open=True, hi=MAX_END_TIME)
    seed: int = key(0, "int", "seed of every random choice of the run", lo=0, hi=2**32 - 1)
    name: str = key("", "str", "a short description (default: the file name)")
    ticks_per_second: int | None = key(
        None, "int", "the tick of the master (default: the coarsest exact one)", "1/s", lo=1, hi=MAX_TICKS_PER_SECOND
    )
    stop_on_touchdown: bool = key(True, "bool", "stop when the height z reaches 0")
    exchange: str = key(
        "pyco",
        "choice",
        "exchange semantics of the master: pyco (event-driven; a zero-delay link delivers within the "
        "instant, in dependency order) or jacobi (libcosim's fixed step of one tick: every part steps from "
        "the same communication point; a zero-delay link from a part arrives one tick late)",
        choices=("pyco", "jacobi"),
    )


@dataclass(kw_only=True)
class Plant(Table):
    NAME = "plant"
    DOC = (
        "The plant FMU and its parameter values. pyco reads a plant by the names of the shipped models "
        "(modelica/QuadrotorOF): the inputs thrust (or vz_cmd; thrust_x of the planar plant), the outputs z and "
        "vz (and az, v_air, thrust_effective, x, vx, ...), the parameters m, g, z0, vz0, ...; a plant FMU of "
        "another tool (FMI 2.0 or 3.0 Co-Simulation) whose names differ is mapped with fmu_variables and "
        "fmu_parameters (pyco/scenario/plant.py). A plant FMU with Model Exchange only is refused: pyco's "
        "master steps a plant with the FMU's own solver."
    )
    fmu: str = key(
        "VerticalQuadrotor",
        "str",
        "a shipped model (VerticalQuadrotor, PlanarQuadrotor, VelocityQuadrotor) or the path of an .fmu "
        "(relative to the scenario file; of a --set, to the current folder)",
    )
    fmi_version: str = key("2", "choice", "FMI version of a shipped model", choices=("2", "3"))
    parameters: dict = key(
        {},
        "numbers",
        "FMU parameter values, e.g. {z0 = 10, vz0 = -2}, by pyco's name where fmu_parameters maps it, else "
        "by the FMU's own; checked against the FMU's parameters and their min/max",
    )
    fmu_variables: dict = key(
        {},
        "names",
        "the FMU variable of each of pyco's plant signals that the FMU names otherwise, e.g. {thrust = "
        '"F_thrust", z = "altitude", vz = "climb_rate"} (default: the same name); each a Real (Float64) of '
        "the signal's causality (thrust an input, z an output); the plant must give z and vz and take thrust "
        "or vz_cmd",
    )
    fmu_parameters: dict = key(
        {},
        "mapping",
        "the values pyco's parts read from the plant (the mass m, gravity g, z0, ...) where the FMU names them "
        'otherwise: an FMU parameter, e.g. {m = "mass", z0 = "h0"}, or the value of one the FMU does not '
        "expose, e.g. {A = 0.04} (default: the FMU's parameter of the same name)",
    )


# --- the [sweep] table (read by pyco.sweep, which checks it) ---------------------------
#: a sweep has at most this many grid points (the product of its axes, seeds included); a larger
#: grid is refused before anything is allocated
MAX_POINTS = 10_000

#: every table: ``[run]``, ``[plant]``, then each part's (:mod:`pyco.parts`), in the order of the data flow
TABLES: dict[str, type[Table]] = {t.NAME: t for t in (Run, Plant)} | {p.name: p.table for p in all_parts()}
#: tables a scenario must have
REQUIRED_TABLES = ("run", *(p.name for p in all_parts() if p.required))
#: tables that are always part of the system (their defaults when absent)
ALWAYS_TABLES = ("plant", *(p.name for p in all_parts() if p.always))
#: (table, a table it needs) pairs
NEEDS = tuple((p.name, need) for p in all_parts() for need in p.needs)
#: tables read by other parts of pyco (sweeps), not by the system
EXTRA_TABLES = ("sweep",)


__all__ = [
    "ALWAYS_TABLES",
    "EXTRA_TABLES",
    "MAX_END_TIME",
    "MAX_INT",
    "MAX_MAGNITUDE",
    "MAX_POINTS",
    "MAX_STRING",
    "MAX_TICKS_PER_SECOND",
    "MIN_FIT_POINTS",
    "NEEDS",
    "REQUIRED",
    "REQUIRED_TABLES",
    "TABLES",
    "Adaptive",
    "Controller",
    "Covariance",
    "Detector",
    "Envelope",
    "Estimators",
    "Horizontal",
    "Observer",
    "Plant",
    "Run",
    "Spec",
    "Supervisor",
    "Table",
    "check_options",
    "key",
    "markdown",
]


def markdown(parts=None) -> str:
    """The schema as Markdown: ``[run]``, ``[plant]`` and the tables of ``parts``.

    By default the built-in parts only (:func:`pyco.parts.builtin_parts`): ``docs/scenarios.md``
    is this text (a test keeps it in sync), whatever plugin is installed or named in
    ``PYCO_PARTS``; ``markdown(pyco.parts.all_parts())`` documents those too.
    """
    parts = builtin_parts() if parts is None else tuple(parts)
    required = ("run", *(p.name for p in parts if p.required))
    needs = [(p.name, need) for p in parts for need in p.needs]
    tables = {t.NAME: t for t in (Run, Plant)} | {p.name: p.table for p in parts}
    lines = [
        "<!-- generated from pyco/scenario/schema.py by `python -m pyco.scenario.schema`; do not edit -->",
        "# Scenario files",
        "",
        "A scenario is a TOML file with one table per part of the system; a part whose table is absent",
        "is not in the system. Required tables: " + ", ".join(f"`[{t}]`" for t in required) + ".",
        "Dependencies: " + ", ".join(f"`[{a}]` needs `[{b}]`" for a, b in needs) + ".",
        "Unknown tables and keys are errors. Every problem of a file is reported at once, one line each:",
        "`pyco: error: FILE: [table] key: what was wrong, expected what` (exit code 2, nothing written).",
        f"Numbers are finite and at most {MAX_MAGNITUDE:g} in magnitude unless a key says otherwise;",
        f"strings are at most {MAX_STRING} characters. A `[sweep]` table is read by `pyco sweep`",
        "(see `pyco/sweep/`); `pyco run` runs the base point only and says so.",
        "",
    ]
    for name, table in tables.items():
        lines += _markdown_table(name, table)
    return "\n".join(lines + _markdown_outputs(parts) + _markdown_sweep())


def _markdown_table(name: str, table: type[Table]) -> list[str]:
    """The section of one table: its text and a row per key."""
    lines = [
        f"## `[{name}]`",
        "",
        table.DOC,
        "",
        "| key | default | unit | expected | meaning |",
        "|---|---|---|---|---|",
    ]
    for k, spec in table.specs().items():
        d = table.default(k)
        if d is REQUIRED:
            dtext = "**required**"
        elif d is None:
            dtext = "not set"
        else:
            dtext = f"`{_toml(d)}`"
        unit = spec.unit if spec.unit and spec.unit != "1" else ""
        lines.append(f"| `{k}` | {dtext} | {unit} | {spec.expected()} | {spec.doc} |")
    return lines + [""]


def _markdown_outputs(parts) -> list[str]:
    """The section on what ``pyco run`` writes."""
    from ..codes import markdown_lines

    return [
        "## Outputs",
        "",
        "`pyco run` writes into its output folder:",
        "",
        "* `timeseries.csv`: one header row (`time` and the signal names), then one row per event of the",
        "  master; every value is a float. The main signals come first (`z, vz, theta_z, theta_measured,",
        "  thrust, ...`), then every other signal by its full name (`component.output`); units are in",
        "  `summary.json` (`units`; in Python `Result.units`, by short or full name, and",
        '  `Result.to_pandas().attrs["units"]`).',
        "* `summary.json`: stop reason, end time, detection, convergence, phases, final values, warnings,",
        "  the overrides given with `--set`, the effective values of the main settings, units, the legend",
        "  of the coded columns (`codes`), metadata and the files written (`files`). It is written last:",
        "  a folder without it holds no complete run. The coded columns of `timeseries.csv`:",
        *markdown_lines(parts),
        "* `plot.png`: the main signals over time.",
        "",
        "A run that recorded no sample (an FMU that cannot be loaded) writes only `summary.json`",
        '(`stop_reason = "error"`). `pyco run` refuses an `--out` that holds another scenario\'s run or',
        "another command's result (`--overwrite` writes there anyway); a run of the same scenario is replaced.",
        "",
    ]


def _markdown_sweep() -> list[str]:
    """The section on the ``[sweep]`` table."""
    return [
        "## `[sweep]`",
        "",
        "Read by `pyco sweep` and `pyco calibrate`. Each key `TABLE.KEY` is an axis: a list of values",
        "(numbers, strings, booleans or lists of them; no dates or times, no non-finite numbers) or",
        "`{start, stop, step}` of finite numbers with `step > 0` and `stop >= start`. The runs are the",
        "Cartesian product, at most " + f"{MAX_POINTS} grid points (`seeds` included); a larger grid is refused",
        "before anything is allocated. `seeds = [...]`: integers, run.seed values.",
        "`fit = {x = COLUMN, y = COLUMN}`: `y = a x + b` over two numeric columns of `sweep.csv` (a numeric",
        "summary field or a swept key of numbers), checked before the sweep runs; `fit.json` says in `note`",
        f"why a fit is absent (fewer than 2 usable points) or weak (fewer than {MIN_FIT_POINTS}: no error estimate).",
        "`timeseries = true` or `false` (a boolean, not a string): keep each run's `timeseries.csv`.",
        "A sweep folder holds `sweep.json` (the scenario file, a digest of its settings and of the grid,",
        "and `units`: the unit of every column of `sweep.csv`, as `summary.json` gives those of",
        "`timeseries.csv`; a swept key's from this schema or the plant FMU, a summary field's that of the",
        "signal it reports, from the runs' summaries; a column the runs disagree on is `null`, and",
        "`units_mixed` counts the runs of each unit); `fit.json` has `units` for `x`, `y`, `a`, `b`, `mae`",
        "and `median_ae`;",
        "a folder of another scenario's, settings' or grid's sweep, or of another result, is refused",
        "(`--overwrite` replaces it); the same sweep resumes.",
        "",
    ]


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, dict):
        return "{}" if not v else "{" + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(v)


if __name__ == "__main__":  # pragma: no cover (the built-in parts; --all: every part found)
    import sys

    print(markdown(all_parts() if "--all" in sys.argv[1:] else None), end="")
