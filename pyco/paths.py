"""Where pyco's own files live: the shipped FMUs and scenarios (one function each)."""
from __future__ import annotations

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


def shipped_fmus() -> list[Path]:
    """Every shipped FMU, FMI 2 first."""
    return [p for v in FMI_VERSIONS for p in sorted((fmu_dir() / f"fmi{v}").glob("*.fmu"))]


def scenario_dir() -> Path:
    """The folder of the shipped scenarios."""
    return _package_data("scenarios")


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
