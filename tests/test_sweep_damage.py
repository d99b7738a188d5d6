"""A damaged sweep folder: each rerun completes to the undamaged table (with a warning) or stops with one line.

Every kind of damage is applied to a copy of a finished 3-point sweep; the rerun must either
exit 0 with ``sweep.csv`` equal to the undamaged sweep's and at least one warning, or exit
1/2 with exactly one ``pyco: error:`` line -- never a traceback, a hang or a different table.
"""

from __future__ import annotations

import json
import os
import shutil
import threading

import pytest
from conftest import TINY_SWEEP, one_error_line, pyco_main

RUN = "runs/0000-7ba292ad"  # the first point of TINY_SWEEP (its id encodes the point)


def _summary(d):
    return d / RUN / "summary.json"


def _edit(field, value=None, drop=False):
    def damage(d):
        s = json.loads(_summary(d).read_text())
        if drop:
            del s[field]
        else:
            s[field] = value
        _summary(d).write_text(json.dumps(s))

    return damage


def _replace(rel, how):
    def damage(d):
        p = d / rel
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        elif p.exists() or p.is_symlink():
            p.unlink()
        how(p)

    return damage


def _deep(p):
    p.write_text("[" * 200_000 + "]" * 200_000)


DAMAGE = {
    "summary.json -> /dev/zero": _replace(f"{RUN}/summary.json", lambda p: p.symlink_to("/dev/zero")),
    "summary.json a FIFO": _replace(f"{RUN}/summary.json", lambda p: os.mkfifo(p)),
    "summary.json deep JSON": _replace(f"{RUN}/summary.json", _deep),
    "summary.json of 20 MB": _replace(f"{RUN}/summary.json", lambda p: p.write_bytes(b" " * (20 << 20) + b"{}")),
    "summary.json not UTF-8": _replace(f"{RUN}/summary.json", lambda p: p.write_bytes(b"\xff\xfe{")),
    "summary.json truncated": _replace(f"{RUN}/summary.json", lambda p: p.write_text('{"stop_reason": "end_')),
    "summary.json empty": _replace(f"{RUN}/summary.json", lambda p: p.write_text("")),
    "summary.json a JSON list": _replace(f"{RUN}/summary.json", lambda p: p.write_text("[1, 2]")),
    "summary.json a folder": _replace(f"{RUN}/summary.json", lambda p: p.mkdir()),
    "summary.json a dangling link": _replace(f"{RUN}/summary.json", lambda p: p.symlink_to(p.parent / "nowhere")),
    "stop_reason missing": _edit("stop_reason", drop=True),
    'stop_reason ["x"]': _edit("stop_reason", ["x"]),
    "stop_reason error without an error": _edit("stop_reason", "error"),
    "end_time a string": _edit("end_time", "soon"),
    "final_height a list": _edit("final_height", [1.0]),
    "the summary of another point": _edit("sweep", {"run_id": "x", "values": {"controller.gain": 99.0}}),
    "a run folder as a file": _replace(RUN, lambda p: p.write_text("not a folder")),
    "runs/ a file": _replace("runs", lambda p: p.write_text("not a folder")),
    "runs/ a link to /dev/null": _replace("runs", lambda p: p.symlink_to("/dev/null")),
    "sweep.csv a folder": _replace("sweep.csv", lambda p: p.mkdir()),
    "sweep.csv a FIFO": _replace("sweep.csv", lambda p: os.mkfifo(p)),
    "fit.json a folder": _replace("fit.json", lambda p: p.mkdir()),
    ".pyco.lock a folder": _replace(".pyco.lock", lambda p: p.mkdir()),
    ".pyco.lock a FIFO": _replace(".pyco.lock", lambda p: os.mkfifo(p)),
    "sweep.json not JSON": _replace("sweep.json", lambda p: p.write_text("{")),
    "sweep.json a folder": _replace("sweep.json", lambda p: p.mkdir()),
}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    d = tmp_path_factory.mktemp("damage")
    (d / "s.toml").write_text(TINY_SWEEP)
    from pyco.cli import main

    assert main(["sweep", str(d / "s.toml"), "--out", str(d / "ok"), "--jobs", "1"]) == 0
    assert (d / "ok" / RUN).is_dir()
    return d


def test_there_are_the_23_kinds_of_the_issue_and_more():
    assert len(DAMAGE) >= 23


@pytest.mark.parametrize("kind", list(DAMAGE))
def test_a_damaged_sweep_folder_completes_to_the_same_table_or_is_one_line(finished, tmp_path, kind, capsys):
    out = tmp_path / "out"
    shutil.copytree(finished / "ok", out, symlinks=True)
    DAMAGE[kind](out)
    result = {}

    def rerun():
        result["r"] = pyco_main("sweep", finished / "s.toml", "--out", out, "--jobs", "1", capsys=capsys)

    t = threading.Thread(target=rerun, daemon=True)
    t.start()
    t.join(120)  # a hang (an open() of a FIFO, an endless read) fails here instead of blocking the suite
    assert not t.is_alive(), f"{kind}: the rerun hangs"
    rc, stdout, err = result["r"]
    assert "Traceback" not in err and "Exception" not in err, err
    if rc == 0:
        warnings = err.splitlines()
        assert warnings and all(w.startswith("pyco: warning: ") for w in warnings), err
        assert (out / "sweep.csv").read_text() == (finished / "ok" / "sweep.csv").read_text(), kind
        assert json.loads((out / "fit.json").read_text()) == json.loads((finished / "ok" / "fit.json").read_text())
    else:
        assert rc in (1, 2) and one_error_line(err), (kind, rc, err)
