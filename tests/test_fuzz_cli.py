"""A seeded fuzzer over ``pyco run`` and ``pyco sweep`` (tests/harness/fuzz.py makes the cases).

Whatever the input -- type confusion, boundary and non-finite numbers, control and line-separator
characters in keys and strings, long paths, deep nesting, degenerate and huge grids, FIFOs and
devices where files are expected -- the command must end (no hang), raise nothing (no traceback),
print only whole ``pyco: error/warning/note:`` lines on stderr (none split by a character of the
input), exit 0, 1 or 2, and write nothing when it exits 2.
"""

from __future__ import annotations

import threading

import pytest
from conftest import TINY, TINY_SWEEP
from harness.fuzz import cases, materialize

from pyco.scenario import read_toml

CASES = 110  # per command; about 10 s for both on an idle 2-core machine
PREFIXES = ("pyco: error: ", "pyco: warning: ", "pyco: note: ")


def _base(text, tmp_path):
    (tmp_path / "base.toml").write_text(text)
    return read_toml(tmp_path / "base.toml")


def _call(argv, capsys):
    from pyco.cli import main

    box = {}

    def target():
        try:
            box["rc"] = main(argv)
        except SystemExit as exc:
            box["rc"] = exc.code if isinstance(exc.code, int) else 2
        except BaseException as exc:  # a traceback the user would see
            box["exc"] = exc

    capsys.readouterr()
    t = threading.Thread(target=target, daemon=True)
    t.start()
    t.join(60)
    out, err = capsys.readouterr()
    return (None if t.is_alive() else box.get("rc")), box.get("exc"), out, err


def _problems(case, folder, command, capsys) -> tuple[int | None, list[str]]:
    scn, out = materialize(case, folder)
    before = {p.name for p in folder.iterdir()}
    argv = [command, scn, "--out", out, *(["--jobs", "1"] if command == "sweep" else ["--no-plot"]), *case.args]
    rc, exc, _stdout, err = _call(argv, capsys)
    found: list[str] = []
    if rc is None and exc is None:
        return None, ["hangs (no end within 60 s)"]
    if exc is not None:
        return None, [f"raises {type(exc).__name__}: {str(exc)[:200]}"]
    if rc not in (0, 1, 2):
        found.append(f"exit {rc}")
    lines = err.split("\n")
    if lines[-1] != "":
        found.append("stderr does not end with a newline")
    for line in lines[:-1]:
        if not line.startswith(PREFIXES):
            found.append(f"stderr line not pyco's: {line[:120]!r}")
            break
    if err.splitlines() != lines[:-1]:
        found.append("a line separator other than newline reached stderr")
    if rc == 2:
        after = {p.name for p in folder.iterdir()}
        if after != before:
            found.append(f"exit 2 but wrote {sorted(after - before)}")
        if not err.startswith("pyco: error: "):
            found.append("exit 2 without an error line")
    return rc, found


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_fuzzed_input_never_tracebacks_hangs_splits_a_line_or_writes_on_exit_2(command, tmp_path, capsys):
    base = _base(TINY if command == "run" else TINY_SWEEP, tmp_path)
    made = cases(base, sweep=command == "sweep", n=CASES, seed=16)
    failures, exits = [], {0: 0, 1: 0, 2: 0}
    for k, case in enumerate(made):
        folder = tmp_path / f"c{k:03d}"
        folder.mkdir()
        rc, problems = _problems(case, folder, command, capsys)
        if rc in exits:
            exits[rc] += 1
        if problems:
            failures.append(f"case {k} ({case.label}): {'; '.join(problems)}")
    with capsys.disabled():
        print(f"\nfuzzed pyco {command}: {len(made)} cases, exit codes {exits}")
    assert not failures, f"{len(failures)} of {len(made)} cases:\n" + "\n".join(failures[:20])
    # the fuzzer reaches both sides: inputs accepted and run, and inputs refused
    assert exits[0] >= 5 and exits[2] >= len(made) // 3, exits
