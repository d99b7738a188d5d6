"""The bad-call harness of the part FMUs (tests/harness/part_badcalls.c) under AddressSanitizer and
UndefinedBehaviorSanitizer (float-cast-overflow included): each part's sources, as its FMU carries
them, compiled with the harness; every bad call refused, no sanitizer report, no allocation
outstanding through the importer's memory callbacks (issue 25: a retried refused doStep leaked
its delay line, a 1e-300 s step cast 3e298 to long long)."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from pyco.export.parts import PARTS, part_fmu_path

HARNESS = Path(__file__).with_name("harness") / "part_badcalls.c"
FLAGS = ["-std=c99", "-g", "-O1", "-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all"]


@pytest.mark.parametrize("model", list(PARTS))
def test_bad_calls_under_asan_and_ubsan(model, tmp_path):
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "a C compiler with AddressSanitizer is needed (gcc)"
    with zipfile.ZipFile(part_fmu_path(model)) as z:
        for name in z.namelist():
            if name.startswith("sources/"):
                z.extract(name, tmp_path)
    exe = tmp_path / "badcalls"
    subprocess.run(
        [cc, *FLAGS, "-I", str(tmp_path / "sources"), str(HARNESS), "-o", str(exe), "-lm"],
        check=True,
        capture_output=True,
        timeout=120,
    )
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.startswith("ok ") and int(proc.stdout.split()[1]) > 800
    assert "runtime error" not in proc.stderr and "Sanitizer" not in proc.stderr
