"""Every coded column of timeseries.csv is explained in summary.json (``codes``) and in docs/scenarios.md."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from conftest import pyco_main

from pyco.components.supervisor import PHASE_NAMES

ROOT = Path(__file__).resolve().parent.parent


def test_the_phase_and_the_flags_of_a_run_are_explained(tmp_path, capsys):
    out = tmp_path / "out"
    rc, _, err = pyco_main("run", "edge_landing", "--set", "run.end_time=0.5", "--out", out, "--no-plot", capsys=capsys)
    assert rc == 0, err
    summary = json.loads((out / "summary.json").read_text())
    codes = summary["codes"]
    assert codes["phase"] == {str(k): v for k, v in PHASE_NAMES.items()}
    with open(out / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    for column, legend in codes.items():  # every code written is one the legend has
        assert {str(int(float(r[column]))) for r in rows} <= set(legend), column
    assert {"supervisor.detected", "supervisor.adapt"} <= set(codes)
    doc = (ROOT / "docs" / "scenarios.md").read_text()
    for code, name in PHASE_NAMES.items():
        assert f"{code} {name}" in doc


def test_info_and_validate_take_shipped_model_names(capsys):
    from conftest import one_error_line

    rc, out, _ = pyco_main("info", "VerticalQuadrotor", capsys=capsys)
    assert rc == 0 and out.startswith("QuadrotorOF.VerticalQuadrotor  (FMI 2.0")
    rc, out, _ = pyco_main("info", "fmi3/PlanarQuadrotor", capsys=capsys)
    assert rc == 0 and out.startswith("QuadrotorOF.PlanarQuadrotor  (FMI 3.0")
    rc, out, _ = pyco_main("validate", "VelocityQuadrotor", capsys=capsys)
    assert rc == 0 and out.splitlines()[-1] == "0 problems in 1 FMU"
    rc, _, err = pyco_main("info", "Nope", capsys=capsys)
    assert rc == 2 and one_error_line(err) and "VerticalQuadrotor" in err
