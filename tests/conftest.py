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
