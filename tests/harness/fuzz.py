"""A seeded, structure-aware fuzzer of scenario files and command lines for ``pyco run`` and ``pyco sweep``.

:func:`cases` yields :class:`Case` objects -- a scenario (as a dict, written as TOML by
:func:`to_toml`, or as raw bytes / a special file), extra command-line arguments and a
label -- made from one ``random.Random(seed)``: type confusion (every scenario key given
values of every TOML type), boundary and non-finite numbers, control and line-separator
characters in keys and strings, long paths, deep nesting, degenerate and huge sweep grids,
and non-regular files (FIFOs, devices, folders) where a file is expected.

The grids it makes are either small (at most 3 points) or far over any limit, so a case
that is accepted runs in a fraction of a second.
"""

from __future__ import annotations

import copy
import datetime
import math
import os
import random
from dataclasses import dataclass, field

#: strings with the characters that must never reach a terminal raw
NASTY_STRINGS = (
    "",
    "x",
    "a\nb",
    "a\rb",
    "line\u2028sep",
    "para\u2029sep",
    "nel\x85x",
    "\x1b[2J\x1b[31mred",
    "tab\there",
    "nul\x00x",
    "del\x7f",
    "quote\"'\\",
    "ünïcødé ✓",
    "x" * 2000,
)
NUMBERS = (
    0,
    -1,
    1,
    2**63 - 1,
    -(2**63),
    0.0,
    -0.0,
    5e-324,
    1e-300,
    1e308,
    -1e308,
    float("nan"),
    float("inf"),
    float("-inf"),
    0.5,
)
OTHER = (
    True,
    False,
    [],
    [1, 2],
    [[1.0]],
    ["a", 1],
    {"a": 1},
    {},
    datetime.date(1979, 5, 27),
    datetime.time(7, 32),
    datetime.datetime(1979, 5, 27, 7, 32),
)
#: keys whose valid values would make a long run: only values no check accepts as long
LONG_IF_VALID = {("run", "end_time"), ("run", "ticks_per_second"), ("observer", "period"), ("controller", "period")}


@dataclass
class Case:
    label: str
    scenario: dict | None = None  # written as TOML
    raw: bytes | None = None  # written as is, instead of ``scenario``
    special: str | None = None  # "fifo", "folder", "devzero", "long", "oddname": the scenario argument itself
    args: list = field(default_factory=list)  # e.g. ["--set", "a.b=1"]
    out: str = "out"  # "long": a 300-character --out
    files: dict = field(default_factory=dict)  # name -> "fifo" | "folder" | "devzero" | bytes, made beside


def toml_key(k: str) -> str:
    return '"' + _escape(k) + '"'


def _escape(s: str) -> str:
    out = []
    for c in s:
        o = ord(c)
        if c == '"':
            out.append('\\"')
        elif c == "\\":
            out.append("\\\\")
        elif o < 0x20 or o == 0x7F or 0x80 <= o < 0xA0 or o in (0x2028, 0x2029):
            out.append(f"\\u{o:04x}")
        else:
            out.append(c)
    return "".join(out)


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)
        return r if any(c in r for c in ".en") else r + ".0"
    if isinstance(v, str):
        return '"' + _escape(v) + '"'
    if isinstance(v, (datetime.datetime, datetime.date, datetime.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(scenario: dict) -> str:
    lines = []
    for table, content in scenario.items():
        if not isinstance(content, dict):
            lines.append(f"{toml_key(table)} = {toml_value(content)}")
            continue
    for table, content in scenario.items():
        if isinstance(content, dict):
            lines.append(f"[{toml_key(table)}]")
            lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in content.items()]
    return "\n".join(lines) + "\n"


def _deep(depth: int, kind: str):
    v: object = 1
    for _ in range(depth):
        v = [v] if kind == "list" else {"k": v}
    return v


def _value(rng: random.Random, table: str, key: str):
    pool = list(NASTY_STRINGS) + list(NUMBERS) + list(OTHER) + ["deep-list", "deep-table"]
    v = rng.choice(pool)
    if v == "deep-list" or v == "deep-table":
        return _deep(rng.choice((9, 20, 60)), "list" if v == "deep-list" else "table")
    if (table, key) in LONG_IF_VALID and isinstance(v, (int, float)) and not isinstance(v, bool):
        return rng.choice((0, -1, 1e308, float("nan"), float("inf"), 5e-324))
    return v


def _grid(rng: random.Random):
    """An axis of a sweep: degenerate, malformed or huge -- or small and valid."""
    small = rng.choice(([2.0], [2.0, 3.0], [2.0, 3.0, 4.0]))
    return rng.choice(
        (
            [],
            small,
            [float("nan")],
            [datetime.date(2020, 1, 1)],
            [datetime.time(1, 2)],
            ["a\nb"],
            [[1.0, [2.0]]],
            list(range(20_000)),
            {"start": 1, "stop": 2},
            {"start": 1, "stop": 2, "step": 1, "extra\u2028": 0},
            {"start": 2.0, "stop": 4.0, "step": 1.0},
            {"start": 1, "stop": 0, "step": 1},
            {"start": 1, "stop": 2, "step": 0},
            {"start": 1, "stop": 2, "step": -1},
            {"start": 1, "stop": 2, "step": 5e-324},
            {"start": 1, "stop": 2, "step": 1e-12},
            {"start": 1, "stop": 1e6, "step": 1},
            {"start": -1e308, "stop": 1e308, "step": 1e307},
            {"start": float("nan"), "stop": 2, "step": 1},
            {"start": 1, "stop": float("inf"), "step": 1},
            {"start": "1", "stop": 2, "step": 1},
            {"start": True, "stop": 2, "step": 1},
            {"start": datetime.date(2020, 1, 1), "stop": 2, "step": 1},
            _deep(30, "list"),
            7.5,
            "word",
        )
    )


def _mutate(rng: random.Random, scenario: dict, schema: dict) -> str:
    """Change ``scenario`` in place in one way; return a label of the change."""
    what = rng.choice(("valid", "valid", "value", "value", "value", "key", "table", "nested", "path", "set-only"))
    if what == "valid":  # an accepted value: the run goes on with it (strings reach titles, summaries, plots)
        table, key, v = rng.choice(
            (
                ("run", "name", rng.choice(NASTY_STRINGS)),
                ("run", "seed", rng.choice((0, 1, 2**31, 2**63 - 1))),
                ("controller", "gain", rng.choice((0.5, 5.0, 50.0, 1e-3))),
                ("controller", "theta_ref", rng.choice((0.0, -0.2, 0.3, -100.0))),
                ("observer", "noise_std", rng.choice((0.0, 1e-3, 10.0))),
                ("observer", "delay", rng.choice((0.0, 0.03, 0.3))),
                ("plant", "parameters", {"z0": rng.choice((0.01, 5.0, 1e3)), "vz0": rng.choice((-50.0, 0.0, 3.0))}),
            )
        )
        scenario.setdefault(table, {})[key] = v
        return f"valid {table}.{key} = {toml_value(v)[:40]}"
    if what in ("value", "set-only"):
        table = rng.choice(sorted(schema))
        key = rng.choice(schema[table])
        v = _value(rng, table, key)
        scenario.setdefault(table, {})[key] = v
        return f"{table}.{key} = {toml_value(v)[:40]}"
    if what == "key":
        table = rng.choice([t for t in scenario if isinstance(scenario[t], dict)])
        key = rng.choice(NASTY_STRINGS[1:13])
        scenario[table][key] = 1.0
        return f"[{table}] key {key!r}"
    if what == "table":
        name = rng.choice(NASTY_STRINGS[1:13])
        scenario[name] = {"k": 1}
        return f"table {name!r}"
    if what == "nested":
        table = rng.choice(sorted(schema))
        scenario.setdefault(table, {})[rng.choice(schema[table])] = _deep(rng.choice((12, 40)), "table")
        return f"[{table}] nested"
    table, key = rng.choice((("plant", "fmu"), ("estimators", "calibration"), ("observer", "texture")))
    long = "/" + "/".join(["d" * 40] * 8) + ("/x.fmu" if key == "fmu" else "/x.json")
    scenario.setdefault(table, {})[key] = rng.choice((long, "p" * 300, "/dev/zero", "/dev/null", "/tmp", "."))
    return f"{table}.{key} long or special path"


def cases(base: dict, *, sweep: bool, n: int, seed: int) -> list[Case]:
    """``n`` fuzzed cases of ``base`` (a scenario dict; with ``sweep``, for ``pyco sweep``)."""
    from pyco.scenario import schema as S

    schema = {name: list(cls.specs()) for name, cls in S.TABLES.items()}
    rng = random.Random(seed)
    out: list[Case] = []
    fixed = [
        Case("scenario argument a FIFO", special="fifo"),
        Case("scenario argument a folder", special="folder"),
        Case("scenario argument -> /dev/zero", special="devzero"),
        Case("scenario argument of 300 characters", special="long"),
        Case("scenario not UTF-8", raw=b"\xff\xfe[run]\n"),
        Case("scenario deep arrays", raw=b"[run]\nend_time = " + b"[" * 5000 + b"]" * 5000 + b"\n"),
        Case("scenario an integer of 5000 digits", raw=b"[run]\nend_time = " + b"9" * 5000 + b"\n"),
        Case("--out of 300 characters", scenario=copy.deepcopy(base), out="long"),
        Case("--out under a file", scenario=copy.deepcopy(base), out="file/sub"),
        Case("--out with a newline and U+2028", scenario=copy.deepcopy(base), out="o\nu\u2028t"),
        Case("scenario file named with CR and ESC", scenario=copy.deepcopy(base), special="oddname"),
        Case(
            "calibration a FIFO",
            scenario=_with(base, "estimators", "calibration", "cal.json"),
            files={"cal.json": "fifo"},
        ),
        Case(
            "calibration -> /dev/zero",
            scenario=_with(base, "estimators", "calibration", "cal.json"),
            files={"cal.json": "devzero"},
        ),
        Case(
            "calibration deep JSON",
            scenario=_with(base, "estimators", "calibration", "cal.json"),
            files={"cal.json": b"[" * 100_000 + b"]" * 100_000},
        ),
        Case("FMU a folder", scenario=_with(base, "plant", "fmu", "p.fmu"), files={"p.fmu": "folder"}),
        Case("FMU a FIFO", scenario=_with(base, "plant", "fmu", "p.fmu"), files={"p.fmu": "fifo"}),
        Case("FMU not a zip", scenario=_with(base, "plant", "fmu", "p.fmu"), files={"p.fmu": b"PK\x03\x04 nothing"}),
    ]
    out += fixed
    while len(out) < n:
        scn = copy.deepcopy(base)
        labels = []
        args: list[str] = []
        for _ in range(rng.choice((1, 1, 2, 3))):
            if sweep and rng.random() < 0.4:
                key = rng.choice(
                    ("controller.gain", "plant.parameters.z0", "observer.delay", "x\u2028y.z", "a\nb.c", "nodot")
                )
                axis = _grid(rng)
                keep_fit = "fit" in scn["sweep"] and rng.random() < 0.5
                scn["sweep"] = {key: axis, **({"fit": scn["sweep"]["fit"]} if keep_fit else {})}
                labels.append(f"sweep {key!r} = {toml_value(axis)[:50]}")
            elif sweep and rng.random() < 0.2:
                opt = rng.choice(("fit", "timeseries", "seeds"))
                v = rng.choice(
                    (
                        {"x": "run_id", "y": "stop_reason"},
                        {"x": "controller.gain", "y": "nope"},
                        {"x": 1, "y": 2},
                        "false",
                        "true",
                        1,
                        [True, False],
                        [1, 2],
                        [2**70],
                        _deep(20, "list"),
                    )
                )
                scn["sweep"][opt] = v
                labels.append(f"sweep {opt} = {toml_value(v)[:50]}")
            else:
                labels.append(_mutate(rng, scn, schema))
        if rng.random() < 0.3:  # the same kind of mutation through --set
            table = rng.choice(sorted(schema))
            key = rng.choice(schema[table])
            text = rng.choice((toml_value(_value(rng, table, key)), rng.choice(NASTY_STRINGS[1:10]), "[1,", "{a=}"))
            args += ["--set", f"{table}.{key}={text}"]
            labels.append(f"--set {table}.{key}={text[:30]!r}")
        out.append(Case("; ".join(labels), scenario=scn, args=args))
    return out[:n]


def _with(base: dict, table: str, key: str, value) -> dict:
    scn = copy.deepcopy(base)
    scn.setdefault(table, {})[key] = value
    return scn


def materialize(case: Case, folder) -> tuple[str, str]:
    """Write the case's files into ``folder``; return ``(scenario argument, --out argument)``."""
    from pathlib import Path

    folder = Path(folder)
    for name, what in case.files.items():
        p = folder / name
        if what == "fifo":
            os.mkfifo(p)
        elif what == "folder":
            p.mkdir()
        elif what == "devzero":
            p.symlink_to("/dev/zero")
        else:
            p.write_bytes(what)
    scn = folder / "s.toml"
    if case.special == "fifo":
        os.mkfifo(scn)
    elif case.special == "folder":
        scn.mkdir()
    elif case.special == "devzero":
        scn.symlink_to("/dev/zero")
    elif case.special == "long":
        scn = folder / ("s" * 300 + ".toml")
    elif case.special == "oddname":
        scn = folder / "s\r\x1b[2Jx.toml"
        scn.write_text(to_toml(case.scenario or {}), encoding="utf-8")
    elif case.raw is not None:
        scn.write_bytes(case.raw)
    else:
        scn.write_text(to_toml(case.scenario or {}), encoding="utf-8")
    if case.out == "long":
        out = folder / ("o" * 300)
    elif case.out == "file/sub":
        (folder / "file").write_text("keep\n")
        out = folder / "file" / "sub"
    else:
        out = folder / case.out
    return str(scn), str(out)
