"""The system C compiler: find it and build an FMU's shared library from its sources."""
from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path

from ..errors import BuildError

__all__ = ["find_compiler", "platform_folder", "shared_library_suffix", "compile_binary",
           "compile_sources", "GLUE_FLAGS", "GENERATED_FLAGS"]

_CANDIDATES = ("cc", "gcc", "clang")

#: flags for the project's FMI glue: every warning is an error, only FMI functions exported
GLUE_FLAGS = ["-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra",
              "-Wpedantic", "-Werror"]
#: flags for CasADi-generated code (it has unused parameters by design)
GENERATED_FLAGS = ["-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall",
                   "-Wno-unused-parameter"]
#: flags for compiling an FMU's sources elsewhere (no -Werror: other compilers warn differently)
PORTABLE_FLAGS = ["-std=c99", "-O2", "-fPIC", "-fvisibility=hidden"]


def find_compiler() -> list[str]:
    """The C compiler command: ``$CC`` if set, else the first of cc, gcc, clang on PATH.

    Raises
    ------
    BuildError
        If ``$CC`` names a program that does not exist, or no compiler is found.
    """
    cc = os.environ.get("CC", "").strip()
    if cc:
        cmd = shlex.split(cc)
        if not shutil.which(cmd[0]):
            raise BuildError(f"C compiler {cmd[0]!r} (from $CC) not found")
        return cmd
    for name in _CANDIDATES:
        path = shutil.which(name)
        if path:
            return [path]
    raise BuildError("no C compiler found: pyco build needs a C compiler (looked for "
                     + ", ".join(_CANDIDATES) + " on PATH; install gcc or set $CC)")


def platform_folder(fmi_version: int) -> str:
    """Name of the folder under ``binaries/`` for this platform (FMI 2 or 3 naming)."""
    import fmpy

    return fmpy.platform if fmi_version == 2 else fmpy.platform_tuple


def shared_library_suffix() -> str:
    import fmpy

    return fmpy.sharedLibraryExtension


def _run(cmd: list[str], cwd: Path, what: str) -> None:
    try:
        proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    except OSError as exc:
        raise BuildError(f"cannot run the C compiler {cmd[0]!r}: {exc}") from None
    if proc.returncode != 0:
        lines = (proc.stderr or proc.stdout).strip().splitlines()
        detail = " | ".join(lines[:6]) if lines else f"exit code {proc.returncode}"
        raise BuildError(f"C compiler failed on {what}: {detail}")


def compile_sources(compiler: list[str], sources: Path, c_files: list[str], output: Path,
                    strict: bool = True) -> Path:
    """Compile ``c_files`` (in ``sources``) into the shared library ``output``.

    With ``strict`` the glue is compiled with :data:`GLUE_FLAGS` and the
    CasADi-generated files (``*_equations.c``) with :data:`GENERATED_FLAGS`;
    otherwise everything with :data:`PORTABLE_FLAGS`.
    """
    output.parent.mkdir(parents=True, exist_ok=True)
    generated = [f for f in c_files if f.endswith("_equations.c")]
    glue = [f for f in c_files if f not in generated]
    objdir = output.parent / f".obj-{output.stem}"
    objdir.mkdir(exist_ok=True)
    objects = []
    try:
        for files, flags in ((glue, GLUE_FLAGS if strict else PORTABLE_FLAGS),
                             (generated, GENERATED_FLAGS if strict else PORTABLE_FLAGS)):
            if not files:
                continue
            _run(compiler + ["-c", *flags, "-I", str(sources)]
                 + [str(sources / f) for f in files], objdir, ", ".join(files))
            objects += [str(objdir / (Path(f).stem + ".o")) for f in files]
        _run(compiler + ["-shared", "-o", str(output), *objects, "-lm"], objdir,
             f"linking {output.name}")
    finally:
        shutil.rmtree(objdir, ignore_errors=True)
    return output


def compile_binary(unzipdir: str | Path, compiler: list[str] | None = None,
                   strict: bool = False) -> Path:
    """Build the platform binary of an extracted source-code FMU in place.

    Reads the source files from the model description (FMI 2 ``<SourceFiles>``)
    or ``sources/buildDescription.xml`` (FMI 3) and writes
    ``binaries/<platform>/<modelIdentifier><ext>``.
    """
    from fmpy import read_model_description

    unzipdir = Path(unzipdir)
    md = read_model_description(str(unzipdir))
    if not md.buildConfigurations:
        raise BuildError(f"{unzipdir}: the FMU lists no source files")
    config = md.buildConfigurations[0]
    files = [f for s in config.sourceFileSets for f in s.sourceFiles]
    version = 2 if md.fmiVersion.startswith("2") else 3
    output = unzipdir / "binaries" / platform_folder(version) / (
        config.modelIdentifier + shared_library_suffix())
    return compile_sources(compiler or find_compiler(), unzipdir / "sources", files, output,
                           strict=strict)
