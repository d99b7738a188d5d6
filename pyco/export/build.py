"""``pyco build``: Modelica → CasADi → C → FMU (FMI 2.0 and 3.0, ME and CS).

Everything is built in a temporary folder; the FMUs are moved into the
output folder only when every requested model has been translated, compiled
and zipped, so a failed build leaves the output folder untouched.

Each FMU carries a binary for this platform and, when a MinGW-w64 cross
compiler is found (:func:`pyco.export.compiler.windows_target`), one for
Windows x86_64; without it the Windows binaries are skipped and reported in
one progress line (``windows=True`` makes them required).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import uuid
import zipfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from ..errors import BuildError

__all__ = ["FMI_VERSIONS", "BuiltFMU", "build_fmus", "fmu_content", "write_fmu"]

#: FMI versions ``pyco build`` exports
FMI_VERSIONS = (2, 3)

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # fixed: the archives are reproducible


@dataclass(frozen=True)
class BuiltFMU:
    """One FMU written by :func:`build_fmus`."""

    model: str
    fmi_version: int
    path: Path
    token: str
    #: the ``binaries/`` folders it carries, e.g. ``("linux64", "win64")``
    platforms: tuple = ()


def instantiation_token(description_template: str, sources: dict[str, bytes]) -> str:
    """Token (GUID) derived from the model description and the C sources."""
    h = hashlib.sha256()
    h.update(description_template.encode())
    for name in sorted(sources):
        h.update(name.encode() + b"\0" + sources[name] + b"\0")
    return "{" + str(uuid.UUID(bytes=h.digest()[:16])) + "}"


def _stage(model, fmi_version: int, root: Path) -> tuple[Path, list[str], str]:
    """Write sources and model description of one FMU into ``root``; return the token."""
    from .codegen import TOKEN_PLACEHOLDER, generate_sources
    from .description import build_description, model_description

    sources = root / "sources"
    files = generate_sources(model, fmi_version, sources)
    if fmi_version == 3:
        (sources / "buildDescription.xml").write_text(build_description(model, files))
    template = model_description(model, fmi_version, TOKEN_PLACEHOLDER, files)
    contents = {p.name: p.read_bytes() for p in sorted(sources.iterdir())}
    token = instantiation_token(template, contents)
    config = sources / "config.h"
    config.write_text(config.read_text().replace(TOKEN_PLACEHOLDER, token))
    (root / "modelDescription.xml").write_text(template.replace(TOKEN_PLACEHOLDER, token))
    return root, files, token


def write_fmu(root: Path, fmu: Path) -> Path:
    """Zip the extracted FMU ``root`` into ``fmu`` (deterministic order and dates)."""
    entries = sorted(p for p in root.rglob("*") if p.is_file())
    entries.sort(
        key=lambda p: (p.relative_to(root).as_posix() != "modelDescription.xml", p.relative_to(root).as_posix())
    )
    fmu.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zf:
        for p in entries:
            info = zipfile.ZipInfo(p.relative_to(root).as_posix(), date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if p.suffix in (".so", ".dylib", ".dll") else 0o644) << 16
            zf.writestr(info, p.read_bytes())
    return fmu


def fmu_content(fmu: str | Path) -> dict[str, bytes]:
    """Platform-independent content of an FMU: every entry except ``binaries/``."""
    with zipfile.ZipFile(fmu) as zf:
        return {n: zf.read(n) for n in zf.namelist() if not n.startswith("binaries/")}


def build_fmus(
    modelica_dir: str | Path = "modelica",
    out_dir: str | Path = "fmus",
    models: list[str] | None = None,
    fmi_versions=FMI_VERSIONS,
    progress=None,
    windows: bool | None = None,
) -> list[BuiltFMU]:
    """Export Modelica models as FMUs into ``out_dir/fmi2`` and ``out_dir/fmi3``.

    Parameters
    ----------
    modelica_dir
        Folder holding the Modelica package(s).
    out_dir
        Output folder; ``fmi{version}/{Model}.fmu`` are written below it.
    models
        Short names of exported models (e.g. ``VerticalQuadrotor``) or
        qualified class names; default: every exported model (the non-partial
        models directly inside a top-level package).
    fmi_versions
        FMI versions to export, 2 and/or 3.
    progress
        Optional callable receiving one line of text per FMU written (and one
        line naming the platforms skipped, if any).
    windows
        Windows x86_64 binaries: None (default) builds them if a MinGW-w64
        cross compiler is found and skips them otherwise; True requires
        them; False skips them.

    Raises
    ------
    BuildError
        Modelica error, unknown model, unsupported construct, missing or
        failing C compiler (or cross compiler, when required or named by
        ``$PYCO_MINGW_CC``).  Nothing is written to ``out_dir`` then.

    Example
    -------
    >>> built = build_fmus("modelica", "/tmp/fmus", ["VerticalQuadrotor"])  # doctest: +SKIP
    """
    try:
        import casadi  # noqa: F401
        import pymoca  # noqa: F401
    except ImportError as exc:
        raise BuildError(
            f"pyco build needs pymoca and CasADi ({exc.name} is missing): pip install 'pyco[export]'"
        ) from None
    from .compiler import MINGW_CC, compile_sources, native_target, windows_target
    from .modelica import load_library, translate

    for v in fmi_versions:
        if v not in FMI_VERSIONS:
            raise BuildError(f"unsupported FMI version {v!r} (supported: 2, 3)")
    targets = [native_target()]
    skipped = None
    if windows is not False:
        cross = windows_target()
        if cross is None:
            skipped = (
                f"skipped the Windows binaries (win64, x86_64-windows): no MinGW-w64 "
                f"cross compiler ({MINGW_CC} not on PATH; install gcc-mingw-w64-x86-64 "
                f"or set $PYCO_MINGW_CC)"
            )
            if windows:
                raise BuildError(skipped.replace("skipped the", "cannot build the"))
        elif cross.folders != targets[0].folders:  # not already the native platform
            targets.append(cross)
    lib = load_library(modelica_dir)
    names = [lib.resolve(n) for n in models] if models else lib.exported_models()
    if not names:
        raise BuildError(f"no exportable model in {modelica_dir}")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise BuildError(f"output {out_dir} exists and is not a folder")
    with tempfile.TemporaryDirectory(prefix="pyco-build-") as tmp_name:
        tmp = Path(tmp_name)
        staged = []
        for full in dict.fromkeys(names):
            model = translate(lib, full)
            for v in fmi_versions:
                root, files, token = _stage(model, v, tmp / f"fmi{v}" / model.name)
                staged.append((model, v, root, files, token))
        jobs = [(target, item) for item in staged for target in targets]

        def compile_one(job):
            target, (model, v, root, files, _) = job
            compile_sources(
                target,
                root / "sources",
                [f for f in files if f.endswith(".c")],
                root / target.binary(v, model.name),
                strict=True,
            )

        with ThreadPoolExecutor(max_workers=max(1, min(len(jobs), os.cpu_count() or 1))) as ex:
            list(ex.map(compile_one, jobs))
        built = []
        for model, v, root, _, token in staged:
            fmu = write_fmu(root, tmp / "out" / f"fmi{v}" / f"{model.name}.fmu")
            built.append((model.name, v, fmu, token))
        if skipped and progress:
            progress(skipped)
        results = []
        for name, v, fmu, token in built:  # every FMU is complete: publish them
            target = out_dir / f"fmi{v}" / f"{name}.fmu"
            target.parent.mkdir(parents=True, exist_ok=True)
            partial = target.with_name(f".{target.name}.partial")
            partial.write_bytes(fmu.read_bytes())
            os.replace(partial, target)
            platforms = tuple(t.folders[v] for t in targets)
            results.append(BuiltFMU(name, v, target, token, platforms))
            if progress:
                progress(f"wrote {target} ({', '.join(platforms)})")
    return results
