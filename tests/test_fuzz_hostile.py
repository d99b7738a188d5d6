"""The CLI fuzzer's hostile classes (tests/harness/fuzz_hostile.py): keys of many dotted parts, zip
bombs and unsafe archives, forged lines, images that are not.

A fixed seed in the suite; ``PYCO_FUZZ_SEED=N`` (or ``=random``, the seed is printed) for more.
Whatever the case: no traceback, no hang, exit 0, 1 or 2, every stderr line pyco's own, no raw
control, line-separator or bidi character on stdout or stderr, nothing written and nothing
unzipped when the command exits 2.
"""

from __future__ import annotations

import os
import random
import tempfile
import unicodedata

import pytest
from harness.fuzz_hostile import CLASSES, hostile_cases
from test_fuzz_cli import _call  # pyco's main in a thread, bounded (one definition)

CASES = 40  # about 10 s on an idle 2-core machine
PREFIXES = ("pyco: error: ", "pyco: warning: ", "pyco: note: ")
_BIDI = {"LRE", "RLE", "PDF", "LRO", "RLO", "LRI", "RLI", "FSI", "PDI"}


def _seed() -> int:
    given = os.environ.get("PYCO_FUZZ_SEED", "").strip()
    if given == "random":
        return random.SystemRandom().randrange(2**32)
    return int(given) if given else 23


def _raw(text: str) -> list[str]:
    return sorted(
        {
            repr(c)
            for c in text
            if c != "\n" and (unicodedata.category(c) in ("Cc", "Zl", "Zp") or unicodedata.bidirectional(c) in _BIDI)
        }
    )


def _problems(case, folder, temp, capsys, monkeypatch) -> tuple[int | None, list[str]]:
    argv = case.make(folder)
    before = {p.name for p in folder.iterdir()}
    with monkeypatch.context() as m:
        for k, v in case.env.items():
            m.setenv(k, v)
        rc, exc, out, err = _call(argv, capsys)
    if exc is not None:
        return None, [f"raises {type(exc).__name__}: {str(exc)[:200]}"]
    if rc is None:
        return None, ["hangs (no end within 60 s)"]
    found = [f"exit {rc}"] if rc not in (0, 1, 2) else []
    found += [f"raw {c} on {name}" for name, text in (("stdout", out), ("stderr", err)) for c in _raw(text)]
    found += [f"stderr line not pyco's: {line[:100]!r}" for line in err.splitlines() if not line.startswith(PREFIXES)][
        :1
    ]
    if rc == 2:
        if {p.name for p in folder.iterdir()} != before:
            found.append(f"exit 2 but wrote {sorted({p.name for p in folder.iterdir()} - before)}")
        unzipped = [p.name for p in temp.iterdir() if p.name.startswith("pyco-fmu-")]
        if unzipped:
            found.append(f"exit 2 but unzipped {unzipped}")
        if not err.startswith("pyco: error: "):
            found.append("exit 2 without an error line")
    return rc, found


def test_hostile_inputs_never_traceback_hang_forge_a_line_or_write_on_exit_2(tmp_path, capsys, monkeypatch):
    seed = _seed()
    temp = tmp_path / "tmp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    made = hostile_cases(CASES, seed)
    failures, exits = [], {0: 0, 1: 0, 2: 0}
    for k, case in enumerate(made):
        folder = tmp_path / f"c{k:03d}"
        folder.mkdir()
        rc, problems = _problems(case, folder, temp, capsys, monkeypatch)
        exits[rc] = exits.get(rc, 0) + 1  # type: ignore[index]
        if problems:
            failures.append(f"case {k} ({case.label!r}): {'; '.join(problems)}")
    with capsys.disabled():
        print(f"\nhostile fuzz (seed {seed}): {len(made)} cases of {', '.join(CLASSES)}, exit codes {exits}")
    assert not failures, f"seed {seed}: {len(failures)} of {len(made)} cases:\n" + "\n".join(failures[:20])
    assert exits[2] >= len(made) // 3, exits  # the fuzzer reaches the refusals


@pytest.mark.parametrize("cls", CLASSES)
def test_every_class_is_made(cls):
    assert any(c.label for c in hostile_cases(len(CLASSES), 0)[CLASSES.index(cls) :: len(CLASSES)])
