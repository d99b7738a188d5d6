"""Inputs made to hurt: keys of thousands of dotted parts, zip bombs, archives that clash, images
that are not, a name that is mathtext, a closed stdout.  Each is one line and exit 2 (or a run that
works), never a traceback, a hang, or files unzipped or written beyond the limit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from conftest import TINY, TINY_SWEEP, one_error_line, pyco_main
from harness.hostile import bomb_fmu, clash_fmu, many_entries_fmu, shipped_members, write_zip

from pyco.errors import ScenarioError

#: the most dotted parts of a key (pyco.scenario.bounds.MAX_KEY_PARTS; the schema's deepest key has 3)
MAX_KEY_PARTS = 8


def _dotted(n: int) -> str:
    return "a" + ".a" * (n - 1)


#: the forms of a key of many dotted parts: bare, quoted, a table header, an array-of-tables
#: header, inside an inline table
FORMS = {
    "bare": lambda n: f"{_dotted(n)} = 1\n",
    "quoted": lambda n: ".".join(['"a"'] * n) + " = 1\n",
    "literal": lambda n: ".".join(["'a'"] * n) + " = 1\n",
    "header": lambda n: f"[{_dotted(n)}]\nx = 1\n",
    "array-header": lambda n: f"[[{_dotted(n)}]]\nx = 1\n",
    "inline": lambda n: f"t = {{ {_dotted(n)} = 1 }}\n",
}


@pytest.fixture
def no_temp_left(tmp_path, monkeypatch):
    """A temp folder of its own for the test: what pyco unzips lands there (and must not)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    monkeypatch.setenv("TMPDIR", str(tmp))
    return tmp


@pytest.mark.parametrize("form", sorted(FORMS))
@pytest.mark.parametrize("parts", [600, 50_000])
def test_a_key_of_many_dotted_parts_is_one_line_and_exit_2(form, parts, tmp_path, capsys):
    scn = tmp_path / "deep.toml"
    scn.write_text(TINY + FORMS[form](parts))
    for command in ("run", "sweep", "export"):
        out = tmp_path / f"out-{command}"
        rc, _, err = pyco_main(command, scn, "--out", out, capsys=capsys)
        assert rc == 2 and one_error_line(err), (command, err[-2000:])
        assert f"more than {MAX_KEY_PARTS} dotted parts" in err and "deep.toml: line " in err, err
        assert not out.exists()


def test_a_set_key_of_many_parts_is_one_line(tmp_path, capsys):
    (tmp_path / "s.toml").write_text(TINY)
    rc, _, err = pyco_main("run", tmp_path / "s.toml", "--set", f"{_dotted(50_000)}=1", capsys=capsys)
    assert rc == 2 and one_error_line(err) and "dotted parts" in err, err[:500]


def test_the_scan_counts_key_parts_not_dots_in_values_strings_or_comments():
    from pyco.scenario import bounds

    check_toml_text = bounds.check_toml_text
    assert bounds.MAX_KEY_PARTS == MAX_KEY_PARTS
    ok = "\n".join(
        [
            f"{_dotted(MAX_KEY_PARTS)} = 1.5",  # the most parts allowed; a float's point is no key
            'v = "a.b.c.d.e.f.g.h.i.j.k"  # a.b.c.d.e.f.g.h.i.j in a comment',
            'w = """a.b.c.d.e.f.g.h.i.j\nk.l.m.n.o.p.q.r.s"""',
            "x = 'a.a.a.a.a.a.a.a.a.a'",
            "y = 12:30:45.5",
            f'"{_dotted(40)}" = 2',  # one quoted part holding dots
        ]
    )
    check_toml_text(ok, "ok.toml")
    for bad, line in ((f"x = 1\n{_dotted(MAX_KEY_PARTS + 1)} = 1", 2), (f"\n\n[{_dotted(MAX_KEY_PARTS + 1)}]", 3)):
        with pytest.raises(ScenarioError, match=f"bad.toml: line {line}: a key of more than {MAX_KEY_PARTS}"):
            check_toml_text(bad, "bad.toml")
    with pytest.raises(ScenarioError, match="more than 10000 keys"):
        check_toml_text("\n".join(f"k{i} = 1" for i in range(10_001)), "many.toml")


def test_the_schema_s_deepest_dotted_key_still_works(tmp_path, capsys):
    scn = tmp_path / "dotted.toml"
    scn.write_text(TINY.replace("[plant]", "[plant]\nparameters.m = 1.0"))
    rc, out, err = pyco_main("run", scn, "--out", tmp_path / "o", "--no-plot", capsys=capsys)
    assert rc == 0, err


# --- FMU archives --------------------------------------------------------------------------------


def _scenario(tmp_path, fmu: Path, where="plant") -> Path:
    text = TINY.replace('fmu = "VerticalQuadrotor"', f'fmu = "{fmu}"') if where == "plant" else TINY + ""
    if where == "controller":
        text = TINY.replace("theta_ref = 0.0", f'theta_ref = 0.0\nfmu = "{fmu}"')
    scn = tmp_path / f"{fmu.stem}-{where}.toml"
    scn.write_text(text)
    return scn


def _refused(tmp_path, fmu: Path, expected: str, capsys, temp: Path) -> None:
    """``fmu`` as the plant and as the controller of a run, and in info: one line, exit 2, nothing unzipped."""
    for where in ("plant", "controller"):
        scn = _scenario(tmp_path, fmu, where)
        out = tmp_path / f"out-{where}"
        rc, stdout, err = pyco_main("run", scn, "--out", out, "--no-plot", capsys=capsys)
        assert rc == 2 and one_error_line(err) and expected in err, (where, err[:1000])
        assert not out.exists() and stdout == ""
    rc, _, err = pyco_main("info", fmu, capsys=capsys)
    assert rc == 2 and one_error_line(err) and expected in err, err[:1000]
    rc, stdout, err = pyco_main("validate", fmu, capsys=capsys)  # validation reports it as the FMU's problem
    assert rc == 1 and expected in stdout and len(stdout.splitlines()) == 3, stdout
    assert list(temp.iterdir()) == []  # nothing unzipped, not even in part


def test_an_fmu_holding_a_gibibyte_member_is_refused_before_unzipping(tmp_path, capsys, no_temp_left):
    fmu = bomb_fmu(tmp_path / "bomb.fmu", mib=1024)
    assert fmu.stat().st_size < 2 * 1024 * 1024  # (the test itself stays small on disk)
    _refused(
        tmp_path, fmu, f"unzips to {2**30 + sum(len(d) for _, d in shipped_members())} bytes", capsys, no_temp_left
    )


@pytest.fixture(scope="module")
def many_entries(tmp_path_factory):
    return many_entries_fmu(tmp_path_factory.mktemp("many") / "many.fmu", 200_000)


def test_an_fmu_of_200000_entries_is_refused_before_its_directory_is_read(many_entries, tmp_path, capsys, no_temp_left):
    _refused(tmp_path, many_entries, f"{200_000 + len(shipped_members())} entries, more than", capsys, no_temp_left)


def test_an_fmu_holding_a_file_and_a_folder_of_one_name_says_so(tmp_path, capsys, no_temp_left):
    _refused(
        tmp_path,
        clash_fmu(tmp_path / "clash.fmu"),
        "a file and a folder both named 'resources/x'",
        capsys,
        no_temp_left,
    )


@pytest.mark.parametrize(
    "name, expected",
    [
        ("resources/../../escaped.txt", "a .. part"),
        ("/etc/escaped.txt", "an absolute name"),
        ("C:/escaped.txt", "an absolute name"),
        ("resources\\..\\x", "a backslash"),
        ("resources/\x1b[2Jx", "a control or line-separator character"),
        ("modelDescription.xml", "two entries named 'modelDescription.xml'"),
    ],
)
def test_an_fmu_entry_name_that_climbs_out_or_repeats_is_refused(name, expected, tmp_path, capsys, no_temp_left):
    fmu = write_zip(tmp_path / "names.fmu", [*shipped_members(), (name, b"x")])
    scn = _scenario(tmp_path, fmu)
    rc, _, err = pyco_main("run", scn, "--out", tmp_path / "o", "--no-plot", capsys=capsys)
    assert rc == 2 and one_error_line(err) and expected in err, err
    assert list(no_temp_left.iterdir()) == []


def test_the_archive_limits_are_raised_and_lowered_by_the_environment(tmp_path, capsys, monkeypatch):
    fmu = bomb_fmu(tmp_path / "three.fmu", mib=3)
    scn = _scenario(tmp_path, fmu)
    rc, _, err = pyco_main("run", scn, "--out", tmp_path / "o1", "--no-plot", capsys=capsys)
    assert rc == 0, err  # 3 MiB is within the default limit
    monkeypatch.setenv("PYCO_FMU_MAX_BYTES", "2000000")
    rc, _, err = pyco_main("run", scn, "--out", tmp_path / "o2", "--no-plot", capsys=capsys)
    assert rc == 2 and one_error_line(err) and "limit of 2000000 ($PYCO_FMU_MAX_BYTES raises it)" in err, err
    monkeypatch.delenv("PYCO_FMU_MAX_BYTES")
    monkeypatch.setenv("PYCO_FMU_MAX_ENTRIES", "5")
    rc, _, err = pyco_main("run", scn, "--out", tmp_path / "o3", "--no-plot", capsys=capsys)
    assert rc == 2 and one_error_line(err) and "limit of 5 ($PYCO_FMU_MAX_ENTRIES raises it)" in err, err
    monkeypatch.setenv("PYCO_FMU_MAX_ENTRIES", "many")
    rc, _, err = pyco_main("run", scn, "--out", tmp_path / "o4", "--no-plot", capsys=capsys)
    assert rc == 2 and one_error_line(err) and "$PYCO_FMU_MAX_ENTRIES: got 'many', expected a positive integer" in err


def test_validate_of_a_missing_fmu_is_an_input_error_as_in_info(tmp_path, capsys):
    for command in ("validate", "info"):
        rc, out, err = pyco_main(command, tmp_path / "missing.fmu", capsys=capsys)
        assert rc == 2 and one_error_line(err) and "no such FMU: " in err and out == "", (command, err)


# --- images ----------------------------------------------------------------------------------------


def _png_header(width: int, height: int) -> bytes:
    import struct
    import zlib

    ihdr = b"IHDR" + struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + ihdr + struct.pack(">I", zlib.crc32(ihdr))


IMAGES = {
    "empty": (b"", "an empty file"),
    "truncated": (_png_header(64, 64)[:19], "cannot be read as an image"),
    "junk": (b"not an image at all", "cannot be read as an image"),
    "gigapixel": (_png_header(100_000, 100_000), "an image of 100000x100000 pixels"),
}


@pytest.mark.parametrize("kind", sorted(IMAGES))
def test_a_texture_that_is_not_a_usable_image_is_refused_before_the_run(kind, tmp_path, capfd):
    capsys = capfd  # (OpenCV's own C++ log lines go to the file descriptor: they must not appear either)
    data, expected = IMAGES[kind]
    (tmp_path / "tex.png").write_bytes(data)
    camera = 'delay = 0.15\nkind = "camera"\ntexture = "tex.png"'
    for command, text in (("run", TINY), ("sweep", TINY_SWEEP)):
        scn = tmp_path / f"{command}.toml"
        scn.write_text(text.replace("delay = 0.15", camera))
        out = tmp_path / f"out-{command}"
        extra = ("--no-plot",) if command == "run" else ("--jobs", "1")
        rc, _, err = pyco_main(command, scn, "--out", out, *extra, capsys=capsys)
        assert rc == 2 and expected in err and "[observer] texture: " in err and "Traceback" not in err, err
        assert all(line.startswith("pyco: error: ") for line in err.splitlines()), err
        assert not out.exists()


def test_a_one_pixel_texture_is_refused_and_a_small_one_runs(tmp_path, capsys):
    import cv2
    import numpy as np

    cv2.imwrite(str(tmp_path / "one.png"), np.zeros((1, 1), np.uint8))
    cv2.imwrite(str(tmp_path / "ok.png"), (np.arange(64 * 64).reshape(64, 64) % 251).astype(np.uint8))
    for name, rc_expected in (("one.png", 2), ("ok.png", 0)):
        scn = tmp_path / "cam.toml"
        scn.write_text(TINY.replace("delay = 0.15", f'delay = 0.15\nkind = "camera"\ntexture = "{name}"'))
        rc, _, err = pyco_main("run", scn, "--out", tmp_path / f"o-{name}", "--no-plot", capsys=capsys)
        assert rc == rc_expected and (rc == 0 or "an image of 1x1 pixels" in err), err


# --- text in plots, a closed stdout, the source of a value -------------------------------------------


def test_a_run_name_that_is_mathtext_is_drawn_as_text(tmp_path, capsys):
    scn = tmp_path / "math.toml"
    scn.write_text(TINY.replace("[run]", '[run]\nname = "$x^$ \\\\frac{"'))
    rc, out, err = pyco_main("run", scn, "--out", tmp_path / "o", capsys=capsys)
    assert rc == 0 and "Traceback" not in err, err
    assert (tmp_path / "o" / "plot.png").stat().st_size > 1000
    # (before: matplotlib's mathtext parser raised after the simulation, and --out stayed empty)


def test_a_closed_stdout_is_no_traceback(tmp_path):
    scn = tmp_path / "s.toml"
    scn.write_text(TINY)
    done = subprocess.run(
        [sys.executable, "-m", "pyco", "run", str(scn), "--out", str(tmp_path / "o"), "--no-plot"],
        capture_output=False,
        stderr=subprocess.PIPE,
        text=True,
        timeout=300,
        preexec_fn=lambda: os.close(1),  # pyco run ... >&-
    )
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["stop_reason"] == "end_time"


def test_a_mistyped_number_in_a_sweep_set_names_the_set(tmp_path, capsys):
    (tmp_path / "sw.toml").write_text(TINY_SWEEP)
    for key in ("sweep.controller.gain", "controller.gain"):
        rc, _, err = pyco_main("sweep", tmp_path / "sw.toml", "--jobs", "1", "--set", f"{key}=.5", capsys=capsys)
        assert rc == 2 and one_error_line(err), err
        assert err.startswith(f"pyco: error: --set {key}: got '.5', expected a TOML number"), err


def test_a_calibration_s_value_out_of_bounds_names_the_calibration_file(tmp_path, capsys):
    from pyco.calibration import FORMAT
    from pyco.components.options import Estimators

    hi = Estimators.specs()["gain_a"].hi
    cal = {"format": FORMAT, "source": {}, "applies_to": {}, "n": 2, "a": 2 * hi, "b": 0.0}
    cal.update(mae=0.0, median_ae=0.0, max_ae=0.0)
    (tmp_path / "cal.json").write_text(json.dumps(cal))
    text = Path(__file__).resolve().parent.parent.joinpath("scenarios", "hover_adaptive.toml").read_text()
    scn = tmp_path / "hover.toml"
    assert 'calibration = "calibrations/hover_ideal.json"' in text
    scn.write_text(text.replace('calibration = "calibrations/hover_ideal.json"', 'calibration = "cal.json"'))
    rc, _, err = pyco_main("run", scn, "--out", tmp_path / "o", "--no-plot", capsys=capsys)
    assert rc == 2 and one_error_line(err), err
    assert f"[estimators] calibration: {tmp_path / 'cal.json'}: a: got {2 * hi}" in err, err


def test_a_grid_point_s_bad_value_from_a_sweep_set_names_the_set(tmp_path, capsys):
    (tmp_path / "sw.toml").write_text(TINY_SWEEP)
    rc, _, err = pyco_main(
        "sweep", tmp_path / "sw.toml", "--jobs", "1", "--set", "sweep.controller.gain=[-1, 2]", capsys=capsys
    )
    lines = err.splitlines()
    assert rc == 2 and len(lines) == 2 and "1 of 2 grid points are invalid" in lines[0], err
    assert lines[1].startswith("pyco: error:   --set sweep.controller.gain: got -1, expected a number > 0"), err
    # the same value in the file's own [sweep] is the file's
    (tmp_path / "own.toml").write_text(TINY_SWEEP.replace("[2.0, 3.0, 4.0]", "[-1.0, 2.0]"))
    rc, _, err = pyco_main("sweep", tmp_path / "own.toml", "--jobs", "1", capsys=capsys)
    assert rc == 2 and f"  {tmp_path / 'own.toml'}: [controller] gain: got -1" in err, err


def test_an_unloadable_binary_is_the_same_failure_as_the_plant_and_as_a_part(tmp_path, capsys):
    """A binary that does not load: the run stops with its error at t = 0, exit 1, its summary says
    why -- whether the FMU is the plant or the controller (the controller's was an exit 2)."""
    import zipfile

    from conftest import write_broken_fmu

    from pyco.fmu import repo_root

    plant = write_broken_fmu(tmp_path / "BrokenPlant.fmu")
    part = tmp_path / "BrokenController.fmu"
    with zipfile.ZipFile(repo_root() / "fmus" / "parts" / "DivergenceController.fmu") as zin:
        write_zip(
            part,
            [
                (i.filename, b"not a library" if i.filename.startswith("binaries/") else zin.read(i))
                for i in zin.infolist()
            ],
        )
    for fmu, where in ((plant, "plant"), (part, "controller")):
        out = tmp_path / f"o-{where}"
        rc, stdout, err = pyco_main("run", _scenario(tmp_path, fmu, where), "--out", out, "--no-plot", capsys=capsys)
        summary = json.loads((out / "summary.json").read_text())
        assert rc == 1 and "Traceback" not in err and "stop: error at t = 0.000 s" in stdout, (where, stdout, err)
        assert summary["stop_reason"] == "error" and fmu.name in summary["error"]["message"], summary
        assert "Failed to load shared library binaries/" in summary["error"]["message"]  # named as in the FMU
