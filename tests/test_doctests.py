"""Run the Examples sections of the docstrings (numpydoc) as tests."""

import doctest
import importlib
import pkgutil

import pytest


def _modules():
    # dcr_opt.models and dcr_opt.heuristics live in their own folders (package-dir mapping).
    for pkg in ("dcr_opt", "dcr_opt.models", "dcr_opt.heuristics"):
        mod = importlib.import_module(pkg)
        yield pkg
        for info in pkgutil.walk_packages(mod.__path__, pkg + "."):
            yield info.name


@pytest.mark.parametrize("name", sorted(set(_modules())))
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0, f"{res.failed} doctest failure(s) in {name}"
