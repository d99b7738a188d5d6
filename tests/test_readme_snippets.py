"""The README's sections "Run the loop in another tool" and "Using the library": their blocks,
run exactly as written.

"Using the library": each python block runs in a fresh folder and writes the files it names.

"Run the loop in another tool":
The blocks are read from README.md (the ``sh`` block's ``pyco`` command, then the libcosim and
the FMPy ``python`` blocks), run in a fresh folder, and what they print is checked against
``pyco run`` of the same scenario: libcosim detects the oscillation within 2 % of the height
pyco detects it at (a Jacobi master applies each thrust one base step later; the export's base
step is ``pyco.export.ssp.PYCO_TIMING_MAX_STEP``, ``tests/test_ssp_export.py`` measures the
difference at 1 and 10 ms). Each snippet prints less than 10 kB (no call trace). FMPy starts
every input at 0 (docs/ssp.md), so it is compared with libcosim given that start: it detects at
the same sample; its height differs by what FMPy's clock (``t += h``) adds in the growing
oscillation (printed; docs/ssp.md).
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_ssp_export import _base_step, _libcosim

from pyco import scenario
from pyco.paths import scenario_path

README = Path(__file__).resolve().parent.parent / "README.md"
SECTION = "## Run the loop in another tool"


def _blocks():
    text = README.read_text(encoding="utf-8")
    start = text.index(SECTION)
    end = text.index("\n## ", start + len(SECTION))
    return re.findall(r"```(\w+)\n(.*?)```", text[start:end], flags=re.S)


def test_the_section_has_the_export_command_and_a_libcosim_and_an_fmpy_snippet():
    kinds = [(lang, "libcosimpy" in code, "fmpy" in code) for lang, code in _blocks()]
    assert kinds == [("sh", False, False), ("python", True, False), ("python", False, True)]


def _height(out, tool, what="height", unit="m"):
    m = re.search(rf"^{tool}: detection {what} (\S+) {unit}$", out, flags=re.M)
    assert m, out
    return float(m.group(1))


def test_the_readme_snippets_run_and_detect_where_pyco_detects(tmp_path, pyco_here):
    (_, command), (_, libcosim), (_, fmpy) = _blocks()
    for line in command.strip().splitlines():
        argv = shlex.split(line.split("#")[0])
        assert argv[0] == "pyco"
        proc = pyco_here(*argv[1:], cwd=tmp_path)  # the command in this process, the snippets each in their own
        assert proc.returncode == 0, proc.stderr
    outputs = {}
    for tool, code in (("libcosim", libcosim), ("FMPy", fmpy)):
        proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        printed = len(proc.stdout.encode()) + len(proc.stderr.encode())
        print(f"the README's {tool} snippet printed {printed} bytes")
        assert printed < 10_000  # the parts' call trace only when logCalls is asked for (issue 25)
        outputs[tool] = _height(proc.stdout, tool)
        if tool == "FMPy":
            fmpy_time = _height(proc.stdout, tool, "time", "s")
    pyco_height = scenario.run(scenario.load(scenario_path("fixed_gain_landing"))).summary()["detection_height"]
    ssp = tmp_path / "exported" / "fixed_gain_landing.ssp"
    # libcosim from FMPy's start, at the SSD's base step, to a second past FMPy's detection (it must detect too)
    steps = int(round((fmpy_time + 1.0) / _base_step(ssp)))
    rows = _libcosim(ssp, steps, ["detector.detected", "detector.detection_height", "detector.detection_time"], True)
    k = int(np.argmax(rows[:, 0] > 0.5))
    print(
        f"detection height: pyco run {pyco_height:.4f} m, "
        + ", ".join(f"{t} {v:.4f} m" for t, v in outputs.items())
        + f"; libcosim from FMPy's zero start {rows[k, 1]:.4f} m at {rows[k, 2]:.3f} s, FMPy at {fmpy_time:.3f} s"
    )
    assert outputs["libcosim"] == pytest.approx(pyco_height, rel=0.02)  # issue 15's bound
    assert rows[k, 0] == 1.0 and fmpy_time == pytest.approx(rows[k, 2], abs=1e-9)  # the same sample


LIBRARY = "## Using the library"


def test_the_library_snippets_run_as_written(tmp_path):
    """The python blocks of "Using the library", each run in a fresh folder beside the scenarios
    (as from the repository's root): they run, and the files they name are written."""
    text = README.read_text(encoding="utf-8")
    start = text.index(LIBRARY)
    section = text[start : text.index("\n## ", start + len(LIBRARY))]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 3 and "result.plot(axes" in blocks[1]
    (tmp_path / "scenarios").symlink_to(README.parent / "scenarios")
    for code in blocks:
        proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
    for name in ("landing.csv", "landing.png", "height_and_gain.png"):
        assert (tmp_path / name).stat().st_size > 0, name
