"""Everything that touches bpy: reading, writing, operators, panel, CLI.

Each module that defines Blender classes lists them in ``CLASSES``; they are
registered in the order of ``_MODULES`` and removed in reverse. A module's
``register_extra()`` runs after all classes are registered (scene properties, the
CLI command) and its ``unregister_extra()`` before any is removed.
"""

from __future__ import annotations

import bpy

from . import (
    cli,
    live,
    ops_bake,
    ops_curve,
    ops_measure,
    ops_retime,
    ops_rotation,
    ops_settings,
    ops_update,
    panel,
    preferences,
    properties,
    recipes,
)

_MODULES: list = [properties, recipes, preferences, ops_settings, ops_bake, ops_retime, ops_rotation, ops_curve,
                  ops_measure, ops_update, live, panel, cli]


def _classes() -> list:
    return [cls for mod in _MODULES for cls in getattr(mod, "CLASSES", ())]


def register() -> None:
    """Register every class, then the extras; on failure, undo what was done."""
    try:
        for cls in _classes():
            if getattr(cls, "is_registered", False):  # a previous session left it: start clean
                bpy.utils.unregister_class(cls)
            bpy.utils.register_class(cls)
        for mod in _MODULES:
            if hasattr(mod, "register_extra"):
                mod.register_extra()
    except Exception:
        unregister()
        raise


def unregister() -> None:
    """Remove everything ``register`` added (safe to call when partly registered)."""
    for mod in reversed(_MODULES):
        if hasattr(mod, "unregister_extra"):
            mod.unregister_extra()
    for cls in reversed(_classes()):
        if getattr(cls, "is_registered", False):
            bpy.utils.unregister_class(cls)
