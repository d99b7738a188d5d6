"""Text that forges lines: whatever an FMU, a zip entry, FMPy or a scenario holds, pyco prints it
escaped -- every line it prints is its own, no control, line-separator or bidi character raw."""

from __future__ import annotations

import unicodedata
import xml.etree.ElementTree as ET
import zipfile

import pytest
from conftest import TINY, one_error_line, pyco_main
from harness.hostile import RAW, forged_entry_fmu, forged_fmu

from pyco.errors import printable

#: the bidirectional formatting characters (Unicode's explicit embeddings, overrides and isolates)
_BIDI_FORMATTING = {"LRE", "RLE", "PDF", "LRO", "RLO", "LRI", "RLI", "FSI", "PDI"}


def _must_escape(c: str) -> bool:
    """The reference, from the Unicode database: controls, line/paragraph separators, bidi formatting."""
    return (
        unicodedata.category(c) in ("Cc", "Zl", "Zp")
        or unicodedata.bidirectional(c) in _BIDI_FORMATTING
        or c in "\u200e\u200f\u061c"  # the bidi marks
    )


def test_printable_escapes_exactly_the_controls_separators_and_bidi_characters():
    chars = [chr(c) for c in range(0x30000) if not 0xD800 <= c < 0xE000]
    escaped = {c for c in chars if printable(c) != c}
    assert escaped == {c for c in chars if _must_escape(c)}
    shown = printable("".join(chars))
    assert not any(_must_escape(c) for c in shown)
    assert printable("\u202e") == "\\u202e" and printable("\x1b") == "\\x1b" and printable("\r") == "\\r"


def _no_raw(text: str) -> None:
    bad = sorted({repr(c) for c in text if c != "\n" and _must_escape(c)})
    assert not bad, f"raw {bad} in {text[:400]!r}"


def _own_lines(err: str) -> None:
    """Every stderr line is pyco's (``pyco: error/warning/note: ``)."""
    _no_raw(err)
    for line in err.splitlines():
        assert line.startswith(("pyco: error: ", "pyco: warning: ", "pyco: note: ")), line


@pytest.fixture
def forged(tmp_path):
    return forged_fmu(tmp_path / "forged.fmu")


def _variables(fmu) -> int:
    with zipfile.ZipFile(fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    return len(root.find("ModelVariables"))


def test_info_prints_an_fmu_s_forged_names_and_descriptions_escaped_one_row_each(forged, capsys):
    rc, out, err = pyco_main("info", forged, capsys=capsys)
    assert rc == 0 and err == "", err
    _no_raw(out)
    lines = out.splitlines()
    # the model line, the token line, a blank line, the header, the rule, one row per variable
    assert len(lines) == 5 + _variables(forged), out
    assert not any(line.startswith("pyco:") for line in lines), out
    assert "\\r\\npyco: error: FORGED LINE\\x9b31m\\u2028x\\u2029y\\u202eevil" in lines[0]
    assert sum("FORGED" in line for line in lines[5:]) == _variables(forged)  # every description, one row


def test_validate_prints_fmpy_s_messages_about_forged_names_one_line_each(forged, capsys):
    rc, out, err = pyco_main("validate", forged, capsys=capsys)
    assert err == "" and rc == 1
    _no_raw(out)
    lines = out.splitlines()
    n = int(lines[0].rsplit(": ", 1)[1].split()[0])  # "PATH: N problems"
    assert len(lines) == n + 2 and all(line.startswith("  ") for line in lines[1:-1]), out
    assert not any(line.startswith("pyco:") for line in lines), out


def test_a_zip_entry_name_with_escape_and_newline_is_one_escaped_line_everywhere(tmp_path, capsys):
    fmu = forged_entry_fmu(tmp_path / "entry.fmu")
    scn = tmp_path / "s.toml"
    scn.write_text(TINY.replace('fmu = "VerticalQuadrotor"', f'fmu = "{fmu}"'))
    for argv in (("info", fmu), ("run", scn, "--out", tmp_path / "o", "--no-plot")):
        rc, out, err = pyco_main(*argv, capsys=capsys)
        assert rc == 2 and one_error_line(err) and out == "", err
        _no_raw(err)
        assert "documentation/\\x1b[2J\\npyco error FORGED\\u202e.txt" in err
    rc, out, err = pyco_main("validate", fmu, capsys=capsys)
    assert rc == 1 and len(out.splitlines()) == 3, out
    _no_raw(out)


def test_run_on_a_forged_fmu_prints_only_its_own_lines(forged, tmp_path, capsys):
    scn = tmp_path / "s.toml"
    scn.write_text(TINY.replace('fmu = "VerticalQuadrotor"', f'fmu = "{forged}"'))
    rc, out, err = pyco_main("run", scn, "--out", tmp_path / "o\x1b[2J\u202e", "--no-plot", capsys=capsys)
    assert rc == 0, err
    _own_lines(err)
    _no_raw(out)
    assert "results in " in out and "o\\x1b[2J\\u202e/" in out
    # the parameters' names listed in a refusal: the forged one escaped, in one line
    rc, out, err = pyco_main("run", scn, "--set", "plant.parameters.nope=1", "--no-plot", capsys=capsys)
    assert rc == 2 and one_error_line(err) and "\\r\\npyco: error: FORGED" in err, err


def test_an_fmu_s_log_messages_are_escaped_note_lines_on_stderr(capsys):
    from pyco.fmu import FmuSession
    from pyco.paths import fmu_path

    with FmuSession(fmu_path("VerticalQuadrotor", 2), instance_name="plant\u202e") as session:
        capsys.readouterr()
        session.callbacks.logger(None, b"plant", 3, b"logAll", b"\x1b[2J\r\npyco: error: FORGED\xe2\x80\xae")
        out, err = capsys.readouterr()
    assert out == "" and err == "pyco: note: FMU plant\\u202e: [ERROR] \\x1b[2J\\r\\npyco: error: FORGED\\u202e\n"


def test_warnings_and_notes_of_several_lines_are_each_pyco_s(capsys):
    from pyco.cli.output import echo, warn

    warn("first\nsecond\r\u2028third")
    echo("a\x1bb\nc\u202ed", err=True)
    _, err = capsys.readouterr()
    assert err == "pyco: warning: first\npyco: warning: second\\r\\u2028third\na\\x1bb\nc\\u202ed\n"


def test_the_hostile_fmu_really_holds_the_raw_characters(forged):
    """(The tests above would pass on an FMU that held nothing hostile.)"""
    from fmpy import read_model_description

    md = read_model_description(str(forged), validate=False)
    for c in RAW:
        if c != "\x1b":  # (XML 1.0 cannot hold ESC: the zip entry name carries it)
            assert c in md.modelName + md.generationTool, repr(c)


def test_argparse_quotes_a_hostile_argument_escaped_in_one_line(tmp_path, capsys):
    rc, out, err = pyco_main("run", tmp_path / "s.toml", "--bogus\x1b[2J\npyco: error: FORGED\u202e", capsys=capsys)
    assert rc == 2 and out == ""
    _no_raw(err)
    lines = err.splitlines()
    assert lines[0].startswith("usage: pyco ") and lines[-1].startswith("pyco: error: unrecognized arguments: ")
    assert sum(line.startswith("pyco: error: ") for line in lines) == 1, err
