"""Seeded hostile cases for the CLI fuzzer: keys of many dotted parts, zip bombs and unsafe
archives, forged lines in every place text comes from, images that are not.

:func:`hostile_cases` makes ``n`` :class:`HostileCase` from one ``random.Random(seed)``; each
writes its files into a folder (:meth:`HostileCase.make`) and gives the command line and the
environment (archive limits) to run it with.  Every FMU member that a case lets through the
limits is at most a few MiB, so an accepted case runs in a fraction of a second.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from pathlib import Path

from conftest import TINY, TINY_SWEEP

from .fuzz import NASTY_STRINGS
from .hostile import bomb_fmu, shipped_members, write_zip, zeros_member

#: characters that forge lines or reverse text, beyond those of harness.fuzz
FORGERS = ("\r\npyco: error: FORGED", "\x9b2J", "\u202eevil", "\u2066iso\u2069", "\u2029para", "\x1b]0;title\x07")
CLASSES = ("dotted", "archive", "forged", "image")


@dataclass
class HostileCase:
    label: str
    scenario: str
    files: dict = field(default_factory=dict)  # name -> bytes, or a callable(path) that writes it
    args: list = field(default_factory=list)
    env: dict = field(default_factory=dict)
    command: str = "run"
    out: str = "out"

    def make(self, folder: Path) -> list[str]:
        """Write the case's files into ``folder``; the argv of the command."""
        for name, data in self.files.items():
            if callable(data):
                data(folder / name)
            else:
                (folder / name).write_bytes(data)
        (folder / "s.toml").write_text(self.scenario, encoding="utf-8")
        extra = ["--jobs", "1"] if self.command == "sweep" else ["--no-plot"]
        if self.command in ("info", "validate"):
            return [self.command, str(folder / "x.fmu")]
        return [self.command, str(folder / "s.toml"), "--out", str(folder / self.out), *extra, *self.args]


def _nasty(rng: random.Random) -> str:
    return rng.choice(FORGERS) + rng.choice([s for s in NASTY_STRINGS if "\x00" not in s and len(s) < 100])


def _dotted(rng: random.Random) -> HostileCase:
    n = int(10 ** rng.uniform(0.5, 4.8))
    key = rng.choice(["a", '"a"', "'a'", "a-b"])
    chain = ".".join([key] * n)
    form = rng.choice(["{} = 1", "[{}]\nx = 1", "[[{}]]\nx = 1", "t = {{ {} = 1 }}"])
    base = rng.choice([TINY, TINY_SWEEP])
    command = "sweep" if base is TINY_SWEEP else "run"
    if rng.random() < 0.2:
        return HostileCase(f"--set of {n} parts", base, args=["--set", f"{chain}=1"], command=command)
    return HostileCase(f"dotted key of {n} parts", base + "\n" + form.format(chain) + "\n", command=command)


def _archive_members(rng: random.Random) -> tuple[str, list, dict]:
    kind = rng.choice(["bomb", "entries", "name", "clash"])
    members = shipped_members()
    if kind == "bomb":
        mib = rng.choice([1, 2, 4, 64, 1024, 4095])
        limit = rng.choice([1_000_000, 3_000_000, 50_000_000]) if mib > 4 or rng.random() < 0.5 else 0
        env = {"PYCO_FMU_MAX_BYTES": str(limit)} if limit else {}
        if mib > 4 and not limit:
            env = {"PYCO_FMU_MAX_BYTES": "1000000"}  # (no case unzips more than a few MiB)
        return f"a {mib} MiB member", [*members, ("resources/z.bin", zeros_member(mib))], env
    if kind == "entries":
        n = rng.choice([10, 100, 3000])
        env = {"PYCO_FMU_MAX_ENTRIES": str(rng.choice([5, 50, 20_000]))}
        return f"{n} more entries", [*members, *((f"resources/{k}", b"") for k in range(n))], env
    if kind == "name":
        name = rng.choice(["../x", "/x", "C:x", "a\\b", "resources/" + _nasty(rng), "modelDescription.xml", ""])
        return f"entry {name!r}", [*members, (name, b"x")], {}
    return "file and folder", [*members, ("resources/a", b"f"), ("resources/a/b", b"g")], {}


def _archive(rng: random.Random) -> HostileCase:
    label, members, env = _archive_members(rng)
    where = rng.choice(["plant", "controller", "info", "validate"])
    text = TINY
    if where == "plant":
        text = TINY.replace('fmu = "VerticalQuadrotor"', 'fmu = "x.fmu"')
    elif where == "controller":
        members = [(n, d) for n, d in members if n != "modelDescription.xml"] + _controller_md()
        text = TINY.replace("theta_ref = 0.0", 'theta_ref = 0.0\nfmu = "x.fmu"')
    files = {"x.fmu": lambda p, m=members: write_zip(p, m)}
    command = where if where in ("info", "validate") else "run"
    return HostileCase(f"{label} ({where})", text, files=files, env=env, command=command)


def _controller_md() -> list:
    """The modelDescription.xml of the shipped controller part (binaries of the plant: it fails to load)."""
    import zipfile

    from pyco.fmu import repo_root

    with zipfile.ZipFile(repo_root() / "fmus" / "parts" / "DivergenceController.fmu") as zf:
        return [("modelDescription.xml", zf.read("modelDescription.xml"))]


def _forged(rng: random.Random) -> HostileCase:
    text = _nasty(rng)
    toml = text.replace("\\", "\\\\").replace('"', '\\"')
    toml = "".join(c if ord(c) >= 0x20 and c != "\x7f" else f"\\u{ord(c):04x}" for c in toml)
    place = rng.choice(["name", "out", "set", "key", "fmu"])
    if place == "name":
        return HostileCase("forged run name", TINY.replace("[run]", f'[run]\nname = "{toml}"'))
    if place == "out":
        return HostileCase("forged --out", TINY, out="o" + text.replace("/", "").replace("\n", "n"))
    if place == "set":
        return HostileCase("forged --set", TINY, args=["--set", f"run.name={text}"])
    if place == "key":
        return HostileCase("forged key", TINY + f'\n[controller2]\n"{toml}" = 1\n')

    def fmu(path, t=text):
        members = []
        for name, data in shipped_members():
            if name == "modelDescription.xml":
                attr = t.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
                attr = "".join(c if ord(c) >= 0x20 or c in "\t" else f"&#{ord(c)};" for c in attr)
                data = data.decode().replace(' description="', f' description="{attr}').encode()
            members.append((name, data))
        write_zip(path, members)

    return HostileCase(
        "forged FMU text", TINY.replace('fmu = "VerticalQuadrotor"', 'fmu = "x.fmu"'), files={"x.fmu": fmu}
    )


def _image(rng: random.Random) -> HostileCase:
    import struct
    import zlib

    w, h = rng.choice([(0, 0), (1, 1), (1, 5000), (100_000, 100_000), (2**31, 2**31)])
    ihdr = b"IHDR" + struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
    header = b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + ihdr + struct.pack(">I", zlib.crc32(ihdr))
    data = rng.choice(
        [b"", header, header[: rng.randrange(1, len(header))], bytes(rng.randrange(256) for _ in range(64))]
    )
    text = rng.choice([TINY, TINY_SWEEP]).replace("delay = 0.15", 'delay = 0.15\nkind = "camera"\ntexture = "t.png"')
    return HostileCase(
        f"texture of {len(data)} bytes", text, files={"t.png": data}, command="sweep" if "[sweep]" in text else "run"
    )


def hostile_cases(n: int, seed: int) -> list[HostileCase]:
    """``n`` cases, every class in turn, from ``random.Random(seed)``."""
    rng = random.Random(seed)
    makers = {"dotted": _dotted, "archive": _archive, "forged": _forged, "image": _image}
    return [makers[CLASSES[k % len(CLASSES)]](rng) for k in range(n)]


__all__ = ["HostileCase", "hostile_cases", "bomb_fmu"]
