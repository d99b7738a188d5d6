"""FMU export: the Modelica plant (``modelica/``) as FMI 2.0 and 3.0 FMUs (``fmus/``).

``pyco build`` runs :func:`pyco.export.build.build_fmus`: pymoca flattens the
Modelica model, :mod:`pyco.export.modelica` solves it into an explicit ODE,
CasADi generates its C code, and the project's FMI glue (``pyco/export/c``)
wraps it for Model Exchange and Co-Simulation.  This module stays import-light
(no pymoca or CasADi): other parts of pyco only need :func:`default_fmu_path`.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["EXPORTED_MODELS", "default_fmu_path", "repo_root"]

#: models exported by ``pyco build`` by default (the FMUs' public names)
EXPORTED_MODELS = ("VerticalQuadrotor", "PlanarQuadrotor", "VelocityQuadrotor")


def repo_root() -> Path:
    """The folder holding the ``pyco`` package (and ``modelica/``, ``fmus/``)."""
    return Path(__file__).resolve().parent.parent.parent


def default_fmu_path(model: str, fmi_version: int = 2, root=None) -> Path:
    """Path of the FMU exported for ``model``: ``<root>/fmus/fmi{v}/{model}.fmu``.

    Parameters
    ----------
    model
        Model name, e.g. ``"VerticalQuadrotor"``.
    fmi_version
        2 or 3.
    root
        Folder holding ``fmus/``; default: the repository root (the parent
        of the ``pyco`` package folder).  The file may not exist yet.

    Example
    -------
    >>> default_fmu_path("VerticalQuadrotor", 3).parts[-3:]
    ('fmus', 'fmi3', 'VerticalQuadrotor.fmu')
    """
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version must be 2 or 3, not {fmi_version!r}")
    base = Path(root) if root is not None else repo_root()
    return base / "fmus" / f"fmi{fmi_version}" / f"{model}.fmu"
