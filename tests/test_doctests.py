"""The examples in the docstrings run (every module of pyco that has one)."""

import doctest
import importlib
import pkgutil

import pytest

import pyco


def _modules_with_examples():
    for info in pkgutil.walk_packages(pyco.__path__, "pyco."):
        spec = importlib.util.find_spec(info.name)
        if spec and spec.origin and spec.origin.endswith(".py"):
            with open(spec.origin, encoding="utf-8") as f:
                if ">>> " in f.read():
                    yield info.name


MODULES = sorted(_modules_with_examples())


def test_there_are_examples():
    assert len(MODULES) >= 8, MODULES


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert res.failed == 0, f"{name}: {res.failed} of {res.attempted} examples failed"
