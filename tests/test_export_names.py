"""Source FMUs by the standard's rules, and only safe names reach C and XML.

- The Vertical and Planar source FMUs (FMI 2 and FMI 3) compile and link into
  one program, each with its own FMI function prefix, and both run there.
- A build from ``sources/`` with default flags (no ``-fvisibility``) exports
  only the FMI functions.
- Hostile Modelica names, descriptions and units (comment terminators,
  ``#include`` of a local file, an injected constructor, quotes, newlines,
  non-ASCII) either stop ``pyco build`` with a one-line error naming the file
  and line, or reach the FMU only escaped: the constructor never runs and
  the local file's content appears nowhere.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

import pyco
from pyco.export import default_fmu_path

REPO = Path(pyco.__file__).resolve().parent.parent
CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None, reason="needs a C compiler")


def _sources(model, version, dst):
    with zipfile.ZipFile(default_fmu_path(model, version)) as zf:
        zf.extractall(dst)
    md = read_model_description(str(dst))
    files = [f for s in md.buildConfigurations[0].sourceFileSets for f in s.sourceFiles]
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    token = md.guid if version == 2 else md.instantiationToken
    return files, vrs, token


_MAIN2 = r"""
#include <stdio.h>
#include <stdlib.h>
#include "fmi2FunctionTypes.h"
#define DECLARE(P) \
  extern fmi2InstantiateTYPE P##fmi2Instantiate; extern fmi2SetupExperimentTYPE P##fmi2SetupExperiment; \
  extern fmi2EnterInitializationModeTYPE P##fmi2EnterInitializationMode; \
  extern fmi2ExitInitializationModeTYPE P##fmi2ExitInitializationMode; \
  extern fmi2SetRealTYPE P##fmi2SetReal; extern fmi2GetRealTYPE P##fmi2GetReal; \
  extern fmi2DoStepTYPE P##fmi2DoStep; extern fmi2FreeInstanceTYPE P##fmi2FreeInstance;
DECLARE(VerticalQuadrotor_)
DECLARE(PlanarQuadrotor_)
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                   fmi2String m, ...) { (void)e; (void)c; fprintf(stderr, "%s %d %s\n", n, s, m); }
#define RUN(P, TOKEN, NSET, NGET) do { \
  fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL}; \
  fmi2ValueReference *vr = P##vr, *out = P##out; fmi2Real *val = P##val, res[8]; int k; \
  fmi2Component c = P##fmi2Instantiate(#P, fmi2CoSimulation, TOKEN, "", &cb, 0, 0); \
  if (!c || P##fmi2SetupExperiment(c, 0, 0, 0, 0, 0) || P##fmi2SetReal(c, vr, NSET, val) \
      || P##fmi2EnterInitializationMode(c) || P##fmi2ExitInitializationMode(c)) return 1; \
  for (k = 0; k < 100; k++) if (P##fmi2DoStep(c, k * 0.01, 0.01, 1)) return 2; \
  if (P##fmi2GetReal(c, out, NGET, res)) return 3; \
  printf(#P); for (k = 0; k < NGET; k++) printf(" %.12f", res[k]); printf("\n"); \
  P##fmi2FreeInstance(c); } while (0)
"""

_MAIN3 = r"""
#include <stdio.h>
#include "fmi3FunctionTypes.h"
#define DECLARE(P) \
  extern fmi3InstantiateCoSimulationTYPE P##fmi3InstantiateCoSimulation; \
  extern fmi3EnterInitializationModeTYPE P##fmi3EnterInitializationMode; \
  extern fmi3ExitInitializationModeTYPE P##fmi3ExitInitializationMode; \
  extern fmi3SetFloat64TYPE P##fmi3SetFloat64; extern fmi3GetFloat64TYPE P##fmi3GetFloat64; \
  extern fmi3DoStepTYPE P##fmi3DoStep; extern fmi3FreeInstanceTYPE P##fmi3FreeInstance;
DECLARE(VerticalQuadrotor_)
DECLARE(PlanarQuadrotor_)
static void logger(fmi3InstanceEnvironment e, fmi3Status s, fmi3String c, fmi3String m) {
  (void)e; (void)c; fprintf(stderr, "%d %s\n", s, m); }
#define RUN(P, TOKEN, NSET, NGET) do { \
  fmi3ValueReference *vr = P##vr, *out = P##out; fmi3Float64 *val = P##val, res[8]; int k; \
  fmi3Boolean a, b, d; fmi3Float64 last; \
  fmi3Instance c = P##fmi3InstantiateCoSimulation(#P, TOKEN, NULL, 0, 0, 0, 0, NULL, 0, NULL, \
                                                  logger, NULL); \
  if (!c || P##fmi3SetFloat64(c, vr, NSET, val, NSET) \
      || P##fmi3EnterInitializationMode(c, 0, 0, 0, 0, 0) || P##fmi3ExitInitializationMode(c)) \
    return 1; \
  for (k = 0; k < 100; k++) if (P##fmi3DoStep(c, k * 0.01, 0.01, 1, &a, &b, &d, &last)) return 2; \
  if (P##fmi3GetFloat64(c, out, NGET, res, NGET)) return 3; \
  printf(#P); for (k = 0; k < NGET; k++) printf(" %.12f", res[k]); printf("\n"); \
  P##fmi3FreeInstance(c); } while (0)
"""


def _brace(values):
    return "{" + ", ".join(str(v) for v in values) + "}"


@pytest.mark.parametrize("version", [2, 3])
def test_vertical_and_planar_sources_link_into_one_program(tmp_path, version):
    """Vacuum (rho = 0), no losses, constant thrust for 1 s: z = z0 + (u/m - g)/2, x = F/(2 m)."""
    objects, runs, arrays = [], [], []
    setups = {
        "VerticalQuadrotor": ({"rho": 0.0, "thrust": 11.81}, ["z", "vz"]),
        "PlanarQuadrotor": ({"rho": 0.0, "thrust": 9.81, "thrust_x": 1.0}, ["z", "x"]),
    }
    for model, (values, outputs) in setups.items():
        src = tmp_path / model
        files, vrs, token = _sources(model, version, src)
        for f in files:
            obj = tmp_path / f"{model}_{Path(f).stem}.o"
            subprocess.run(
                [
                    CC,
                    "-c",
                    "-std=c99",
                    "-O2",
                    "-Wall",
                    "-Wextra",
                    "-Werror",
                    "-Wno-unused-parameter",
                    "-Wno-unused-function",
                    f"-DFMI{version}_FUNCTION_PREFIX={model}_",
                    "-I",
                    str(src / "sources"),
                    str(src / "sources" / f),
                    "-o",
                    str(obj),
                ],
                check=True,
            )
            objects.append(str(obj))
        t = "fmi2" if version == 2 else "fmi3"
        real = "fmi2Real" if version == 2 else "fmi3Float64"
        arrays.append(
            f"static {t}ValueReference {model}_vr[] = {_brace([vrs[k] for k in values])},"
            f" {model}_out[] = {_brace([vrs[k] for k in outputs])};\n"
            f"static {real} {model}_val[] = {_brace(values.values())};"
        )
        runs.append(f'RUN({model}_, "{token}", {len(values)}, {len(outputs)});')
    main = tmp_path / "main.c"
    main.write_text(
        (_MAIN2 if version == 2 else _MAIN3)
        + "\n".join(arrays)
        + "\nint main(void) {\n  "
        + "\n  ".join(runs)
        + "\n  return 0;\n}\n"
    )
    exe = tmp_path / "both"
    proc = subprocess.run(
        [
            CC,
            "-std=c99",
            "-I",
            str(tmp_path / "VerticalQuadrotor" / "sources"),
            str(main),
            *objects,
            "-lm",
            "-o",
            str(exe),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr  # no "multiple definition"
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    got = {line.split()[0]: [float(x) for x in line.split()[1:]] for line in run.stdout.splitlines()}
    assert got["VerticalQuadrotor_"] == pytest.approx([10.0 + 1.0, 2.0], abs=1e-9)
    assert got["PlanarQuadrotor_"] == pytest.approx([10.0, 0.5], abs=1e-9)


@pytest.mark.parametrize("model", ["VerticalQuadrotor", "PlanarQuadrotor"])
@pytest.mark.parametrize("version", [2, 3])
def test_rebuild_with_default_flags_exports_only_fmi_functions(tmp_path, model, version):
    if not shutil.which("nm"):
        pytest.fail("binutils not installed (.ci/run installs it)", pytrace=False)
    files, _, _ = _sources(model, version, tmp_path)
    lib = tmp_path / "lib.so"
    subprocess.run(
        [
            CC,
            "-shared",
            "-fPIC",
            "-I",
            str(tmp_path / "sources"),
            *[str(tmp_path / "sources" / f) for f in files],
            "-lm",
            "-o",
            str(lib),
        ],
        check=True,
    )
    symbols = subprocess.run(
        ["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True, check=True
    ).stdout.split()[2::3]
    assert symbols and all(s.startswith(f"fmi{version}") for s in symbols), [
        s for s in symbols if not s.startswith(f"fmi{version}")
    ]


def test_standard_headers_are_unmodified():
    """The fmi2 headers honour FMI2_FUNCTION_PREFIX as the standard's do (FMPy ships a copy
    of fmi2Functions.h edited to ignore it; the FMI 3 headers are FMPy's as they are)."""
    import fmpy

    glue = REPO / "pyco" / "export" / "c"
    text = (glue / "fmi2Functions.h").read_text()
    assert "#define fmi2FullName(name) fmi2PasteB(FMI2_FUNCTION_PREFIX, name)" in text
    assert "has been changed" not in text
    shipped = Path(fmpy.__file__).parent / "c-code"
    for name in (
        "fmi2FunctionTypes.h",
        "fmi2TypesPlatform.h",
        "fmi3Functions.h",
        "fmi3FunctionTypes.h",
        "fmi3PlatformTypes.h",
    ):
        assert (glue / name).read_bytes() == (shipped / name).read_bytes(), name


# --------------------------------------------------------------------------- hostile names
SECRET = "pyco-secret-4f1c9e"
MARKER = "constructor-ran"

_BASE = """within P;
model {name} "{description}"
  parameter Real {param}(unit="{unit}") = 1 "{pdescription}";
  output Real x(start=1, fixed=true) "State";
equation
  der(x) = -{param}*x;
end {name};
"""


def _package(tmp_path, **fields):
    values = dict(name="M", description="A model", param="k", unit="1/s", pdescription="Rate")
    values.update(fields)
    root = tmp_path / "mo" / "P"
    root.mkdir(parents=True)
    (root / "package.mo").write_text('within ;\npackage P "test package"\nend P;\n')
    (root / "M.mo").write_text(_BASE.format(**values), encoding="utf-8")
    return tmp_path / "mo"


def _constructor(tmp_path):
    marker = tmp_path / MARKER
    return (
        f"__attribute__((constructor)) static void pwn(void) {{ "
        f'FILE *f = fopen(\\"{marker}\\", \\"w\\"); fclose(f); }}',
        marker,
    )


def _mo(text):
    """``text`` inside a Modelica string literal."""
    return text.replace("\\", "\\\\").replace('"', '\\"')


def _cases(tmp_path):
    secret = tmp_path / "secret"  # no "." in the path: a dot would split a quoted name
    secret.write_text(SECRET + "\n")
    code, marker = _constructor(tmp_path)
    q = "'"
    return (
        {
            "class name closing the config.h comment": dict(
                name=f"{q}*/ #include <stdio.h>\n{code} /*{q}".replace("\n", " ")
            ),
            "class name with #include": dict(name=f"{q}x */ #include <{secret}> /* {q}"),
            "parameter name with #include": dict(param=f"{q}k */ #include <{secret}> /* {q}"),
            "parameter name with a quote": dict(param=f'{q}k" #include "{secret}{q}'),
            "non-ASCII parameter name": dict(param=f"{q}h\u00f6he{q}"),
            "description with newlines and #include": dict(
                pdescription=_mo(f'Rate\n#include "{secret}"\n*/ {code} /*')
            ),
            "description closing a comment on one line": dict(
                pdescription=_mo(f'Rate */ #include "{secret}" {code} /*')
            ),
            "unit with quotes": dict(unit=_mo('1/s" onload="x')),
            "non-ASCII description": dict(pdescription="Rate of decay \u00e0 la Poincar\u00e9"),
        },
        secret,
        marker,
    )


def _build(pyco_here, tmp_path, package):
    out = tmp_path / "out"
    return pyco_here("build", "--modelica", package, "--out", out, cwd=tmp_path), out


@pytest.mark.parametrize(
    "case",
    [
        "class name closing the config.h comment",
        "class name with #include",
        "parameter name with #include",
        "parameter name with a quote",
        "non-ASCII parameter name",
        "description with newlines and #include",
        "description closing a comment on one line",
        "unit with quotes",
        "non-ASCII description",
    ],
)
def test_hostile_names_are_refused_or_escaped(tmp_path, case, pyco_here):
    cases, secret, marker = _cases(tmp_path)
    package = _package(tmp_path, **cases[case])
    proc, out = _build(pyco_here, tmp_path, package)
    assert "Traceback" not in proc.stderr, proc.stderr
    assert SECRET not in proc.stdout + proc.stderr
    if proc.returncode != 0:
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1, proc.stderr
        # refused by pymoca's parser (file:line:column) or by the export's checks (file:line)
        assert re.match(r"pyco: error: \S*M\.mo:\d+(:\d+)?: ", lines[0]), lines[0]
        assert not out.exists()
        return
    # built: the hostile text reached the FMU only escaped, nothing of it was compiled
    fmus = sorted(out.rglob("*.fmu"))
    assert fmus
    for fmu in fmus:
        with zipfile.ZipFile(fmu) as zf:
            for name in zf.namelist():
                data = zf.read(name)
                assert SECRET.encode() not in data, name
                if name.startswith("sources/"):  # the hostile text is in no C file
                    assert b"pwn(" not in data and str(secret).encode() not in data, name
            md = zf.read("modelDescription.xml").decode("utf-8")
        load = subprocess.run(  # in its own process: whatever the FMU's code does cannot touch the tests
            [sys.executable, "-c", ("import fmpy,sys; fmpy.simulate_fmu(sys.argv[1], stop_time=0.1)"), str(fmu)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert load.returncode == 0, load.stderr[-2000:]
        assert not marker.exists()
        if case == "non-ASCII description":
            assert "Rate of decay \u00e0 la Poincar\u00e9" in md


@pytest.mark.parametrize(
    "case, expected",
    [
        ("class name closing the config.h comment", "class name"),
        ("class name with #include", "class name"),
        ("parameter name with #include", "variable name"),
        ("description with newlines and #include", "description of k"),
        ("unit with quotes", "unit of k"),
    ],
)
def test_refusals_name_what_and_where(tmp_path, case, expected, pyco_here):
    cases, _, _ = _cases(tmp_path)
    proc, _ = _build(pyco_here, tmp_path, _package(tmp_path, **cases[case]))
    assert proc.returncode != 0
    line = proc.stderr.strip()
    assert re.match(rf"pyco: error: \S*M\.mo:\d+: {expected} ", line), line
