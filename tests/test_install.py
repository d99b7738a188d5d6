"""pyco installs like any Python package: the wheel carries the FMUs and scenarios.

The wheel is built offline (``--no-build-isolation --no-index``: the test extra
brings a setuptools with ``bdist_wheel``) from a copy of the files packaging
reads, installed without dependencies into a fresh virtual environment outside
the checkout, and run from a folder that is not the checkout.  A fresh venv
created from this (virtual-environment) Python cannot see this environment's
packages through ``--system-site-packages`` -- that flag means the base
interpreter's -- so one ``.pth`` line lends it this environment's site-packages
for the dependencies; ``.pth`` files found there (the editable install's finder)
are not executed, so the ``pyco`` imported is the wheel's.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from pyco import paths

ROOT = Path(__file__).resolve().parent.parent
#: what building the wheel reads
PACKAGING = ("pyproject.toml", "setup.py", "README.md", "pyco", "fmus", "scenarios")


def _run(cmd, **kw):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=300, **kw)
    assert proc.returncode == 0, f"{cmd}\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A fresh venv outside the checkout with the wheel installed: its ``bin/`` folder."""
    base = tmp_path_factory.mktemp("install")
    src = base / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "build", "dist")
    for name in PACKAGING:
        p = ROOT / name
        if p.is_dir():
            shutil.copytree(p, src / name, ignore=ignore)
        else:
            shutil.copy2(p, src / name)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PIP_FIND_LINKS")}
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-w",
            base / "dist",
            src,
        ],
        env=env,
    )
    (wheel,) = (base / "dist").glob("pyco-*.whl")
    venv = base / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv])
    py = venv / "bin" / "python"
    site = Path(_run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip())
    here = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "_pyco_test_dependencies.pth").write_text("\n".join(sorted(here)) + "\n")
    _run([sys.executable, "-m", "pip", "--python", py, "install", "-q", "--no-deps", "--no-index", wheel], env=env)
    return venv / "bin", wheel, env


@pytest.fixture
def elsewhere(tmp_path):
    work = tmp_path / "elsewhere"
    work.mkdir()
    return work


def test_the_wheel_carries_the_fmus_and_scenarios(installed):
    import zipfile

    _, wheel, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    for fmu in paths.shipped_fmus():
        assert f"pyco/fmus/{fmu.parent.name}/{fmu.name}" in names
    for name in paths.shipped_scenarios():
        assert f"pyco/scenarios/{name}.toml" in names
    assert "pyco/export/c/fmi2.c" in names


def test_installed_pyco_runs_a_shipped_scenario_by_name(installed, elsewhere):
    bin_, _, env = installed
    where = _run([bin_ / "python", "-c", "import pyco; print(pyco.__file__)"], cwd=elsewhere, env=env)
    assert Path(where.stdout.strip()).is_relative_to(bin_.parent), where.stdout  # the wheel's, not the checkout's
    proc = _run([bin_ / "pyco", "run", "edge_landing", "--out", "R"], cwd=elsewhere, env=env)
    assert "results in R/" in proc.stdout
    out = elsewhere / "R"
    lines = (out / "timeseries.csv").read_text().splitlines()
    assert lines[0].startswith("time,") and len(lines) > 1000
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_reason"] == "final_landing"
    assert (out / "plot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("timeseries.csv", "summary.json", "plot.png"):
        assert (out / name).stat().st_mode & 0o777 == 0o644


def test_installed_pyco_validates_its_fmus_and_lists_its_scenarios(installed, elsewhere):
    bin_, _, env = installed
    n = len(paths.shipped_fmus())  # the checkout's: every exported model for FMI 2 and 3
    assert n >= 4
    proc = _run([bin_ / "pyco", "validate"], cwd=elsewhere, env=env)
    assert proc.stdout.strip().endswith(f"0 problems in {n} FMUs")
    assert proc.stdout.count(": OK") == n and str(bin_.parent) in proc.stdout
    proc = _run([bin_ / "pyco", "scenarios"], cwd=elsewhere, env=env)
    assert "edge_landing  " in proc.stdout and "landing on the edge of oscillation" in proc.stdout
    assert "paper/detection_p" in proc.stdout
    # no Modelica sources installed: pyco build says what it needs, exit 2
    proc = subprocess.run([bin_ / "pyco", "build"], cwd=elsewhere, env=env, capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.startswith("pyco: error: --modelica: required"), proc.stderr


def test_a_checkout_uses_its_own_folders():
    """Editable install or ``python -m pyco`` in the checkout: ``pyco build`` rewrites the checkout's fmus/."""
    from pyco.cli import build as cli_build
    from pyco.cli import make_parser

    assert paths.checkout() == ROOT
    assert paths.fmu_dir() == ROOT / "fmus" and paths.scenario_dir() == ROOT / "scenarios"
    seen = {}
    args = make_parser().parse_args(["build"])
    import pyco.export.build as export_build

    real = export_build.build_fmus
    try:
        export_build.build_fmus = lambda modelica, out, *a, **k: seen.update(modelica=modelica, out=out) or []
        cli_build.cmd_build(args)
    finally:
        export_build.build_fmus = real
    assert Path(seen["out"]) == ROOT / "fmus" and Path(seen["modelica"]) == ROOT / "modelica"


def test_scenario_names_resolve_to_shipped_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert paths.scenario_path("edge_landing") == ROOT / "scenarios" / "edge_landing.toml"
    assert paths.scenario_path("paper/detection_p.toml") == ROOT / "scenarios" / "paper" / "detection_p.toml"
    (tmp_path / "edge_landing").write_text("")  # an existing file wins over a shipped name
    assert paths.scenario_path("edge_landing") == Path("edge_landing")
    assert paths.scenario_path("nope") == Path("nope")
