"""The user's FMU in the record, ``--set KEY=PATH`` from the current folder, ``pyco scenarios --copy``.

A part taken from an FMU is named in ``summary.json`` (``settings.fmus``: file, model name, GUID,
SHA-256 of the file), in the printout of ``pyco run`` and in the plot's title; the expected
values are read here from the FMU with FMPy and hashlib, not from pyco.
"""

from __future__ import annotations

import hashlib
import json
import shutil

import fmpy
import pytest
from conftest import one_error_line, pyco_main, tree

from pyco import scenario
from pyco.paths import part_fmu_dir, scenario_dir, scenario_path

DETECTOR = part_fmu_dir() / "OscillationDetector.fmu"
#: the detector FMU's own parameter: the sample period of fixed_gain_landing's detector
DETECTOR_PERIOD = "detector.fmu_parameters.period=0.03"


def test_a_part_from_an_fmu_is_named_in_the_summary_the_printout_and_the_title(tmp_path, capsys, monkeypatch):
    import matplotlib.figure

    mine = tmp_path / "my_detector.fmu"
    shutil.copy(DETECTOR, mine)
    titles = []
    real = matplotlib.figure.Figure.suptitle
    monkeypatch.setattr(matplotlib.figure.Figure, "suptitle", lambda f, t, **k: titles.append(t) or real(f, t, **k))
    out = tmp_path / "run"
    rc, printed, err = pyco_main(
        "run",
        "fixed_gain_landing",
        "--set",
        f"detector.fmu={mine}",
        "--set",
        DETECTOR_PERIOD,
        "--out",
        out,
        capsys=capsys,
    )
    assert rc == 0, err
    md = fmpy.read_model_description(str(mine))
    sha = hashlib.sha256(mine.read_bytes()).hexdigest()
    record = json.loads((out / "summary.json").read_text())["settings"]["fmus"]
    assert record == {
        "detector": {"file": str(mine), "model": md.modelName, "guid": md.guid, "fmi_version": "2.0", "sha256": sha}
    }
    assert f"fmu: detector: my_detector.fmu (model {md.modelName}, GUID {md.guid}, sha256 {sha[:12]})" in printed
    assert len(titles) == 1 and f"detector from my_detector.fmu (sha256 {sha[:8]})" in titles[0]


def test_a_run_of_the_built_in_parts_names_no_fmu(capsys, tmp_path):
    rc, printed, _ = pyco_main(
        "run", "fixed_gain_landing", "--set", "run.end_time=0.3", "--out", tmp_path, capsys=capsys
    )
    assert rc == 0 and "fmu:" not in printed
    assert "fmus" not in json.loads((tmp_path / "summary.json").read_text())["settings"]


def test_a_relative_path_of_a_set_is_the_current_folders(tmp_path, capsys, monkeypatch):
    """``--set detector.fmu=my_detector.fmu`` of a shipped scenario: the FMU beside the user (the
    scenario lives in the package); the run stops at the detection as with the absolute path."""
    shutil.copy(DETECTOR, tmp_path / "my_detector.fmu")
    monkeypatch.chdir(tmp_path)
    rc, _, err = pyco_main(
        "run", "fixed_gain_landing", "--set", "detector.fmu=my_detector.fmu", "--set", DETECTOR_PERIOD,
        "--out", "out", "--no-plot", capsys=capsys,
    )  # fmt: skip
    assert rc == 0, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["stop_reason"] == "detector"
    assert summary["settings"]["fmus"]["detector"]["file"] == str(tmp_path / "my_detector.fmu")
    scn = scenario.load(scenario_path("fixed_gain_landing"), ["plant.fmu=PlanarQuadrotor"])
    assert scn.plant.fmu == "PlanarQuadrotor"  # a shipped model's name stays a name


def test_a_relative_path_of_a_set_that_is_not_there_names_the_current_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, _, err = pyco_main(
        "run", "fixed_gain_landing", "--set", "detector.fmu=missing.fmu", "--out", "out", capsys=capsys
    )
    assert rc == 2 and one_error_line(err), err
    assert f"--set detector.fmu: file not found: {tmp_path / 'missing.fmu'}" in err


def test_a_path_in_a_scenario_file_stays_the_files(tmp_path, monkeypatch):
    (tmp_path / "scn").mkdir()
    shutil.copy(DETECTOR, tmp_path / "scn" / "det.fmu")
    text = scenario_path("fixed_gain_landing").read_text()
    text = text.replace("[detector]\n", '[detector]\nfmu = "det.fmu"\nfmu_parameters = { period = 0.03 }\n')
    (tmp_path / "scn" / "mine.toml").write_text(text)
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    scn = scenario.load(tmp_path / "scn" / "mine.toml")
    assert scn.detector.fmu == str(tmp_path / "scn" / "det.fmu")


def test_a_plant_fmu_path_of_a_set_is_the_current_folders(tmp_path, monkeypatch):
    from pyco.paths import fmu_path

    shutil.copy(fmu_path("VerticalQuadrotor", 2), tmp_path / "MyPlant.fmu")
    monkeypatch.chdir(tmp_path)
    scn = scenario.load(scenario_path("fixed_gain_landing"), ["plant.fmu=MyPlant.fmu"])
    assert scenario.resolve_fmu(scn) == tmp_path / "MyPlant.fmu"


# -- pyco scenarios --copy -------------------------------------------------------------------
def test_copy_writes_the_scenario_with_its_calibration_and_the_copy_runs(tmp_path, capsys, monkeypatch):
    dest = tmp_path / "mine"
    rc, printed, err = pyco_main("scenarios", "--copy", "edge_landing", dest, capsys=capsys)
    assert rc == 0, err
    assert sorted(tree(dest)) == ["calibrations", "calibrations/hover_ideal.json", "edge_landing.toml"]
    assert (dest / "edge_landing.toml").read_bytes() == scenario_path("edge_landing").read_bytes()
    shipped_cal = scenario_dir() / "calibrations" / "hover_ideal.json"
    assert (dest / "calibrations" / "hover_ideal.json").read_bytes() == shipped_cal.read_bytes()
    assert f"pyco run {dest / 'edge_landing.toml'}" in printed
    monkeypatch.chdir(tmp_path)  # from another folder: the copy names its files relative to itself
    scn = scenario.load(dest / "edge_landing.toml")
    assert scn.estimators.calibration == str(dest / "calibrations" / "hover_ideal.json")
    out = tmp_path / "run"
    rc, _, err = pyco_main(
        "run", dest / "edge_landing.toml", "--set", "run.end_time=0.5", "--out", out, "--no-plot", capsys=capsys
    )
    assert rc == 0, err
    assert json.loads((out / "summary.json").read_text())["settings"]["calibration"]


def test_copy_rewrites_a_reference_that_leaves_the_scenarios_folder(tmp_path, capsys):
    """``paper/variants/edge_landing_safeguards`` names ``../../calibrations/hover_ideal.json``; its copy
    names the copy beside it."""
    name = "paper/variants/edge_landing_safeguards"
    rc, _, err = pyco_main("scenarios", "--copy", name, tmp_path, capsys=capsys)
    assert rc == 0, err
    text = (tmp_path / "edge_landing_safeguards.toml").read_text()
    assert 'calibration = "calibrations/hover_ideal.json"' in text and "../calibrations" not in text
    original = scenario_path(name).read_text()
    assert text == original.replace('"../../calibrations/hover_ideal.json"', '"calibrations/hover_ideal.json"')
    assert scenario.load(tmp_path / "edge_landing_safeguards.toml").estimators.calibration == str(
        tmp_path / "calibrations" / "hover_ideal.json"
    )


def test_copy_again_into_its_own_copy_is_a_no_op_and_a_foreign_file_is_not_overwritten(tmp_path, capsys):
    assert pyco_main("scenarios", "--copy", "edge_landing", tmp_path, capsys=capsys)[0] == 0
    before = tree(tmp_path)
    assert pyco_main("scenarios", "--copy", "edge_landing", tmp_path, capsys=capsys)[0] == 0
    assert tree(tmp_path) == before
    (tmp_path / "calibrations" / "hover_ideal.json").write_text("{}\n")  # the user's own file
    before = tree(tmp_path)
    rc, _, err = pyco_main("scenarios", "--copy", "hover_adaptive", tmp_path, capsys=capsys)
    assert rc == 2 and one_error_line(err), err
    assert "hover_ideal.json: exists with other contents; not overwritten" in err
    assert tree(tmp_path) == before  # not even hover_adaptive.toml


@pytest.mark.parametrize(
    "args, message",
    [
        (["no_such_scenario"], "no_such_scenario: no such scenario"),
        (["fixed_gain_landing", "FILE"], "exists and is not a folder"),
    ],
)
def test_copy_refusals_are_one_line(tmp_path, capsys, args, message):
    (tmp_path / "FILE").write_text("x")
    dest = [tmp_path / "d"] if len(args) == 1 else [tmp_path / args[1]]
    rc, _, err = pyco_main("scenarios", "--copy", args[0], *dest, capsys=capsys)
    assert rc == 2 and one_error_line(err), err
    assert message in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["FILE"]


def test_copy_of_a_scenario_with_a_relative_fmu_takes_the_fmu(tmp_path, capsys):
    """A scenario file of the user's with ``[detector] fmu = "parts/det.fmu"``: the FMU is copied too."""
    src = tmp_path / "src"
    (src / "parts").mkdir(parents=True)
    shutil.copy(DETECTOR, src / "parts" / "det.fmu")
    text = scenario_path("fixed_gain_landing").read_text()
    (src / "mine.toml").write_text(
        text.replace("[detector]\n", '[detector]\nfmu = "parts/det.fmu"\nfmu_parameters = { period = 0.03 }\n')
    )
    rc, _, err = pyco_main("scenarios", "--copy", src / "mine.toml", tmp_path / "dst", capsys=capsys)
    assert rc == 0, err
    assert (tmp_path / "dst" / "det.fmu").read_bytes() == DETECTOR.read_bytes()
    assert 'fmu = "det.fmu"' in (tmp_path / "dst" / "mine.toml").read_text()
    assert scenario.load(tmp_path / "dst" / "mine.toml").detector.fmu == str(tmp_path / "dst" / "det.fmu")
