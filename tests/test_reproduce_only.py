"""`pyco reproduce --only`: some experiments (re)run, the others a folder holds kept as they were."""

from __future__ import annotations

import json

from conftest import pyco_main

from pyco.reproduce import EXPERIMENTS

FAST = ["perfect_landing_thrust", "root_locus"]


def _results(out):
    return json.loads((out / "results.json").read_text())


def test_only_runs_the_named_experiments_and_keeps_the_others(tmp_path, capsys):
    out = tmp_path / "r"
    rc, _, err = pyco_main("reproduce", "--quick", "--only", ",".join(FAST), "--out", out, capsys=capsys)
    assert rc == 0, err
    first = _results(out)
    assert list(first["experiments"]) == FAST
    assert first["complete"] is False
    assert first["not_finished"] == [n for n, _ in EXPERIMENTS if n not in FAST]
    assert "incomplete" in (out / "report.md").read_text().lower()
    # redo one of them: the other stays byte for byte, and the order stays the paper's
    rc, _, err = pyco_main("reproduce", "--quick", "--only", "root_locus", "--fresh", "--out", out, capsys=capsys)
    assert rc == 0, err
    second = _results(out)
    assert list(second["experiments"]) == FAST
    assert second["experiments"]["perfect_landing_thrust"] == first["experiments"]["perfect_landing_thrust"]
    assert second["experiments"]["root_locus"]["seconds"] != first["experiments"]["root_locus"]["seconds"]
    assert second["not_finished"] == first["not_finished"]


def test_an_unknown_experiment_is_one_line_and_nothing_is_written(tmp_path, capsys):
    out = tmp_path / "r"
    rc, stdout, err = pyco_main("reproduce", "--quick", "--only", "root_locus,no_such", "--out", out, capsys=capsys)
    assert rc == 2 and stdout == ""
    assert err.startswith("pyco: error: --only: no_such is not an experiment, expected some of perfect_landing_thrust")
    assert len(err.splitlines()) == 1
    assert not out.exists()
