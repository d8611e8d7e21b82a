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

# Hypothesis draws its examples from a seed fixed by each test (profile "ci", the default),
# so a run, and CI, is repeatable: a random draw found a near-cusp cubic where the fast arc
# length was 5.5e-10 off (over its 1e-10 tolerance; fixed, see test_arclength_cusps.py) and failed one run
# in four. SPLINE_MOTION_HYPOTHESIS=explore draws new examples on every run, to hunt more.
from hypothesis import settings as _settings  # noqa: E402

_settings.register_profile("ci", derandomize=True)
_settings.register_profile("explore", derandomize=False)
_settings.load_profile(os.environ.get("SPLINE_MOTION_HYPOTHESIS", "ci"))
