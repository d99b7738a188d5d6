"""Shared test helpers."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest


def fire(component, t, **inputs):
    """Fire ``component`` at ``t`` with inputs by name; unnamed inputs take their declared defaults."""
    missing = [i for i in component.inputs if i not in inputs and i not in component.input_defaults]
    if missing:
        raise TypeError(f"{component.name}: inputs {missing} have no default")
    unknown = set(inputs) - set(component.inputs)
    if unknown:
        raise TypeError(f"{component.name}: no inputs {sorted(unknown)}")
    return component.step(t, [inputs.get(i, component.input_defaults.get(i)) for i in component.inputs])


def write_broken_fmu(path) -> Path:
    """Write to ``path`` the shipped VerticalQuadrotor FMU (FMI 2) with binaries that cannot be loaded;
    its model description is intact, so the failure comes at instantiation."""
    from pyco.paths import fmu_path

    path = Path(path)
    with zipfile.ZipFile(fmu_path("VerticalQuadrotor", 2)) as zin, zipfile.ZipFile(path, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, b"not a shared library" if item.filename.startswith("binaries/") else data)
    return path


def run_pyco(*args, cwd=None, timeout=600, env=None):
    """``python -m pyco ARGS`` in a subprocess (text output)."""
    return subprocess.run(
        [sys.executable, "-m", "pyco", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        env=env,
    )


@pytest.fixture
def pyco_cli():
    return run_pyco


#: a scenario of a fraction of a second (10 control steps): cheap enough to run by the dozen
TINY = """
[run]
end_time = 0.3
[plant]
fmu = "VerticalQuadrotor"
[observer]
period = 0.03
delay = 0.15
[controller]
gain = 5.0
theta_ref = 0.0
"""
#: ``TINY`` with a 3-point sweep and a fit
TINY_SWEEP = (
    TINY
    + """
[sweep]
"controller.gain" = [2.0, 3.0, 4.0]
fit = {x = "controller.gain", y = "final_height"}
"""
)


def pyco_main(*args, capsys):
    """``pyco ARGS`` in this process (no interpreter start): ``(exit code, stdout, stderr)``."""
    from pyco.cli import main

    capsys.readouterr()
    try:
        rc = main([str(a) for a in args])
    except SystemExit as exc:  # argparse
        rc = exc.code if isinstance(exc.code, int) else 2
    out, err = capsys.readouterr()
    return rc, out, err


def tree(path) -> dict:
    """Every entry under ``path`` with its kind and content (files), for byte-identical comparisons."""
    import os
    import stat

    path = Path(path)
    out = {}
    for root, dirs, files in os.walk(path):
        for name in dirs + files:
            p = Path(root) / name
            st = os.lstat(p)
            rel = str(p.relative_to(path))
            if stat.S_ISLNK(st.st_mode):
                out[rel] = ("link", os.readlink(p))
            elif stat.S_ISREG(st.st_mode):
                out[rel] = ("file", p.read_bytes())
            else:
                out[rel] = (stat.S_IFMT(st.st_mode), None)
    return out


def one_error_line(err: str) -> bool:
    """``err`` is exactly one line ``pyco: error: ...`` (no traceback, nothing split)."""
    lines = err.split("\n")
    return len(lines) == 2 and lines[1] == "" and lines[0].startswith("pyco: error: ") and err.splitlines() == lines[:1]


@pytest.fixture(scope="session")
def quick_reproduction(tmp_path_factory):
    """One `pyco reproduce --quick` in process: its folder, results.json, report.md, and what each saved
    figure drew (``{png name: [axes: {"title", "lines": [(x, y, marker, linestyle, label)],
    "points": [(offsets, colour values or None)]}]}``, read from the matplotlib artists before saving)."""
    import json

    import numpy as np
    from matplotlib.collections import PathCollection

    import pyco.plots
    import pyco.reproduce.figures
    from pyco.reproduce import reproduce

    drawn: dict = {}
    real = pyco.plots.save_figure

    def record(fig, path):
        axes = []
        for ax in fig.axes:
            lines = [
                (
                    np.asarray(ln.get_xdata(), float),
                    np.asarray(ln.get_ydata(), float),
                    ln.get_marker(),
                    ln.get_linestyle(),
                    ln.get_label(),
                )
                for ln in ax.get_lines()
            ]
            points = []
            for c in ax.collections:
                if isinstance(c, PathCollection):
                    arr = c.get_array()
                    colour = None if arr is None else np.ma.filled(np.ma.asarray(arr, float), np.nan)
                    points.append((np.asarray(c.get_offsets(), float), colour))
            axes.append({"title": ax.get_title(), "lines": lines, "points": points})
        drawn[Path(path).name] = axes
        real(fig, path)

    out = tmp_path_factory.mktemp("quick")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pyco.plots, "save_figure", record)
        mp.setattr(pyco.reproduce.figures, "save_figure", record)
        reproduce(out, quick=True, log=lambda text: None)
    results = json.loads((out / "results.json").read_text())
    return {"out": out, "results": results, "report": (out / "report.md").read_text(), "drawn": drawn}
