"""``pyco scenarios``: the shipped scenarios, by the name ``pyco run NAME`` accepts; ``--copy`` one into a folder."""

from __future__ import annotations


def describe(path) -> str:
    """A scenario's ``[run] name``, else its first comment line, else ``""``."""
    from ..errors import PycoError
    from ..scenario import read_toml

    try:
        name = read_toml(path).get("run", {}).get("name")
    except PycoError:
        name = None
    if isinstance(name, str) and name:
        return name
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""


def cmd_scenarios(args) -> int:
    from ..errors import printable
    from ..paths import scenario_dir, shipped_scenarios
    from .output import echo

    if getattr(args, "copy", None):
        return copy(*args.copy)

    base = scenario_dir()
    names = shipped_scenarios()
    width = max(map(len, names), default=0)
    for name in names:
        echo(f"{name.ljust(width)}  {printable(describe(base / (name + '.toml')))}")
    echo(f"({len(names)} scenarios in {printable(str(base))}; pyco run NAME or pyco sweep NAME)")
    return 0


def copy(name: str, dest: str) -> int:
    """``pyco scenarios --copy NAME DIR``: the scenario and its files into ``DIR`` (:mod:`pyco.scenario.copying`)."""
    from ..errors import printable
    from ..scenario.copying import copy_scenario

    files = copy_scenario(name, dest)
    scenario, others = files[0], files[1:]
    also = f" with {', '.join(printable(str(p.relative_to(dest))) for p in others)}" if others else ""
    print(f"wrote {printable(str(scenario))}{also}; run it with: pyco run {printable(str(scenario))}")
    return 0
