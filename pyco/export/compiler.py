"""C compilers and target platforms: build an FMU's shared libraries from its sources.

``pyco build`` compiles every FMU for the platforms it can reach from here:

- the native platform with the system compiler (``$CC``, else cc, gcc or clang).  On
  x86_64 Linux with glibc, every file is compiled with a forced-include prelude
  (:data:`GLIBC_PRELUDE`) that binds the libm functions whose current symbol version
  is newer than glibc 2.17 (``pow``, ``exp``, ``log``, ... at ``GLIBC_2.29``) to their
  original ``GLIBC_2.2.5`` versions, so the binaries load on RHEL 7/8 and Ubuntu 18.04;
- Windows x86_64 (``win64`` / ``x86_64-windows``) with a MinGW-w64 cross compiler
  (``$PYCO_MINGW_CC``, else ``x86_64-w64-mingw32-gcc`` on PATH, Debian's
  ``gcc-mingw-w64-x86-64``), linked without a PE timestamp so that a rebuild is byte
  for byte the same, and depending only on ``KERNEL32.dll`` and ``msvcrt.dll``.

Only the FMI functions are exported: hidden visibility on ELF, and on Windows the
``__declspec(dllexport)`` of the FMI headers alone (CasADi's own export macro is
defined empty).
"""

from __future__ import annotations

import os
import platform
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from ..errors import BuildError

__all__ = [
    "Target",
    "find_compiler",
    "native_target",
    "windows_target",
    "platform_folder",
    "shared_library_suffix",
    "compile_binary",
    "compile_sources",
    "GLUE_FLAGS",
    "GENERATED_FLAGS",
    "PORTABLE_FLAGS",
    "GLIBC_PRELUDE",
    "MINGW_CC",
]

_CANDIDATES = ("cc", "gcc", "clang")

#: the MinGW-w64 cross compiler looked for on PATH when ``$PYCO_MINGW_CC`` is not set
MINGW_CC = "x86_64-w64-mingw32-gcc"

#: flags for the project's FMI glue: every warning is an error, only FMI functions exported
GLUE_FLAGS = ["-std=c99", "-O2", "-fvisibility=hidden", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]
#: flags for CasADi-generated code (it has unused parameters by design); CasADi marks its
#: functions ``__declspec(dllexport)`` on Windows unless CASADI_SYMBOL_EXPORT is defined
GENERATED_FLAGS = [
    "-std=c99",
    "-O2",
    "-fvisibility=hidden",
    "-Wall",
    "-Wno-unused-parameter",
    "-DCASADI_SYMBOL_EXPORT=",
]
#: flags for compiling an FMU's sources elsewhere (no -Werror: other compilers warn differently)
PORTABLE_FLAGS = ["-std=c99", "-O2", "-fvisibility=hidden", "-DCASADI_SYMBOL_EXPORT="]

#: forced-include prelude for x86_64 glibc: bind the libm symbols that glibc 2.27-2.29
#: re-versioned to the versions every glibc since 2.2.5 has (the newer ones only drop
#: the SVID error handling; the results are the same).  An unused .symver adds nothing.
GLIBC_PRELUDE = """\
/* pyco build: link against symbols that glibc 2.17 already has. */
#if defined(__linux__) && defined(__x86_64__)
#include <features.h>
#if defined(__GLIBC__)
__asm__(".symver pow,pow@GLIBC_2.2.5");
__asm__(".symver exp,exp@GLIBC_2.2.5");
__asm__(".symver log,log@GLIBC_2.2.5");
__asm__(".symver exp2,exp2@GLIBC_2.2.5");
__asm__(".symver log2,log2@GLIBC_2.2.5");
__asm__(".symver powf,powf@GLIBC_2.2.5");
__asm__(".symver expf,expf@GLIBC_2.2.5");
__asm__(".symver logf,logf@GLIBC_2.2.5");
__asm__(".symver exp2f,exp2f@GLIBC_2.2.5");
__asm__(".symver log2f,log2f@GLIBC_2.2.5");
#endif
#endif
"""


@dataclass(frozen=True)
class Target:
    """A platform that FMU binaries are compiled for, and the compiler that reaches it.

    Attributes
    ----------
    name
        Platform name for messages, e.g. ``"x86_64-linux"``.
    folders
        ``binaries/`` folder per FMI version, e.g. ``{2: "win64", 3: "x86_64-windows"}``.
    suffix
        Shared library suffix (``.so``, ``.dll``, ``.dylib``).
    compiler
        The compiler command.
    compile_flags, link_flags
        Extra flags for every file compiled and for the link.
    prelude
        C text force-included (``-include``) in every file, or empty.
    """

    name: str
    folders: dict
    suffix: str
    compiler: tuple
    compile_flags: tuple = ()
    link_flags: tuple = ()
    prelude: str = ""

    def binary(self, fmi_version: int, identifier: str) -> str:
        """Path of the binary inside the FMU, e.g. ``binaries/win64/Model.dll``."""
        return f"binaries/{self.folders[fmi_version]}/{identifier}{self.suffix}"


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
    raise BuildError(
        "no C compiler found: pyco build needs a C compiler (looked for "
        + ", ".join(_CANDIDATES)
        + " on PATH; install gcc or set $CC)"
    )


def platform_folder(fmi_version: int) -> str:
    """Name of the folder under ``binaries/`` for this platform (FMI 2 or 3 naming)."""
    import fmpy

    return fmpy.platform if fmi_version == 2 else fmpy.platform_tuple


def shared_library_suffix() -> str:
    import fmpy

    return fmpy.sharedLibraryExtension


def native_target(compiler: list[str] | None = None) -> Target:
    """This machine's platform, compiled with ``compiler`` (default :func:`find_compiler`)."""
    glibc = sys.platform.startswith("linux") and platform.machine().lower() in ("x86_64", "amd64")
    suffix = shared_library_suffix()
    return Target(
        name=platform_folder(3),
        folders={2: platform_folder(2), 3: platform_folder(3)},
        suffix=suffix,
        compiler=tuple(compiler or find_compiler()),
        compile_flags=() if suffix == ".dll" else ("-fPIC",),
        prelude=GLIBC_PRELUDE if glibc else "",
    )


def windows_target() -> Target | None:
    """Windows x86_64 through MinGW-w64, or None if no cross compiler is found.

    The compiler is ``$PYCO_MINGW_CC`` if set (a command, possibly with options), else
    ``x86_64-w64-mingw32-gcc`` on PATH.

    Raises
    ------
    BuildError
        If ``$PYCO_MINGW_CC`` names a program that does not exist, that does not run,
        or that does not compile for x86_64 Windows.
    """
    env = os.environ.get("PYCO_MINGW_CC", "").strip()
    origin = " (from $PYCO_MINGW_CC)" if env else ""
    if env:
        cmd = shlex.split(env)
        if not shutil.which(cmd[0]):
            raise BuildError(f"MinGW-w64 cross compiler {cmd[0]!r}{origin} not found")
    else:
        path = shutil.which(MINGW_CC)
        if not path:
            return None
        cmd = [path]
    try:
        proc = subprocess.run(cmd + ["-dumpmachine"], capture_output=True, text=True)
    except OSError as exc:
        raise BuildError(f"cannot run the MinGW-w64 cross compiler {cmd[0]!r}{origin}: {exc}") from None
    machine = proc.stdout.strip()
    if proc.returncode != 0 or not machine:
        raise BuildError(
            f"MinGW-w64 cross compiler {cmd[0]!r}{origin} does not run "
            f"('{shlex.join(cmd + ['-dumpmachine'])}' exited with "
            f"{proc.returncode})"
        )
    if not machine.startswith("x86_64") or not ("mingw" in machine or "windows" in machine):
        raise BuildError(
            f"compiler {cmd[0]!r}{origin} targets {machine}, not x86_64 Windows (expected e.g. x86_64-w64-mingw32)"
        )
    return Target(
        name="x86_64-windows",
        folders={2: "win64", 3: "x86_64-windows"},
        suffix=".dll",
        compiler=tuple(cmd),
        link_flags=("-static-libgcc", "-s", "-Wl,--no-insert-timestamp", "-Wl,--disable-auto-image-base"),
    )


def _run(cmd: list[str], cwd: Path, what: str) -> None:
    try:
        proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    except OSError as exc:
        raise BuildError(f"cannot run the C compiler {cmd[0]!r}: {exc}") from None
    if proc.returncode != 0:
        lines = (proc.stderr or proc.stdout).strip().splitlines()
        detail = " | ".join(lines[:6]) if lines else f"exit code {proc.returncode}"
        raise BuildError(f"C compiler failed on {what}: {detail}")


def compile_sources(
    target: Target | list[str], sources: Path, c_files: list[str], output: Path, strict: bool = True
) -> Path:
    """Compile ``c_files`` (in ``sources``) for ``target`` into the shared library ``output``.

    With ``strict`` the glue is compiled with :data:`GLUE_FLAGS` and the
    CasADi-generated files (``*_equations.c``) with :data:`GENERATED_FLAGS`;
    otherwise everything with :data:`PORTABLE_FLAGS`.  A plain compiler command
    (a list of strings) stands for the native target compiled with it.
    """
    if not isinstance(target, Target):
        target = native_target(list(target))
    output.parent.mkdir(parents=True, exist_ok=True)
    generated = [f for f in c_files if f.endswith("_equations.c")]
    glue = [f for f in c_files if f not in generated]
    objdir = output.parent / f".obj-{output.stem}"
    objdir.mkdir(exist_ok=True)
    compiler = list(target.compiler)
    extra = list(target.compile_flags)
    if target.prelude:
        prelude = objdir / "pyco_prelude.h"
        prelude.write_text(target.prelude)
        extra += ["-include", str(prelude)]
    objects = []
    try:
        for files, flags in (
            (glue, GLUE_FLAGS if strict else PORTABLE_FLAGS),
            (generated, GENERATED_FLAGS if strict else PORTABLE_FLAGS),
        ):
            if not files:
                continue
            _run(
                compiler + ["-c", *flags, *extra, "-I", str(sources)] + [str(sources / f) for f in files],
                objdir,
                f"{', '.join(files)} for {target.name}",
            )
            objects += [str(objdir / (Path(f).stem + ".o")) for f in files]
        _run(
            compiler + ["-shared", "-o", str(output), *objects, *target.link_flags, "-lm"],
            objdir,
            f"linking {output.name} for {target.name}",
        )
    finally:
        shutil.rmtree(objdir, ignore_errors=True)
    return output


def compile_binary(unzipdir: str | Path, compiler: list[str] | None = None, strict: bool = False) -> Path:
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
    target = native_target(compiler)
    output = unzipdir / target.binary(version, config.modelIdentifier)
    return compile_sources(target, unzipdir / "sources", files, output, strict=strict)
