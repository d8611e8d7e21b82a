"""Run the core tests against an installed ``spline_motion_core`` (the package built from
``addon/core``) instead of the source tree: ``SPLINE_MOTION_CORE=spline_motion_core``.

The tests import ``addon.core``; with the variable set, ``addon.core`` and each of its
modules are the installed package's, so the same tests check what ``pip install`` gave.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys
import types

_PACKAGE = os.environ.get("SPLINE_MOTION_CORE")
if _PACKAGE:
    core = importlib.import_module(_PACKAGE)
    addon = sys.modules.setdefault("addon", types.ModuleType("addon"))
    addon.__path__ = []  # a namespace holding only the installed core
    addon.core = core
    sys.modules["addon.core"] = core
    for info in pkgutil.iter_modules(core.__path__):
        sys.modules[f"addon.core.{info.name}"] = importlib.import_module(f"{_PACKAGE}.{info.name}")
    assert not core.__file__.startswith(os.path.dirname(os.path.dirname(os.path.dirname(__file__)))), (
        f"{_PACKAGE} was imported from the source tree ({core.__file__}), not from the installed package"
    )
