"""The docstring examples of addon.core run and print what they show (doctest), so they
cannot drift from the code."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import addon.core as core

MODULES = sorted(m.name for m in pkgutil.iter_modules(core.__path__))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(f"addon.core.{name}")
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE, report=True, verbose=False)
    assert result.failed == 0


def test_the_public_entry_points_have_examples():
    finder = doctest.DocTestFinder()
    documented = set()
    for name in MODULES:
        for test in finder.find(importlib.import_module(f"addon.core.{name}")):
            if test.examples:
                documented.add(test.name.split(".")[-1])
    for entry in ("Polyline", "CatmullRom", "ArcLengthTable", "Slerp", "rotation_curve", "to_euler",
                  "nearest_parameters", "log_vector"):
        assert entry in documented, entry
