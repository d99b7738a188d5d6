"""Packaging hook: the shipped FMUs and scenarios travel as package data.

The checkout keeps them at the top (``fmus/``, ``scenarios/``: the layout is fixed);
installed, they are the data packages ``pyco/fmus`` and ``pyco/scenarios``, where
:mod:`pyco.paths` looks first.  Everything else is configured in ``pyproject.toml``.
"""

from setuptools import find_namespace_packages, setup

setup(
    packages=find_namespace_packages(include=["pyco", "pyco.*"], exclude=["*.__pycache__"])
    + ["pyco.fmus", "pyco.scenarios"],
    package_dir={"pyco.fmus": "fmus", "pyco.scenarios": "scenarios"},
    package_data={
        "pyco.export": ["c/*.c", "c/*.h", "c/part/*.c", "c/part/*.h"],
        "pyco.reproduce": ["paper.toml"],
        "pyco.fmus": ["README.md", "fmi2/*.fmu", "fmi3/*.fmu", "parts/*.fmu"],
        "pyco.scenarios": ["*.toml", "paper/*.toml", "paper/variants/*.toml", "calibrations/*.json"],
    },
    include_package_data=False,
)
