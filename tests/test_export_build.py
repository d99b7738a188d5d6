"""``pyco build`` / ``validate`` / ``info``: sync of fmus/ with modelica/, source FMUs, errors.

The CLI is tested in this process (``pyco_here``), the timed full build through a subprocess; the
Modelica examples are built into a temporary folder and checked against analytic results and an independent
integration.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pyco
from pyco.errors import BuildError
from pyco.export import EXPORTED_MODELS, default_fmu_path, repo_root
from pyco.export.build import build_fmus, fmu_content, write_fmu
from pyco.export.parts import PARTS

REPO = Path(pyco.__file__).resolve().parent.parent
MODELICA = REPO / "modelica"
CONTRACT = [f"fmi{v}/{m}.fmu" for v in (2, 3) for m in EXPORTED_MODELS]
#: the part FMUs (tests/test_part_fmus.py checks them against their sources)
PART_CONTRACT = [f"parts/{m}.fmu" for m in PARTS]


def run_pyco(*args, env=None, cwd=None):
    """``python -m pyco ARGS`` in a subprocess (the timed build, interpreter start included)."""
    return subprocess.run(
        [sys.executable, "-m", "pyco", *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd or REPO
    )


@pytest.fixture
def cli(pyco_here):
    """``pyco ARGS`` in this process, from the repository's root."""
    return lambda *args, env=None, cwd=None: pyco_here(*args, env=env, cwd=cwd or REPO)


def assert_clean_error(proc, pattern):
    import re

    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pyco: error: "), proc.stderr
    assert re.search(pattern, lines[0]), lines[0]


@pytest.fixture(scope="module")
def rebuilt(tmp_path_factory):
    """All models rebuilt from modelica/ by the CLI into a fresh folder (timed)."""
    out = tmp_path_factory.mktemp("fmus")
    t0 = time.perf_counter()
    proc = run_pyco("build", "--modelica", MODELICA, "--out", out)
    elapsed = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    return out, proc.stdout, elapsed


@pytest.fixture()
def package_copy(tmp_path):
    """A writable copy of modelica/ to break."""
    dst = tmp_path / "modelica"
    shutil.copytree(MODELICA, dst)
    return dst


# --------------------------------------------------------------------------- build and sync
def test_build_writes_every_fmu_and_reports_the_time(rebuilt):
    out, stdout, elapsed = rebuilt
    for rel in CONTRACT:
        assert (out / rel).is_file()
        assert f"wrote {out / rel}" in stdout
    assert f"built {len(CONTRACT)} FMUs ({', '.join(sorted(EXPORTED_MODELS))}) in" in stdout
    print(f"pyco build of all models (CLI, incl. interpreter start): {elapsed:.2f} s")
    assert elapsed < 300  # a hang, not a speed (the time is printed; the machines are shared and noisy)


def test_committed_fmus_are_exactly_the_contract():
    committed = sorted(p.relative_to(REPO / "fmus").as_posix() for p in (REPO / "fmus").rglob("*.fmu"))
    assert committed == sorted(CONTRACT + PART_CONTRACT)
    for m in EXPORTED_MODELS:
        for v in (2, 3):
            assert default_fmu_path(m, v).is_file()


@pytest.mark.parametrize("rel", CONTRACT)
def test_committed_fmus_are_in_sync_with_modelica(rebuilt, rel):
    """modelDescription.xml and sources/ of fmus/ equal a fresh build from modelica/."""
    out, _, _ = rebuilt
    committed, fresh = fmu_content(REPO / "fmus" / rel), fmu_content(out / rel)
    differing = sorted(n for n in set(committed) | set(fresh) if committed.get(n) != fresh.get(n))
    assert not differing, f"fmus/{rel} is out of date (run pyco build): {differing}"


@pytest.mark.parametrize("rel", CONTRACT)
def test_fmu_carries_its_sources_and_a_binary(rel):
    from fmpy import read_model_description

    path = REPO / "fmus" / rel
    md = read_model_description(str(path))
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
    files = [f for s in md.buildConfigurations[0].sourceFileSets for f in s.sourceFiles]
    assert files and all(f"sources/{f}" in names for f in files)
    version = int(md.fmiVersion[0])
    platform = fmpy.platform if version == 2 else fmpy.platform_tuple
    assert f"binaries/{platform}/{md.coSimulation.modelIdentifier}{fmpy.sharedLibraryExtension}" in names
    assert md.coSimulation.modelIdentifier == md.modelExchange.modelIdentifier == path.stem
    if version == 3:
        assert "sources/buildDescription.xml" in names


def test_token_derives_from_the_content(tmp_path):
    from fmpy import read_model_description

    a = read_model_description(str(default_fmu_path("VerticalQuadrotor", 2))).guid
    b = read_model_description(str(default_fmu_path("PlanarQuadrotor", 2))).guid
    c = read_model_description(str(default_fmu_path("VerticalQuadrotor", 3))).instantiationToken
    assert len({a, b, c}) == 3


def _trajectory(path, kind):
    signal = np.array([(0.0, 11.0), (2.0, 11.0), (2.0, 12.5), (4.0, 12.5)], dtype=[("time", float), ("thrust", float)])
    params = dict(wind_mean=0.5, gust_amplitude=1.0, efficiency_slope=0.1, efficiency_offset=0.2, m=1.1)
    return fmpy.simulate_fmu(
        str(path),
        fmi_type=kind,
        stop_time=4.0,
        output_interval=0.01,
        start_values=params,
        input=signal,
        output=["z", "vz", "az"],
    )


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("toolchain", ["fmpy", "pyco"])
def test_fmu_rebuilt_from_its_sources_gives_the_same_trajectory(tmp_path, version, toolchain):
    original = default_fmu_path("VerticalQuadrotor", version)
    unzipdir = tmp_path / "unzipped"
    with zipfile.ZipFile(original) as zf:
        zf.extractall(unzipdir)
    shutil.rmtree(unzipdir / "binaries")
    if toolchain == "fmpy":
        if not shutil.which("cmake"):
            pytest.skip("FMPy's build path needs cmake")
        from fmpy.build import build_platform_binary

        build_dir = tmp_path / "cmake"
        build_dir.mkdir()
        build_platform_binary(unzipdir.resolve(), build_dir=build_dir.resolve())
    else:
        from pyco.export.compiler import compile_binary

        compile_binary(unzipdir)
    rebuilt_fmu = write_fmu(unzipdir, tmp_path / "Rebuilt.fmu")
    for kind in ("CoSimulation", "ModelExchange"):
        a, b = _trajectory(original, kind), _trajectory(rebuilt_fmu, kind)
        assert len(a) == len(b)
        for name in ("z", "vz", "az"):
            np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-9)


# --------------------------------------------------------------------------- errors
def test_broken_modelica_names_file_and_line(package_copy, tmp_path, cli):
    drag = package_copy / "QuadrotorOF" / "Blocks" / "Drag.mo"
    lines = drag.read_text().splitlines()
    n = next(i for i, line in enumerate(lines) if line.strip().startswith("v_air = "))
    lines[n] = lines[n].rstrip(";")  # missing semicolon
    drag.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    proc = cli("build", "--modelica", package_copy, "--out", out)
    assert_clean_error(proc, rf"Drag\.mo:{n + 2}:\d+: Modelica syntax error")
    assert not out.exists()


def test_unknown_model_is_named(tmp_path, cli):
    out = tmp_path / "out"
    proc = cli("build", "--modelica", MODELICA, "--out", out, "VerticalQuadrotor", "Nope")
    assert_clean_error(proc, r"unknown model 'Nope'.*exported models: " + ", ".join(sorted(EXPORTED_MODELS)))
    assert not out.exists()


def test_construct_outside_the_subset_is_named(package_copy, tmp_path, cli):
    drag = package_copy / "QuadrotorOF" / "Blocks" / "Drag.mo"
    text = drag.read_text()
    drag.write_text(text.replace("*speed;", "*noEvent(speed);"))
    n = next(i for i, line in enumerate(drag.read_text().splitlines(), 1) if "noEvent" in line)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("unrelated")
    proc = cli("build", "--modelica", package_copy, "--out", out)
    assert_clean_error(
        proc,
        rf"Drag\.mo:{n}: function noEvent\(\) is outside the Modelica "
        "subset pymoca translates",
    )
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_missing_compiler_from_cc_is_named(tmp_path, cli):
    out = tmp_path / "out"
    env = dict(os.environ, CC="/nonexistent/cc")
    proc = cli("build", "--modelica", MODELICA, "--out", out, env=env)
    assert_clean_error(proc, r"C compiler '/nonexistent/cc' \(from \$CC\) not found")
    assert not out.exists()


def test_no_compiler_on_path_is_named(tmp_path, cli):
    out = tmp_path / "out"
    empty = tmp_path / "bin"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "CC"}
    env["PATH"] = str(empty)
    proc = cli("build", "--modelica", MODELICA, "--out", out, env=env)
    assert_clean_error(proc, r"no C compiler found")
    assert not out.exists()


def test_failing_compiler_leaves_no_partial_fmu(tmp_path, cli):
    if not shutil.which("false"):
        pytest.skip("no 'false' program")
    out = tmp_path / "out"
    proc = cli("build", "--modelica", MODELICA, "--out", out, env=dict(os.environ, CC="false"))
    assert_clean_error(proc, r"C compiler failed on")
    assert not out.exists()


def _package(tmp_path, body):
    root = tmp_path / "mo" / "P"
    root.mkdir(parents=True)
    (root / "package.mo").write_text('within ;\npackage P "test package"\nend P;\n')
    (root / "M.mo").write_text("within P;\n" + body)
    return tmp_path / "mo"


@pytest.mark.parametrize(
    "body, message",
    [
        (
            'model M "m"\n  Real x(start=1, fixed=true) "x";\n  Real y "y";\nequation\n'
            "  der(x) = -y;\n  y*y*y + y = x;\nend M;\n",
            "nonlinear in y",
        ),
        (
            'model M "m"\n  Real x(start=1, fixed=true) "x";\n  Real y "y";\n  Real w "w";\nequation\n'
            "  der(x) = -y;\n  y = w + x;\n  w = 2*y - x;\nend M;\n",
            "algebraic loop among",
        ),
        (
            'model M "m"\n  Real x(start=1, fixed=true) "x";\n  Real y "y";\nequation\n  der(x) = -x;\nend M;\n',
            "not balanced",
        ),
        ('block B "b"\n  parameter Real k = 1 "k";\n  output Real y "y";\nequation\n  y = k*time;\nend B;\n', None),
    ],
)
def test_equations_outside_the_supported_subset(tmp_path, body, message):
    from pyco.export.modelica import load_library, translate

    lib = load_library(_package(tmp_path, body))
    if message is None:
        translate(lib, "P.B")  # a plain block is fine
        return
    with pytest.raises(BuildError, match=message):
        translate(lib, "M")


def test_self_bound_modifier_is_detected(tmp_path):
    """pymoca resolves ``a(k=k)`` to ``a.k = a.k``; the export refuses it with a hint."""
    from pyco.export.modelica import load_library, translate

    root = _package(
        tmp_path,
        'model M "m"\n  parameter Real k = 2 "k";\n  A a(k=k) "a";\n'
        '  output Real y "y";\nequation\n  y = a.y;\nend M;\n',
    )
    (root / "P" / "A.mo").write_text(
        'within P;\nblock A "a"\n  parameter Real k = 1 "k";\n  output Real y "y";\nequation\n  y = k*time;\nend A;\n'
    )
    with pytest.raises(BuildError, match=r"M\.mo:4: parameter a\.k is bound to itself"):
        translate(load_library(root), "M")


# --------------------------------------------------------------------------- examples
@pytest.fixture(scope="module")
def examples(tmp_path_factory):
    out = tmp_path_factory.mktemp("examples")
    names = ["QuadrotorOF.Examples.Hover", "QuadrotorOF.Examples.GustyHover", "QuadrotorOF.Examples.PlanarDrift"]
    built = build_fmus(MODELICA, out, names, fmi_versions=(2,))
    return {b.model: b.path for b in built}


def _run_example(path):
    return fmpy.simulate_fmu(str(path), fmi_type="CoSimulation")  # the experiment annotation


def test_example_hover_stays_at_its_height(examples):
    res = _run_example(examples["Hover"])
    assert res["time"][-1] == pytest.approx(10.0)
    np.testing.assert_allclose(res["z"], 5.0, atol=1e-9)
    np.testing.assert_allclose(res["vz"], 0.0, atol=1e-9)


def test_example_planar_drift_follows_the_analytic_solution(examples):
    """dvx/dt = k (w - vx)^2, vx(0) = 0  =>  vx = w - 1/(1/w + k t), k = rho C_D A/(2 m)."""
    res = _run_example(examples["PlanarDrift"])
    k, w = 0.5 * 1.204 * 0.25 * 0.25 / 1.0, 2.0
    t = res["time"]
    np.testing.assert_allclose(res["vx"], w - 1.0 / (1.0 / w + k * t), atol=1e-8)
    np.testing.assert_allclose(res["x"], w * t - np.log(1.0 + k * w * t) / k, atol=1e-7)
    np.testing.assert_allclose(res["z"], 10.0, atol=1e-9)


def test_example_gusty_hover_matches_an_independent_integration(examples):
    res = _run_example(examples["GustyHover"])
    m, g, W, a, b, c = 1.0, 9.81, 4.0, 1.0, 0.5, 0.5
    k = 0.5 * 1.204 * 0.25 * 0.25

    def rhs(t, s):
        v_air = W * np.sin(a * t) - s[1]
        u = m * g
        eff = max(u - b * v_air * u - c * v_air, 0.0)
        return [s[1], (eff + k * v_air * abs(v_air)) / m - g]

    sol = solve_ivp(rhs, (0, 10), [10.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12, t_eval=res["time"])
    np.testing.assert_allclose(res["z"], sol.y[0], atol=1e-6)


# --------------------------------------------------------------------------- validate and info
def test_validate_default_finds_zero_problems(cli):
    proc = cli("validate")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip().endswith(f"0 problems in {len(CONTRACT) + len(PART_CONTRACT)} FMUs")


def test_validate_prints_every_problem_and_exits_1(tmp_path, cli):
    bad = tmp_path / "Bad.fmu"
    with zipfile.ZipFile(default_fmu_path("VerticalQuadrotor", 2)) as zin, zipfile.ZipFile(bad, "w") as zout:
        for n in zin.namelist():
            data = zin.read(n)
            if n == "modelDescription.xml":
                data = data.replace(b'name="az"', b'name="v_air"')
                data = data.replace(b'unit="N" start="0.0"', b'unit="N"')
            zout.writestr(n, data)
    proc = cli("validate", bad, default_fmu_path("PlanarQuadrotor", 3))
    assert proc.returncode == 1  # problems found (not their number: 2 is a usage error)
    assert 'The variable name "v_air"' in proc.stdout and "has no start value" in proc.stdout
    assert "PlanarQuadrotor.fmu: OK" in proc.stdout
    missing = cli("validate", tmp_path / "missing.fmu")  # an FMU that is not there: an input error, as in pyco info
    assert missing.returncode == 2 and missing.stderr.startswith("pyco: error: no such FMU: ")
    assert len(missing.stderr.splitlines()) == 1


@pytest.mark.parametrize("version", [2, 3])
def test_info_lists_causality_unit_start_and_description(version, cli):
    proc = cli("info", default_fmu_path("PlanarQuadrotor", version))
    assert proc.returncode == 0, proc.stderr
    rows = {line.split()[0]: line.split() for line in proc.stdout.splitlines()[5:] if line.strip()}
    assert rows["m"][:5] == ["m", "parameter", "fixed", "kg", "1.0"]
    assert rows["thrust"][:5] == ["thrust", "input", "continuous", "N", "0.0"]
    assert rows["z"][:4] == ["z", "output", "continuous", "m"]
    assert "Thrust after the propeller efficiency loss" in proc.stdout
    assert f"FMI {version}.0: ModelExchange, CoSimulation" in proc.stdout
    for name in ("x", "vx", "thrust_x", "wind_x_mean", "gust_x_amplitude", "gust_x_frequency"):
        assert name in rows


def test_info_on_a_missing_file_is_a_clean_error(tmp_path, cli):
    assert_clean_error(cli("info", tmp_path / "nope.fmu"), "no such FMU")


def test_default_fmu_path():
    assert default_fmu_path("VerticalQuadrotor") == repo_root() / "fmus/fmi2/VerticalQuadrotor.fmu"
    assert default_fmu_path("PlanarQuadrotor", 3, root="/x") == Path("/x/fmus/fmi3/PlanarQuadrotor.fmu")
    with pytest.raises(ValueError, match="fmi_version"):
        default_fmu_path("VerticalQuadrotor", 1)
