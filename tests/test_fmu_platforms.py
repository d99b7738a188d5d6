"""The FMUs' binaries for every platform: Linux (glibc >= 2.17) and Windows x86_64.

- ``objdump -T`` of every Linux binary: no symbol version newer than GLIBC_2.17,
  and only FMI functions defined;
- the Windows DLLs export only FMI functions and import only KERNEL32 and msvcrt;
- the Windows binaries run for real: a small FMI importer (``tests/harness``),
  cross-compiled with MinGW-w64 and run under Wine, steps each FMU through the FMI 2
  and FMI 3 Co-Simulation API over 10 s of a gusty hover; the same harness compiled
  natively against the Linux binary gives the reference trajectory, itself checked
  against FMPy driving the same binary;
- ``pyco build`` is deterministic with the Windows binaries too, and says in one line
  what it skips without a cross compiler;
- the part FMUs (fmus/parts): the same symbol checks, and each part driven by the same
  harness over 3 s of piecewise-constant inputs gives the same outputs under Wine as on
  Linux (the observer with its noise: the generator's exp and log1p come from each
  platform's C library).

The tools (MinGW-w64, Wine, binutils) are Debian packages that ``.ci/run`` installs:
a missing tool is a failure here, not a skip.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

import pyco
from pyco.errors import BuildError
from pyco.export import EXPORTED_MODELS, default_fmu_path
from pyco.export.build import build_fmus
from pyco.export.codegen import GLUE_DIR
from pyco.export.parts import PARTS, part_fmu_path

REPO = Path(pyco.__file__).resolve().parent.parent
MODELICA = REPO / "modelica"
HARNESS = Path(__file__).with_name("harness") / "fmu_harness.c"
MINGW = "x86_64-w64-mingw32-gcc"
LINUX = {2: "linux64", 3: "x86_64-linux"}
WINDOWS = {2: "win64", 3: "x86_64-windows"}
COMMITTED = [(m, v) for m in EXPORTED_MODELS for v in (2, 3)]
#: the newest glibc symbol version the Linux binaries may need
MAX_GLIBC = (2, 17)

#: 10 s of a gusty hover: mean updraft, gusts, efficiency loss, steps of the thrust
HOVER_STEP, HOVER_STEPS = 0.01, 1000
HOVER_PARAMETERS = {
    "z0": 10.0,
    "wind_mean": 0.5,
    "gust_amplitude": 2.0,
    "gust_frequency": 1.5,
    "efficiency_slope": 0.02,
    "efficiency_offset": 0.05,
}
PLANAR_PARAMETERS = {"wind_x_mean": 1.0, "gust_x_amplitude": 1.5, "gust_x_frequency": 0.7}
THRUST = [(0.0, 9.81), (2.0, 10.3), (5.0, 9.5), (7.5, 9.9)]
THRUST_X = [(0.0, 0.0), (3.0, 0.4), (6.0, -0.2)]
VZ_CMD = [(0.0, 0.0), (2.0, 0.5), (5.0, -0.6), (7.5, 0.2)]
#: the input schedules, by input name (a model gets those of its inputs)
SCHEDULES = (("thrust", THRUST), ("thrust_x", THRUST_X), ("vz_cmd", VZ_CMD))


def _tool(name: str, package: str) -> str:
    path = shutil.which(name)
    if not path:
        pytest.fail(f"{name} not found: install the Debian package {package} (.ci/run does)", pytrace=False)
    return path


def _read_binary(fmu: Path, member: str, dest: Path) -> Path:
    with zipfile.ZipFile(fmu) as zf:
        data = zf.read(member)
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_bytes(data)
    return dest


def _glibc_versions(objdump_t: str) -> dict[str, tuple[int, ...]]:
    """symbol -> the GLIBC version it needs, from ``objdump -T`` output."""
    found = {}
    for line in objdump_t.splitlines():
        m = re.search(r"\bGLIBC_(\d+(?:\.\d+)+)\)?\s+(\S+)\s*$", line)
        if m:
            found[m.group(2)] = tuple(int(x) for x in m.group(1).split("."))
    return found


def _dll_exports(objdump_p: str) -> list[str]:
    """Names in the export table of ``objdump -p`` output of a PE file."""
    table = objdump_p.split("[Ordinal/Name Pointer] Table", 1)
    assert len(table) == 2, "no export table"
    names = []
    for line in table[1].splitlines()[1:]:
        m = re.match(r"\s*\[\s*\d+\]\s+(\S+)", line)
        if not m:
            break
        names.append(m.group(1))
    return names


# --------------------------------------------------------------------------- what ships
@pytest.mark.parametrize("model, version", COMMITTED)
def test_committed_fmu_carries_linux_and_windows_binaries(model, version):
    with zipfile.ZipFile(default_fmu_path(model, version)) as zf:
        binaries = sorted(n for n in zf.namelist() if n.startswith("binaries/"))
    assert binaries == [f"binaries/{LINUX[version]}/{model}.so", f"binaries/{WINDOWS[version]}/{model}.dll"]


@pytest.mark.parametrize("model, version", COMMITTED)
def test_linux_binary_needs_no_glibc_newer_than_2_17(tmp_path, model, version):
    objdump = _tool("objdump", "binutils")
    so = _read_binary(
        default_fmu_path(model, version), f"binaries/{LINUX[version]}/{model}.so", tmp_path / f"{model}.so"
    )
    out = subprocess.run([objdump, "-T", str(so)], capture_output=True, text=True, check=True).stdout
    versions = _glibc_versions(out)
    assert {"sin", "strlen"} <= set(versions), out  # the parse sees the libc/libm imports
    too_new = {s: ".".join(map(str, v)) for s, v in versions.items() if v[:2] > MAX_GLIBC}
    assert not too_new, f"{so.name} needs symbols newer than GLIBC_2.17: {too_new}"
    defined = [
        line.split()[-1] for line in out.splitlines() if re.match(r"[0-9a-f]+ g\s+DF ", line) and "*UND*" not in line
    ]
    assert len(defined) > 40 and all(n.startswith(f"fmi{version}") for n in defined), defined


@pytest.mark.parametrize("model, version", COMMITTED)
def test_windows_dll_exports_only_fmi_functions(tmp_path, model, version):
    objdump = _tool("x86_64-w64-mingw32-objdump", "binutils-mingw-w64-x86-64")
    dll = _read_binary(
        default_fmu_path(model, version), f"binaries/{WINDOWS[version]}/{model}.dll", tmp_path / f"{model}.dll"
    )
    out = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
    assert (
        "file format pei-x86-64"
        in subprocess.run([objdump, "-f", str(dll)], capture_output=True, text=True, check=True).stdout
    )
    exports = _dll_exports(out)
    assert len(exports) > 40 and all(n.startswith(f"fmi{version}") for n in exports), exports
    for name in ("fmi2Instantiate", "fmi2DoStep") if version == 2 else ("fmi3InstantiateCoSimulation", "fmi3DoStep"):
        assert name in exports
    assert sorted(re.findall(r"DLL Name: (\S+)", out)) == ["KERNEL32.dll", "msvcrt.dll"]
    assert re.search(r"Time/Date\s+Thu Jan  1 00:00:00 1970", out)  # no build timestamp


# --------------------------------------------------------------------------- Wine
@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    """The FMI importer compiled natively and for Windows."""
    from pyco.export.compiler import find_compiler

    out = tmp_path_factory.mktemp("harness")
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(GLUE_DIR)]
    native, exe = out / "fmu_harness", out / "fmu_harness.exe"
    for cmd in (
        find_compiler() + [*flags, str(HARNESS), "-o", str(native), "-ldl"],
        [_tool(MINGW, "gcc-mingw-w64-x86-64"), *flags, str(HARNESS), "-o", str(exe)],
    ):
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    return native, exe


@pytest.fixture(scope="module")
def wine(tmp_path_factory):
    """A function running a Windows program under Wine, in a fresh prefix (timed).

    Output goes to files, not pipes: Wine's background services inherit the
    standard streams and keep a pipe open until the wineserver times out.
    """
    wine = _tool("wine", "wine")
    logs = tmp_path_factory.mktemp("winelogs")
    env = dict(os.environ, WINEDEBUG="-all", WINEPREFIX=str(tmp_path_factory.mktemp("wineprefix")))
    env.pop("DISPLAY", None)

    def run(*args):
        out, err = logs / "stdout", logs / "stderr"
        with open(out, "w") as fout, open(err, "w") as ferr:
            proc = subprocess.run(
                [wine, *map(str, args)], env=env, stdout=fout, stderr=ferr, stdin=subprocess.DEVNULL, timeout=120
            )
        return subprocess.CompletedProcess(proc.args, proc.returncode, out.read_text(), err.read_text())

    t0 = time.perf_counter()
    boot = run("cmd", "/c", "exit")
    print(f"wine: first start (new prefix) {time.perf_counter() - t0:.1f} s")
    assert boot.returncode == 0, boot.stderr
    yield run
    # stop the wineserver of this test's own prefix (and the services it started)
    subprocess.run(
        [shutil.which("wineserver") or "wineserver", "-k"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def _windows_path(path: Path) -> str:
    """The path as Wine's drive Z: (the Unix root) names it."""
    return "Z:" + str(path.resolve()).replace("/", "\\")


def _harness_args(fmu: Path, version: int) -> tuple[list[str], list[str]]:
    """Command-line arguments of the harness for the gusty hover, and the outputs' names."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    token = md.guid if version == 2 else md.instantiationToken
    args = [token, repr(HOVER_STEP), str(HOVER_STEPS)]
    params = dict(HOVER_PARAMETERS, **(PLANAR_PARAMETERS if "x" in vr else {}))
    for name, value in params.items():
        args += ["p", str(vr[name]), repr(value)]
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    for name, schedule in SCHEDULES:
        if name in inputs:
            for t, u in schedule:
                args += ["u", str(vr[name]), repr(t), repr(u)]
    outputs = [n for n in ("z", "vz", "x", "vx", "thrust_effective") if n in vr]
    for name in outputs:
        args += ["y", str(vr[name])]
    return args, outputs


def _trajectory(stdout: str, n_outputs: int) -> np.ndarray:
    rows = np.array([[float(x) for x in line.split()] for line in stdout.splitlines() if line.strip()])
    assert rows.shape == (HOVER_STEPS + 1, n_outputs + 1)
    return rows


def _fmpy_trajectory(fmu: Path, unzipdir: Path, version: int, outputs: list[str]):
    """The same run driven by FMPy (ctypes) through the same Linux binary."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(fmu))
    extract(str(fmu), str(unzipdir))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    params = dict(HOVER_PARAMETERS, **(PLANAR_PARAMETERS if "x" in vr else {}))
    names = {v.name for v in md.modelVariables if v.causality == "input"}
    inputs = [(n, s) for n, s in SCHEDULES if n in names]
    slave = (FMU2Slave if version == 2 else FMU3Slave)(
        guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy"
    )
    get, set_ = (slave.getReal, slave.setReal) if version == 2 else (slave.getFloat64, slave.setFloat64)
    rows = []
    try:
        slave.instantiate()
        if version == 2:
            slave.setupExperiment(startTime=0.0, stopTime=HOVER_STEP * HOVER_STEPS)
        set_([vr[n] for n in params], list(params.values()))
        if version == 2:
            slave.enterInitializationMode()
        else:
            slave.enterInitializationMode(stopTime=HOVER_STEP * HOVER_STEPS)
        for k in range(HOVER_STEPS + 1):
            t = k * HOVER_STEP
            for name, schedule in inputs:
                for t_change, u in schedule:
                    if t_change <= t and (k == 0 or t_change > (k - 1) * HOVER_STEP):
                        set_([vr[name]], [u])
            if k == 0:
                slave.exitInitializationMode()
            rows.append([t, *get([vr[n] for n in outputs])])
            if k < HOVER_STEPS:
                slave.doStep(t, HOVER_STEP)
        slave.terminate()
    finally:
        slave.freeInstance()
    return np.array(rows)


@pytest.mark.parametrize("model, version", COMMITTED)
def test_windows_binary_under_wine_matches_the_linux_binary(tmp_path, harness, wine, model, version):
    fmu = default_fmu_path(model, version)
    so = _read_binary(fmu, f"binaries/{LINUX[version]}/{model}.so", tmp_path / f"{model}.so")
    dll = _read_binary(fmu, f"binaries/{WINDOWS[version]}/{model}.dll", tmp_path / f"{model}.dll")
    args, outputs = _harness_args(fmu, version)
    native, exe = harness

    linux = subprocess.run([str(native), str(so), str(version), *args], capture_output=True, text=True, timeout=60)
    assert linux.returncode == 0, linux.stderr
    reference = _trajectory(linux.stdout, len(outputs))

    # the harness drives the binary as an independent importer does: FMPy agrees exactly
    fmpy_rows = _fmpy_trajectory(fmu, tmp_path / "fmpy", version, outputs)
    np.testing.assert_array_equal(fmpy_rows, reference)

    t0 = time.perf_counter()
    windows = wine(exe, _windows_path(dll), version, *args)
    elapsed = time.perf_counter() - t0
    assert windows.returncode == 0, windows.stderr
    trajectory = _trajectory(windows.stdout, len(outputs))

    z = outputs.index("z") + 1
    assert reference[:, z].min() > 5.0 and reference[:, z].max() < 15.0  # a hover, not a fall
    assert np.ptp(reference[:, z]) > 0.5  # ... moved by the gusts and the thrust steps
    np.testing.assert_array_equal(trajectory[:, 0], reference[:, 0])
    diff = np.abs(trajectory[:, 1:] - reference[:, 1:]).max(axis=0)
    print(
        f"{model} FMI {version}: Wine vs Linux, max |difference| "
        + ", ".join(f"{n} {d:.3g}" for n, d in zip(outputs, diff, strict=True))
        + f"; wine run {elapsed:.2f} s"
    )
    np.testing.assert_allclose(trajectory[:, 1:], reference[:, 1:], rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- pyco build
def test_build_with_windows_binaries_is_byte_identical(tmp_path):
    _tool(MINGW, "gcc-mingw-w64-x86-64")
    runs = []
    for name in ("a", "deeper/b"):  # different paths: nothing of the build folder leaks in
        t0 = time.perf_counter()
        built = build_fmus(MODELICA, tmp_path / name, ["VerticalQuadrotor"], windows=True)
        runs.append((built, time.perf_counter() - t0))
    (first, t_first), (second, t_second) = runs
    print(f"pyco build of VerticalQuadrotor (FMI 2 + 3) with Windows binaries: {t_first:.2f} s, {t_second:.2f} s")
    assert [b.platforms for b in first] == [(LINUX[b.fmi_version], WINDOWS[b.fmi_version]) for b in first]
    assert len(first) == 2
    for a, b in zip(first, second, strict=True):
        assert a.path.read_bytes() == b.path.read_bytes(), f"{a.path.name} differs between builds"


def _path_without_mingw(tmp_path: Path) -> str:
    """A PATH with the native compiler and binutils but no MinGW-w64."""
    from pyco.export.compiler import find_compiler

    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name in ("cc", "as", "ld"):
        real = find_compiler()[0] if name == "cc" else shutil.which(name)
        assert real, name
        (bin_dir / name).symlink_to(real)
    return str(bin_dir)


def test_build_without_cross_compiler_skips_windows_in_one_line(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", _path_without_mingw(tmp_path))
    monkeypatch.delenv("PYCO_MINGW_CC", raising=False)
    monkeypatch.delenv("CC", raising=False)
    lines = []
    t0 = time.perf_counter()
    built = build_fmus(MODELICA, tmp_path / "out", ["VerticalQuadrotor"], progress=lines.append)
    print(f"pyco build of VerticalQuadrotor (FMI 2 + 3) without Windows binaries: {time.perf_counter() - t0:.2f} s")
    skipped = [line for line in lines if "skipped" in line]
    assert skipped == [
        "skipped the Windows binaries (win64, x86_64-windows): no MinGW-w64 "
        "cross compiler (x86_64-w64-mingw32-gcc not on PATH; install "
        "gcc-mingw-w64-x86-64 or set $PYCO_MINGW_CC)"
    ]
    assert [b.platforms for b in built] == [("linux64",), ("x86_64-linux",)]
    with zipfile.ZipFile(built[0].path) as zf:
        assert not [n for n in zf.namelist() if n.endswith(".dll")]
    with pytest.raises(
        BuildError,
        match=r"^cannot build the Windows binaries \(win64, "
        r"x86_64-windows\): no MinGW-w64 cross compiler",
    ):
        build_fmus(MODELICA, tmp_path / "required", ["VerticalQuadrotor"], windows=True)
    assert not (tmp_path / "required").exists()


@pytest.mark.parametrize(
    "value, message",
    [
        (
            "/nonexistent/x86_64-w64-mingw32-gcc",
            r"MinGW-w64 cross compiler '/nonexistent/x86_64-w64-mingw32-gcc' \(from \$PYCO_MINGW_CC\) "
            r"not found",
        ),
        ("false", r"MinGW-w64 cross compiler 'false' \(from \$PYCO_MINGW_CC\) does not run"),
        (
            "gcc",
            r"compiler 'gcc' \(from \$PYCO_MINGW_CC\) targets x86_64-\S*linux-gnu, not "
            r"x86_64 Windows",
        ),
    ],
)
def test_broken_cross_compiler_is_a_one_line_error(tmp_path, value, message, pyco_here):
    if value in ("false", "gcc") and not shutil.which(value):
        pytest.fail(f"{value} not on PATH", pytrace=False)
    out = tmp_path / "out"
    proc = pyco_here("build", "--modelica", MODELICA, "--out", out, cwd=REPO, env=dict(os.environ, PYCO_MINGW_CC=value))
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pyco: error: "), proc.stderr
    assert re.search(message, lines[0]), lines[0]
    assert not out.exists()


def test_no_windows_flag_skips_the_cross_compiler(tmp_path, pyco_here):
    """--no-windows builds only the native binaries, even with a broken $PYCO_MINGW_CC."""
    out = tmp_path / "out"
    proc = pyco_here(
        "build",
        "--modelica",
        MODELICA,
        "--out",
        out,
        "--no-windows",
        "PlanarQuadrotor",
        cwd=REPO,
        env=dict(os.environ, PYCO_MINGW_CC="/nonexistent/cc"),
    )
    assert proc.returncode == 0, proc.stderr
    assert f"wrote {out / 'fmi2' / 'PlanarQuadrotor.fmu'} (linux64)" in proc.stdout
    assert "skipped" not in proc.stdout


# --------------------------------------------------------------------------- part FMUs
#: the discrete parts (fmus/parts, FMI 2 Co-Simulation)
PART_MODELS = list(PARTS)
#: a part's run in the harness: 3 s at a base step of 10 ms, the part's period 30 ms
PART_STEP, PART_STEPS = 0.01, 300


def _part_harness_args(fmu: Path):
    """Harness arguments for a part: its period, the observer's noise, piecewise-constant inputs
    (deterministic, positive: the observer divides by z); every output printed."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables if v.type == "Real"}
    args = [md.guid, repr(PART_STEP), str(PART_STEPS), "p", str(vr["period"]), "0.03"]
    if "noise_std" in vr:  # the noise generator under both platforms' libm (exp, log1p)
        args += ["p", str(vr["noise_std"]), "0.5", "p", str(vr["seed"]), "12345"]
    if "epsilon" in vr:  # the supervisor's hover converges at once: it lands (ramps theta_ref)
        args += ["p", str(vr["epsilon"]), "100", "p", str(vr["ramp_time"]), "1"]
    rng = np.random.default_rng(15)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    for name in inputs:
        lo, hi = (-2.0, -0.2) if name == "theta_ref" else (0.2, 2.0)  # a descent: c^2 > 0
        for t in (0.0, 0.4, 1.1, 1.9, 2.5):
            args += ["u", str(vr[name]), repr(t), repr(float(rng.uniform(lo, hi)))]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    for name in outputs:
        args += ["y", str(vr[name])]
    return args, outputs


@pytest.mark.parametrize("model", PART_MODELS)
def test_part_linux_binary_needs_no_new_glibc_and_exports_only_fmi(tmp_path, model):
    objdump = _tool("objdump", "binutils")
    so = _read_binary(part_fmu_path(model), f"binaries/linux64/{model}.so", tmp_path / f"{model}.so")
    out = subprocess.run([objdump, "-T", str(so)], capture_output=True, text=True, check=True).stdout
    too_new = {s: v for s, v in _glibc_versions(out).items() if v[:2] > MAX_GLIBC}
    assert not too_new, f"{so.name} needs symbols newer than GLIBC_2.17: {too_new}"
    defined = [
        line.split()[-1] for line in out.splitlines() if re.match(r"[0-9a-f]+ g\s+DF ", line) and "*UND*" not in line
    ]
    assert len(defined) > 40 and all(n.startswith("fmi2") for n in defined), defined


@pytest.mark.parametrize("model", PART_MODELS)
def test_part_windows_dll_exports_only_fmi_and_imports_only_the_system(tmp_path, model):
    objdump = _tool("x86_64-w64-mingw32-objdump", "binutils-mingw-w64-x86-64")
    dll = _read_binary(part_fmu_path(model), f"binaries/win64/{model}.dll", tmp_path / f"{model}.dll")
    out = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
    exports = _dll_exports(out)
    assert len(exports) > 40 and all(n.startswith("fmi2") for n in exports), exports
    assert sorted(re.findall(r"DLL Name: (\S+)", out)) == ["KERNEL32.dll", "msvcrt.dll"]
    assert re.search(r"Time/Date\s+Thu Jan  1 00:00:00 1970", out)


@pytest.mark.parametrize("model", PART_MODELS)
def test_part_windows_binary_under_wine_matches_the_linux_binary(tmp_path, harness, wine, model):
    fmu = part_fmu_path(model)
    so = _read_binary(fmu, f"binaries/linux64/{model}.so", tmp_path / f"{model}.so")
    dll = _read_binary(fmu, f"binaries/win64/{model}.dll", tmp_path / f"{model}.dll")
    args, outputs = _part_harness_args(fmu)
    native, exe = harness
    linux = subprocess.run([str(native), str(so), "2", *args], capture_output=True, text=True, timeout=60)
    assert linux.returncode == 0, linux.stderr
    rows = np.array([[float(x) for x in line.split()] for line in linux.stdout.splitlines() if line.strip()])
    assert rows.shape == (PART_STEPS + 1, len(outputs) + 1)
    assert np.ptp(rows[:, 1:], axis=0).max() > 0  # the part computed something
    windows = wine(exe, _windows_path(dll), "2", *args)
    assert windows.returncode == 0, windows.stderr
    wrows = np.array([[float(x) for x in line.split()] for line in windows.stdout.splitlines() if line.strip()])
    diff = np.abs(wrows - rows).max()
    print(f"{model}: Wine vs Linux, max |difference| {diff:.3g}")
    np.testing.assert_allclose(wrows, rows, rtol=0, atol=1e-12)
