"""Reading a scenario: TOML, ``--set`` overrides and validation against the schema.

Every problem of a file is collected and reported at once
(:class:`~pyco.errors.ScenarioError` with one line per problem, each
``FILE: [table] key: what was wrong, expected what``).  A file is checked as
text before it is parsed (size, nesting), so that no input makes the parser
hang or recurse without bound.
"""

from __future__ import annotations

import copy
import functools
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from ..errors import PycoError, ScenarioError, printable
from ..safeio import is_file
from . import schema as S
from .bounds import MAX_KEY_PARTS, check_toml_text

#: a scenario file is a few kB; larger files are refused before parsing
MAX_FILE_BYTES = 256 * 1024
#: arrays and inline tables nested deeper than this are refused
MAX_NESTING = 8


@dataclass
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    tables : dict[str, Table]
        The typed tables present in the file (``scn.controller.gain``).
    path : Path or None
    raw : dict
        The parsed TOML after the overrides (sweeps read ``raw["sweep"]``).
    overrides : list[str]
        The ``--set`` overrides applied, as given.
    """

    tables: dict
    path: Path | None = None
    raw: dict = field(default_factory=dict)
    overrides: list = field(default_factory=list)

    def __getattr__(self, name):
        tables = self.__dict__.get("tables", {})
        if name in tables:
            return tables[name]
        if name in S.TABLES:
            return None
        raise AttributeError(name)

    def __getitem__(self, table: str) -> dict:
        """The table as a dict (``scn["controller"]["gain"]``)."""
        from dataclasses import asdict

        return asdict(self.tables[table])

    def has(self, table: str) -> bool:
        return table in self.tables

    @property
    def name(self) -> str:
        return self.tables["run"].name or (self.path.stem if self.path else "scenario")

    @property
    def seed(self) -> int:
        return self.tables["run"].seed

    @property
    def where(self) -> str:
        return str(self.path) if self.path else "<scenario>"


def _where(path, table, key=None) -> str:
    src = printable(str(path)) if path else "<scenario>"
    return f"{src}: [{printable(str(table))}] {printable(str(key))}" if key else f"{src}: [{printable(str(table))}]"


def name_set_keys(message: str, path, overrides) -> str:
    """``message`` with each problem of a key that a ``--set`` gave named ``--set TABLE.KEY``, not the file.

    ``FILE: [controller] gain: got -1 ...`` becomes ``--set controller.gain: got -1 ...`` when
    ``--set controller.gain=-1`` set it: the file never held that value.
    """
    keys = []  # (table, key, what the --set named)
    for ov in overrides:
        if isinstance(ov, str) and "=" in ov:
            parts = [p.strip() for p in ov.split("=", 1)[0].split(".")]
            if len(parts) >= 2 and parts[0] != "sweep":
                keys.append((parts[0], ".".join(parts[1:]), ".".join(parts)))
            elif len(parts) >= 3:  # a sweep axis: its grid points' values came from the --set
                keys.append((parts[1], ".".join(parts[2:]), ".".join(parts)))
    if not keys:
        return message
    lines = message.split("\n")
    for table, key, given in keys:
        prefix = f"{_where(path, table, key)}:"
        shown = f"--set {printable(given)}:"
        lines = [
            shown + line[len(prefix) :]
            if line.startswith(prefix)
            else f"  {shown}{line[len(prefix) + 2 :]}"
            if line.startswith(f"  {prefix}")
            else line
            for line in lines
        ]
    return "\n".join(lines)


def _depth(value, level=0) -> int:
    if level > MAX_NESTING:
        return level
    if isinstance(value, dict):
        return max([_depth(v, level + 1) for v in value.values()] or [level])
    if isinstance(value, list):
        return max([_depth(v, level + 1) for v in value] or [level])
    return level


def _bracket_depth(text: str) -> int:
    depth = best = 0
    in_str = None
    for ch in text:
        if in_str:
            if ch == in_str:
                in_str = None
        elif ch in "\"'":
            in_str = ch
        elif ch in "[{":
            depth += 1
            best = max(best, depth)
        elif ch in "]}":
            depth -= 1
    return best


def parse_toml(text: str, where: str) -> dict:
    """Parse TOML text; every failure is a one-line :class:`ScenarioError`."""
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError(
            f"{where}: {len(text)} characters, expected a scenario of at most {MAX_FILE_BYTES} characters"
        )
    if _bracket_depth(text) > MAX_NESTING + 2:
        raise ScenarioError(f"{where}: arrays or tables nested deeper than {MAX_NESTING} levels")
    check_toml_text(text, where)  # dotted keys: before tomllib, which is quadratic in their parts
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: invalid TOML: {exc}") from None
    except (ValueError, RecursionError, MemoryError) as exc:  # e.g. an integer of 10000 digits
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ScenarioError(f"{where}: invalid TOML: {msg[:200]}") from None
    if _depth(raw) > MAX_NESTING:  # before any deep copy
        raise ScenarioError(f"{where}: arrays or tables nested deeper than {MAX_NESTING} levels")
    return raw


def read_toml(path) -> dict:
    """Read a scenario file as a dict (a regular file of at most :data:`MAX_FILE_BYTES`, UTF-8)."""
    from ..safeio import UnreadableFile, kind_of, read_text

    path = Path(path)
    try:
        text = read_text(path, limit=MAX_FILE_BYTES, what="scenario file")
    except UnreadableFile as exc:
        if kind_of(path) is None:
            raise ScenarioError(f"{printable(str(path))}: scenario file not found") from None
        raise ScenarioError(str(exc)) from None
    return parse_toml(text, printable(str(path)))


#: a bare word made of a number's characters only (``.5``, ``5.``, ``1e``): meant as a number
_NUMBER_LIKE = re.compile(r"[+-]?[0-9_.]*[0-9][0-9_.]*(?:[eE][+-]?[0-9_]*)?|[+-]?\.")


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"controller.gain=30"`` -> ``(["controller", "gain"], 30)``; values are TOML, a bare word a string."""
    if not isinstance(text, str) or "=" not in text:
        raise ScenarioError(f"--set {text!r}: expected KEY=VALUE, e.g. controller.gain=30")
    key, value = text.split("=", 1)
    shown = printable(key.strip())
    parts = key.strip().split(".")
    if len(parts) < 2 or not all(p.strip() for p in parts):
        raise ScenarioError(f"--set {text!r}: expected a key TABLE.KEY, e.g. controller.gain")
    if len(parts) > MAX_KEY_PARTS:
        raise ScenarioError(f"--set: a key of {len(parts)} dotted parts, expected at most {MAX_KEY_PARTS}")
    value = value.strip()
    if len(value) > S.MAX_STRING:
        raise ScenarioError(f"--set {shown}: a value of {len(value)} characters, expected at most {S.MAX_STRING}")
    try:
        parsed = parse_toml(f"v = {value}", f"--set {shown}")["v"]
    except ScenarioError:
        if any(c in value for c in "[]{}\"'="):
            raise ScenarioError(f"--set {shown}: {value!r} is not a TOML value") from None
        if _NUMBER_LIKE.fullmatch(value):  # .5, 5., 1e: a number mistyped, not a word
            raise ScenarioError(
                f"--set {shown}: got {printable(value)!r}, expected a TOML number (such as 0.5, 5.0 or 1e3)"
            ) from None
        parsed = value  # a bare word is a string
    return [p.strip() for p in parts], parsed


def _from_here(keys: list[str], value):
    """The value of a ``--set`` with a relative file path made absolute against the current folder.

    A path in a scenario file is relative to that file; one typed on the command line
    (``--set controller.fmu=PController.fmu``) is relative to where it was typed.  The keys of
    a path: those of kind ``path`` in the schema, and ``[plant] fmu`` when it names a file.
    """
    if len(keys) != 2 or not isinstance(value, str) or not value or Path(value).is_absolute():
        return value
    table = S.TABLES.get(keys[0])
    spec = table.specs().get(keys[1]) if table is not None else None
    plant_file = keys == ["plant", "fmu"] and (value.endswith(".fmu") or "/" in value or "\\" in value)
    if plant_file or (spec is not None and spec.kind == "path"):
        return str(Path.cwd() / value)
    return value


def apply_overrides(raw: dict, overrides) -> dict:
    """A deep copy of ``raw`` with each ``(keys, value)`` (or ``"a.b=v"`` string) set.

    A string is a ``--set`` of the command line: a relative file path in it is relative to the
    current folder (:func:`_from_here`); in a ``(keys, value)`` pair (a sweep's grid point, read
    from the scenario file) it stays relative to the scenario file.
    """
    raw = copy.deepcopy(raw)
    for ov in overrides:
        if isinstance(ov, str):
            keys, value = parse_override(ov)
            value = _from_here(keys, value)
        else:
            keys, value = ov
        if keys[0] == "sweep" and len(keys) > 2 and keys[1] not in ("fit",):
            keys = ["sweep", ".".join(keys[1:])]  # sweep axes are dotted scenario keys
        node = raw
        for k in keys[:-1]:
            nxt = node.setdefault(k, {})
            if not isinstance(nxt, dict):
                raise ScenarioError(f"--set {printable('.'.join(keys))}: {printable(str(k))} is not a table")
            node = nxt
        node[keys[-1]] = value
    return raw


def _check_value(spec, value, base_dir) -> tuple[Any, str | None]:
    """``(converted value, None)`` or ``(None, problem)``; a path is resolved and must exist."""
    conv, problem = spec.check(value)
    if problem:
        return None, f"{problem}, expected {spec.expected()}"
    if spec.kind == "path":
        p = Path(conv)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if not is_file(p):
            return None, f"file not found: {printable(str(p))}, expected {spec.expected()}"
        conv = str(p)
    return conv, None


def _check_table(cls, content, path, problems: list, base_dir) -> Any:
    name = cls.NAME
    specs = cls.specs()
    values = {}
    for key, value in content.items():
        spec = specs.get(key)
        if spec is None:
            problems.append(f"{_where(path, name, key)}: unknown key, expected one of {', '.join(specs)}")
            continue
        conv, problem = _check_value(spec, value, base_dir)
        if problem:
            problems.append(f"{_where(path, name, key)}: {problem}")
            continue
        values[key] = conv
    missing = [k for k in specs if k not in values and cls.default(k) is S.REQUIRED]
    for k in missing:
        if k not in content:  # (a bad value was reported above)
            problems.append(f"{_where(path, name, k)}: missing, expected {specs[k].expected()}")
    if any(k not in values for k in missing):
        return None
    table = cls(**values)
    for key, msg in table.problems():
        problems.append(f"{_where(path, name, key)}: {msg}")
    return table


def _read_tables(raw: dict, path, problems: list, base_dir) -> dict:
    """Every table of ``raw`` checked against the schema (problems collected)."""
    tables = {}
    for name, content in raw.items():
        known = name in S.TABLES or name in S.EXTRA_TABLES
        if not known:
            problems.append(
                f"{_where(path, name)}: unknown table, expected one of "
                f"{', '.join(list(S.TABLES) + list(S.EXTRA_TABLES))}"
            )
        elif not isinstance(content, dict):
            problems.append(f"{_where(path, name)}: got {type(content).__name__}, expected a table")
        elif name in S.TABLES:
            table = _check_table(S.TABLES[name], content, path, problems, base_dir)
            if table is not None:
                tables[name] = table
    for name in S.ALWAYS_TABLES:
        if name not in raw:
            tables[name] = S.TABLES[name]()
    return tables


def _presence_problems(raw: dict, path) -> list[str]:
    """Required tables that are missing, and tables without the table they need."""
    out = [f"{_where(path, name)}: missing, expected a [{name}] table" for name in S.REQUIRED_TABLES if name not in raw]
    for dependent, needs in S.NEEDS:
        if dependent in raw and needs not in raw:
            out.append(f"{_where(path, dependent)}: needs a [{needs}] table")
    return out


def validate(raw: dict, path=None, overrides=()) -> Scenario:
    """Check ``raw`` against the schema; raise one :class:`ScenarioError` listing every problem."""
    base_dir = Path(path).resolve().parent if path else None
    if not isinstance(raw, dict):
        raise ScenarioError(f"{path or '<scenario>'}: expected a TOML document of tables")
    if _depth(raw) > MAX_NESTING:
        raise ScenarioError(f"{path or '<scenario>'}: arrays or tables nested deeper than {MAX_NESTING} levels")
    problems: list[str] = []
    tables = _read_tables(raw, path, problems, base_dir)
    problems += _presence_problems(raw, path)
    if not problems:
        problems += _cross_checks(tables, path)
    if problems:
        raise ScenarioError("\n".join(problems))
    return Scenario(tables=tables, path=Path(path) if path else None, raw=raw, overrides=list(overrides))


def _cross_checks(t, path) -> list[str]:
    out = []
    run, ob = t["run"], t["observer"]
    if ob.delay > run.end_time * 10 + 100:
        out.append(f"{_where(path, 'observer', 'delay')}: got {ob.delay} s, expected a delay shorter than the run")
    cov = t.get("covariance")
    if cov is not None and cov.axis == "x" and "horizontal" not in t:
        out.append(
            f'{_where(path, "covariance", "axis")}: got "x", expected "z" or a [horizontal] table '
            "(and the planar plant)"
        )
    return out


def resolve_fmu(scn: Scenario) -> Path:
    """The plant FMU of a scenario: a shipped model name or a path (relative to the scenario file)."""
    from ..paths import fmu_path

    spec = scn.plant.fmu
    if spec.endswith(".fmu") or "/" in spec or "\\" in spec:
        p = Path(spec)
        if not p.is_absolute():
            p = (scn.path.resolve().parent if scn.path else Path.cwd()) / p
    else:
        p = fmu_path(spec, scn.plant.fmi_version)
    if not is_file(p):
        raise ScenarioError(f"{_where(scn.path, 'plant', 'fmu')}: FMU not found: {printable(str(p))}")
    return p


@functools.lru_cache(maxsize=64)
def _description(fmu: str, mtime_ns: int, size: int):
    from ..fmu import read_description

    return read_description(fmu)


def _version(fmu: Path) -> tuple[int, int]:
    st = fmu.stat()
    return st.st_mtime_ns, st.st_size


def fmu_parameters(fmu: Path) -> dict:
    """The parameters of an FMU by name (its description read once per file version: path, mtime, size)."""
    md = _description(str(fmu), *_version(fmu))
    return {v.name: v for v in md.modelVariables if v.causality == "parameter"}


def effective_loop(scn: Scenario) -> dict:
    """The loop's derived settings, computed here once for the wiring and the calibrations.

    ``plant``: the FMU's model name; ``period``: the controller's period (default
    the observer's); ``mass``: the controller's mass (default the plant's ``m``,
    as given in ``[plant] parameters`` or the FMU's start value).
    """
    fmu = resolve_fmu(scn)
    ct, ob = scn.controller, scn.observer
    names = scn.plant.fmu_parameters
    if ct.mass is not None:
        mass = ct.mass
    elif "m" in scn.plant.parameters:
        mass = float(scn.plant.parameters["m"])
    elif isinstance(names.get("m"), float):
        mass = names["m"]
    else:
        var = fmu_parameters(fmu).get(names.get("m", "m"))
        mass = _start(var) if var is not None else None
        if mass is None:
            raise ScenarioError(
                f"{_where(scn.path, 'controller', 'mass')}: {fmu.name} has no parameter m, expected the mass given "
                'here (or the FMU\'s mass mapped: [plant] fmu_parameters = {m = "<parameter>"})'
            )
    return {"plant": fmu.stem, "period": ct.period if ct.period is not None else ob.period, "mass": mass}


def check_plant(scn: Scenario, fmu: Path) -> None:
    """Check ``[plant] parameters`` against the FMU's parameters and their bounds.

    The bounds of the physics (a mass of at least a gram, an initial height
    above the ground, a density, drag coefficient and area >= 0, ...) are the
    ``min``/``max`` of the Modelica model (modelica/), read from the FMU.
    """
    mapping = plant_mapping(scn, fmu)
    params = fmu_parameters(fmu)
    problems = []
    for name, value in scn.plant.parameters.items():
        where = _where(scn.path, "plant", f"parameters.{name}")
        var = params.get(mapping.fmu_name(name))
        if name in mapping.constants:
            problems.append(
                f"{where}: {printable(fmu.name)} does not expose {name} ([plant] fmu_parameters gives it as "
                f"{mapping.constants[name]:g}), expected a parameter of the FMU"
            )
        elif var is None or (name not in mapping.names and name in _taken(mapping)):
            shown = ", ".join(printable(p) for p in _own_names(mapping, params))  # escaped, one line
            problems.append(f"{where}: {printable(fmu.name)} has no parameter {name!r}, expected one of {shown}")
        elif (expected := _out_of_bounds(value, var)) is not None:
            problems.append(f"{where}: got {value:g}, expected {expected}")
    if problems:
        raise ScenarioError("\n".join(problems))


def plant_mapping(scn: Scenario, fmu: Path):
    """The checked names of the scenario's plant FMU (:func:`pyco.scenario.plant.mapping_of`); a
    problem is one :class:`ScenarioError` naming the ``[plant]`` key, the FMU and the variable."""
    from .plant import PlantMapError, mapping_of

    try:
        md = _description(str(fmu), *_version(fmu))
    except PycoError as exc:
        raise ScenarioError(f"{_where(scn.path, 'plant', 'fmu')}: {exc}") from None
    try:
        return mapping_of(scn, md, fmu.name)
    except PlantMapError as exc:
        raise ScenarioError(f"{_where(scn.path, 'plant', exc.key)}: {exc}") from None


def plant_parameters(scn: Scenario) -> dict:
    """The plant FMU's parameters (model variables) by the names ``[plant] parameters`` takes:
    pyco's where ``fmu_parameters`` maps them, else the FMU's own."""
    fmu = resolve_fmu(scn)
    mapping = plant_mapping(scn, fmu)
    params = fmu_parameters(fmu)
    return {name: params[mapping.fmu_name(name)] for name in _own_names(mapping, params)}


def _taken(mapping) -> set[str]:
    """The names a mapping took: pyco's names it maps and the FMU variables it maps them to."""
    return set(mapping.names) | set(mapping.names.values())


def _own_names(mapping, params: dict) -> list[str]:
    """The parameter names ``[plant] parameters`` accepts: pyco's mapped ones, then the FMU's others."""
    mapped = [k for k, v in mapping.names.items() if v in params]
    return mapped + [n for n in params if n not in _taken(mapping)]


def _out_of_bounds(value: float, var) -> str | None:
    """What ``value`` must be, in words, if it is outside the variable's ``min``/``max``; else None."""
    lo, hi = _bound(var.min), _bound(var.max)
    if not (lo is not None and value < lo or hi is not None and value > hi):
        return None
    rng = " and ".join(t for t in (lo is not None and f">= {lo:g}", hi is not None and f"<= {hi:g}") if t)
    return f"{rng} {printable(var.unit or '')}".rstrip()


def _bound(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _start(var):
    try:
        return float(var.start)
    except (TypeError, ValueError):
        return None


def load(path, overrides=()) -> Scenario:
    """Read, override and validate a scenario file (the plant FMU included).

    A problem of a key that an override set names the override (``--set controller.gain``).
    """
    overrides = list(overrides)
    raw = apply_overrides(read_toml(path), overrides)
    try:
        return _finish(validate(raw, path, overrides))
    except ScenarioError as exc:
        raise ScenarioError(name_set_keys(str(exc), path, overrides)) from None


def from_dict(raw: dict, overrides=(), path=None) -> Scenario:
    """Validate a scenario given as a dict (tests, sweeps)."""
    overrides = list(overrides)
    return _finish(validate(apply_overrides(raw, overrides), path, overrides))


def _finish(scn: Scenario) -> Scenario:
    check_plant(scn, resolve_fmu(scn))
    return scn
