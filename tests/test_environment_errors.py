"""Environment errors are one line and exit 1: a full disk, a temp folder that cannot take the FMU,
an FMU binary that cannot be loaded.

The disk is not filled: writes go to ``/dev/full``, where the kernel answers every write with
``ENOSPC`` -- the writer's temporary file (atomic writes) or the unzipping of the FMU is redirected
there in-process, and ``pyco.cli.main`` runs the command.
"""

from __future__ import annotations

import errno
import os
import shutil
import tempfile

import pytest
from conftest import write_broken_fmu

from pyco.cli import main

RUN = ["run", "edge_landing", "--set", "run.end_time=0.3", "--no-plot"]

needs_dev_full = pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pyco: error: "), err
    assert "Traceback" not in err
    return lines[0]


@needs_dev_full
def test_disk_full_while_writing_the_results_is_one_line(tmp_path, monkeypatch, capsys):
    real_mkstemp = tempfile.mkstemp

    out = tmp_path / "out"

    def mkstemp_on_a_full_disk(*args, **kwargs):
        fd, name = real_mkstemp(*args, **kwargs)  # the file exists; its writes into --out go to /dev/full
        if not name.startswith(str(out)):  # the temp folder (the recording) is on another disk
            return fd, name
        os.close(fd)
        return os.open("/dev/full", os.O_WRONLY), name

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp_on_a_full_disk)
    rc = main([*RUN, "--out", str(out)])
    line = _one_error_line(capsys.readouterr().err)
    assert rc == 1
    assert line == (
        f"pyco: error: {out / 'timeseries.csv'}: no space left on device "
        "(free some space, or write elsewhere with --out) [errno 28 ENOSPC]"
    )
    assert not any(out.glob(".*.tmp")), "the temporary file is removed"


def test_other_os_errors_are_not_disguised_as_a_full_disk():
    from pyco.cli.output import disk_full_message

    assert disk_full_message(OSError(errno.EACCES, "Permission denied", "f")) is None
    assert disk_full_message(OSError(errno.EDQUOT, "Disk quota exceeded", "f")) == (
        "f: disk quota exceeded (free some space, or write elsewhere with --out)"
    )


@needs_dev_full
def test_a_full_temp_folder_when_the_fmu_is_unzipped_is_one_line(tmp_path, monkeypatch, capsys):
    real_copy = shutil.copyfileobj

    def copy_to_a_full_disk(src, dst, *args, **kwargs):  # zipfile extracts through copyfileobj
        with open("/dev/full", "wb") as full:
            real_copy(src, full, *args, **kwargs)

    temp = tmp_path / "temp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    monkeypatch.setattr(shutil, "copyfileobj", copy_to_a_full_disk)
    rc = main([*RUN, "--out", str(tmp_path / "out")])
    line = _one_error_line(capsys.readouterr().err)
    assert rc == 1
    assert line == (
        f"pyco: error: VerticalQuadrotor.fmu: cannot unzip into the temp folder {temp}: no space left on device "
        "(free some space there or set TMPDIR to another folder)"
    )
    assert list(temp.iterdir()) == [], "the partly unzipped FMU is removed"
    assert not (tmp_path / "out").exists(), "nothing is written: the simulation never started"


def test_a_temp_folder_that_cannot_be_written_is_one_line_naming_it(tmp_path, monkeypatch, capsys):
    # a temp folder under a file fails for root too (a read-only folder does not stop root);
    # an unusable $TMPDIR itself is no error: Python's tempfile falls back to /tmp
    (tmp_path / "afile").write_text("")
    temp = tmp_path / "afile" / "temp"
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    rc = main([*RUN, "--out", str(tmp_path / "out")])
    line = _one_error_line(capsys.readouterr().err)
    assert rc == 1
    assert line == (
        f"pyco: error: VerticalQuadrotor.fmu: cannot unzip into the temp folder {temp}: not a directory "
        "(set TMPDIR to a writable folder)"
    )


def test_an_fmu_binary_that_cannot_be_loaded_is_one_line(tmp_path, pyco_here):
    fmu = write_broken_fmu(tmp_path / "Broken.fmu")
    scn = tmp_path / "s.toml"
    scn.write_text(
        f'[run]\nend_time = 1.0\n[plant]\nfmu = "{fmu}"\n[observer]\nperiod = 0.03\n[controller]\ngain = 5.0\n'
    )
    r = pyco_here("run", scn, "--out", tmp_path / "o", "--no-plot")
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    errors = [line for line in r.stdout.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, r.stdout
    # the unzipped folder is gone by now: the library is named as in the FMU (the loader's reason follows)
    assert errors[0].startswith("error: Broken.fmu: initialization failed: Failed to load shared library binaries/"), (
        errors
    )
    assert "pyco-fmu-" not in errors[0], errors
