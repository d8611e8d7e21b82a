"""Fixtures for the headless Blender tests (the bpy module)."""

from __future__ import annotations

import pytest

bpy = pytest.importorskip("bpy", reason="the Blender tests need the bpy module (make test installs it)")


@pytest.fixture
def scene():
    """A clean, empty scene (factory settings), frame range 1..250 at 24 fps."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


@pytest.fixture(autouse=True, scope="module")
def _unregister_after_module():
    """Leave Blender with no Spline Motion classes registered after each test module (the
    next starts as a user would), and at exit: bpy 4.2 crashes at interpreter exit while
    Python operators are still registered."""
    yield
    import addon

    try:
        addon.unregister()
    except RuntimeError:  # already unregistered
        pass


# bpy 4.2 can crash in its own interpreter shutdown (exit code 139) after a session that
# baked, saved and reopened files, even with every class unregistered (seen on the whole
# suite, test_farm.py and test_review_fixes_bake.py; each test passed), and bpy 4.5 was
# seen still busy in its shutdown minutes after the whole suite had passed. Both come
# after pytest's result, so on the 4.x lines the process leaves with pytest's own exit
# status without running Blender's shutdown. The 5.x lines exit normally.
_EXIT = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


def pytest_unconfigure(config):
    if bpy.app.version < (5, 0, 0) and "status" in _EXIT:
        import os
        import sys

        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT["status"])
