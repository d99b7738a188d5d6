"""Where pyco's own files live: the shipped FMUs and scenarios (one function each).

Installed from a wheel or ``pip install .``, the FMUs and scenarios are the package
data ``pyco/fmus`` and ``pyco/scenarios`` (``setup.py`` maps the checkout's top-level
``fmus/`` and ``scenarios/`` there).  Run from a checkout (editable install or
``python -m pyco``), they are the checkout's own folders, so ``pyco build`` rewrites
``fmus/`` in place.
"""

from __future__ import annotations

import os
from pathlib import Path

FMI_VERSIONS = ("2", "3")


def _package_data(name: str) -> Path:
    """The folder of package data ``pyco.<name>`` (installed) or ``<checkout>/<name>`` (editable or source)."""
    here = Path(__file__).resolve().parent
    installed = here / name
    if installed.is_dir():
        return installed
    try:  # an editable install maps pyco.<name> to the checkout's folder
        import importlib.resources as resources

        found = Path(str(resources.files(f"pyco.{name}")))
        if found.is_dir():
            return found
    except (ModuleNotFoundError, TypeError):
        pass
    return here.parent / name


def fmu_dir() -> Path:
    """The folder with ``fmi2/`` and ``fmi3/`` of the shipped FMUs."""
    return _package_data("fmus")


def fmu_path(model: str, fmi_version: str | int = 2) -> Path:
    """The shipped FMU of ``model`` for FMI ``fmi_version`` (it may not exist)."""
    return fmu_dir() / f"fmi{fmi_version}" / f"{model}.fmu"


def part_fmu_dir() -> Path:
    """The folder of the shipped part FMUs (the discrete parts, FMI 2 Co-Simulation)."""
    return fmu_dir() / "parts"


def fmu_spec(spec: str | os.PathLike, fmi_version: str | int = 2) -> Path:
    """An FMU given as a file path or as the name of a shipped model (``VerticalQuadrotor``, ``fmi3/PlanarQuadrotor``).

    An existing file wins; otherwise a bare name (no ``.fmu``, no folder but ``fmi2/`` or
    ``fmi3/``) names a shipped FMU, of FMI ``fmi_version`` unless the name says which.  The
    result may not exist: the caller reports the path.

    >>> fmu_spec("VerticalQuadrotor").parent.name, fmu_spec("fmi3/VerticalQuadrotor").parent.name
    ('fmi2', 'fmi3')
    """
    from .safeio import is_file

    given = Path(spec)
    if is_file(given) or str(spec).endswith(".fmu"):
        return given
    parts = Path(str(spec)).parts
    if len(parts) == 2 and parts[0] in (f"fmi{v}" for v in FMI_VERSIONS):
        return fmu_path(parts[1], parts[0][3:])
    if len(parts) == 1:
        return fmu_path(parts[0], fmi_version)
    return given


def shipped_fmus() -> list[Path]:
    """Every shipped FMU: the plant's, FMI 2 first, then the parts'."""
    plants = [p for v in FMI_VERSIONS for p in sorted((fmu_dir() / f"fmi{v}").glob("*.fmu"))]
    return plants + sorted(part_fmu_dir().glob("*.fmu"))


def scenario_dir() -> Path:
    """The folder of the shipped scenarios."""
    return _package_data("scenarios")


def checkout() -> Path | None:
    """The source checkout this ``pyco`` runs from (``modelica/`` beside ``pyco/``), or None if installed."""
    root = Path(__file__).resolve().parent.parent
    return root if (root / "modelica").is_dir() and (root / "pyproject.toml").is_file() else None


def modelica_dir() -> Path | None:
    """The checkout's Modelica package folder (``pyco build``'s default), or None if installed."""
    root = checkout()
    return root / "modelica" if root is not None else None


def shipped_scenarios() -> list[str]:
    """The names of the shipped scenarios (``edge_landing``, ``paper/edge_landing``, ...), sorted."""
    base = scenario_dir()
    return sorted(p.relative_to(base).with_suffix("").as_posix() for p in base.rglob("*.toml"))


def scenario_path(spec: str | os.PathLike) -> Path:
    """A scenario given as a file path or as the name of a shipped scenario.

    An existing file wins; otherwise ``spec`` (with or without ``.toml``) names a
    file under :func:`scenario_dir`.  The result may not exist when neither does:
    the loader then reports the path as given.

    >>> scenario_path("edge_landing").name
    'edge_landing.toml'
    """
    from .safeio import is_file  # a name too long or not a folder on the way: not a file, no OSError

    given = Path(spec)
    if is_file(given):
        return given
    name = str(spec)
    if not name.startswith((".", "/", "~")) and ".." not in Path(name).parts:
        shipped = scenario_dir() / (name if name.endswith(".toml") else name + ".toml")
        if is_file(shipped):
            return shipped
    return given


def new_output_dir(name: str, base: str | Path = "results") -> Path:
    """A folder ``<base>/<name>-<timestamp>[-k]`` that did not exist, created now.

    Created with ``mkdir(exist_ok=False)``, so two runs started in the same second
    never share a folder.
    """
    import datetime

    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    root = Path(base)
    root.mkdir(parents=True, exist_ok=True)
    k = 1
    while True:
        out = root / (f"{name}-{stamp}" if k == 1 else f"{name}-{stamp}-{k}")
        try:
            out.mkdir()
            return out
        except FileExistsError:
            k += 1
