"""Registering and unregistering leaves nothing behind, twice, and enable / disable /
enable works for the extension under a real root package name."""

from __future__ import annotations

import sys

import addon_utils
import bpy
import pytest

import addon
from addon.blender import _MODULES, _classes
from addon.blender.preferences import addon_package

OPERATORS = ("bake_along_curve", "retime_motion", "smooth_rotation", "keys_to_curve", "measure_motion")


def state() -> dict:
    """What the extension may add to Blender."""
    return {
        "types": sorted(n for n in dir(bpy.types) if n.startswith(("SPLINE_MOTION", "SplineMotion"))),
        "ops": sorted(dir(bpy.ops.spline_motion)),
        "scene_prop": hasattr(bpy.types.Scene, "spline_motion"),
        "registered": sorted(cls.__name__ for cls in _classes() if cls.is_registered),
    }


def test_register_twice_leaves_nothing_behind():
    addon.unregister()
    clean = state()
    assert clean == {"types": [], "ops": [], "scene_prop": False, "registered": []}
    for _ in range(2):
        addon.register()
        s = state()
        assert s["scene_prop"]
        assert s["registered"] == sorted(cls.__name__ for cls in _classes())
        assert {cls.__name__ for cls in _classes() if issubclass(cls, (bpy.types.Operator, bpy.types.Panel))} <= set(
            s["types"])
        for op in OPERATORS:
            if any(getattr(cls, "bl_idname", "") == f"spline_motion.{op}" for cls in _classes()):
                assert op in s["ops"]
        assert bpy.context.scene.spline_motion.key_step == 1
        addon.unregister()
        assert state() == clean
    addon.register()  # leave it registered for the other tests


def test_all_five_operators_are_registered():
    addon.register()
    assert set(OPERATORS) <= set(dir(bpy.ops.spline_motion))


def test_every_property_has_help_text():
    addon.register()
    owners = [cls for cls in _classes() if hasattr(cls, "bl_rna")]
    owners.append(bpy.types.Scene.bl_rna.properties["spline_motion"].fixed_type)
    for owner in owners:
        rna = owner.bl_rna if hasattr(owner, "bl_rna") else owner
        base = next(b for b in (bpy.types.Operator, bpy.types.AddonPreferences, bpy.types.Panel,
                                bpy.types.PropertyGroup) if rna.base is not None and b.bl_rna == rna.base)
        inherited = set(base.bl_rna.properties.keys())
        for prop in rna.properties:
            if prop.identifier in inherited:
                continue
            assert prop.description.strip(), f"{rna.identifier}.{prop.identifier} has no description"


def test_operators_have_poll_undo_and_description():
    addon.register()
    for cls in _classes():
        if issubclass(cls, bpy.types.Operator):
            assert {"REGISTER", "UNDO"} <= set(cls.bl_options), cls
            assert "poll" in cls.__dict__ or any("poll" in b.__dict__ for b in cls.__mro__[1:-1]), cls
            assert (cls.__doc__ or "").strip(), cls


def test_package_name_for_preferences():
    assert addon_package("bl_ext.user_default.spline_motion.addon.blender") == "bl_ext.user_default.spline_motion"
    assert addon_package("spline_motion.addon.blender") == "spline_motion"
    assert addon_package("addon.blender") == "addon"


def test_enable_disable_enable_as_an_addon(tmp_path):
    """The repository as a package named spline_motion, through Blender's addon_utils."""
    addon.unregister()
    root = tmp_path / "scripts"
    root.mkdir()
    (root / "spline_motion").symlink_to(pytest.importorskip("pathlib").Path(addon.__file__).parents[1])
    sys.path.insert(0, str(root))
    try:
        for _ in range(2):
            mod = addon_utils.enable("spline_motion", default_set=True, handle_error=None)
            assert mod is not None
            assert set(OPERATORS) <= set(dir(bpy.ops.spline_motion))
            prefs = bpy.context.preferences.addons["spline_motion"].preferences
            assert prefs is not None and prefs.key_step == 1
            bpy.ops.wm.read_factory_settings(use_empty=True)  # disables add-ons, as for users
            assert "spline_motion" not in bpy.context.preferences.addons
            assert state()["types"] == [] and not hasattr(bpy.types.Scene, "spline_motion")
            mod = addon_utils.enable("spline_motion", default_set=True, handle_error=None)
            assert hasattr(bpy.types.Scene, "spline_motion")
            addon_utils.disable("spline_motion", default_set=True, handle_error=None)
            s = state()
            assert s["types"] == [] and s["ops"] == [] and not s["scene_prop"]
    finally:
        sys.path.remove(str(root))
        for name in [n for n in sys.modules if n == "spline_motion" or n.startswith("spline_motion.")]:
            del sys.modules[name]
        addon.register()


def test_every_module_with_classes_is_registered():
    """A module of addon.blender that defines CLASSES (or register_extra) but is missing
    from _MODULES would never be registered."""
    import importlib
    import pkgutil

    import addon.blender as pkg

    found = set()
    for info in pkgutil.iter_modules(pkg.__path__):
        if info.name == "__main__":
            continue
        mod = importlib.import_module(f"addon.blender.{info.name}")
        if getattr(mod, "CLASSES", ()) or hasattr(mod, "register_extra"):
            found.add(mod.__name__)
    assert found == {m.__name__ for m in _MODULES if getattr(m, "CLASSES", ()) or hasattr(m, "register_extra")}
    assert "addon.blender.ops_bake" in found


def test_panel_settings_cover_every_operator_option():
    """The sidebar passes every option: each operator property has a scene setting."""
    from addon.blender.properties import RENAMED

    addon.register()
    settings = bpy.types.Scene.bl_rna.properties["spline_motion"].fixed_type.properties
    for op in OPERATORS:
        idname = f"spline_motion.{op}"
        renamed = {v: k for k, v in RENAMED.get(idname, {}).items()}
        rna = getattr(bpy.ops.spline_motion, op).get_rna_type()
        for prop in rna.properties:
            if prop.identifier == "rna_type":
                continue
            assert renamed.get(prop.identifier, prop.identifier) in settings, (idname, prop.identifier)


def test_reset_settings(scene):
    addon.register()
    s = bpy.context.scene.spline_motion
    s.key_step, s.orientation, s.speed = 7, "BANK", 3.5
    assert bpy.ops.spline_motion.reset_settings() == {"FINISHED"}
    assert (s.key_step, s.orientation, s.speed) == (1, "NONE", 1.0)


class _Layout:
    """Stands in for a UILayout headless: records every property and operator drawn."""

    def __init__(self, record: list):
        self.record = record
        self.buttons: dict = {}

    def column(self, **_kw):
        return self

    row = box = column

    def prop(self, data, name, **_kw):
        assert name in data.bl_rna.properties, name  # a setting the panel shows must exist
        self.record.append(name)

    def label(self, **_kw):
        pass

    def operator(self, idname, **_kw):
        self.record.append(idname)
        props = type("OperatorProperties", (), {})()  # copy_to_operator sets the options on it
        props.bl_rna = getattr(bpy.ops.spline_motion, idname.split(".")[1]).get_rna_type()
        self.buttons[idname] = props
        return props


def _draw(cls, context, record: list) -> _Layout:
    """Run ``cls.draw`` with a recording layout in place of Blender's; returns the layout."""
    holder = type("Panel", (), {"layout": _Layout(record)})()
    if hasattr(cls, "draw_settings"):
        holder.draw_settings = lambda layout, s: cls.draw_settings(holder, layout, s)
    cls.draw(holder, context)
    return holder.layout


def test_every_panel_draws_its_settings_and_button(scene):
    """Draw each panel headless: every property it shows exists, each sub-panel has the
    button of its operator, and the conditional settings appear when they apply."""
    from addon.blender import panel

    addon.register()
    s = scene.spline_motion
    s.orientation, s.key_mode = "BANK", "SPARSE"
    context = type("Context", (), {"scene": scene, "active_object": None})()
    buttons = {"SPLINE_MOTION_PT_bake": "spline_motion.bake_along_curve",
               "SPLINE_MOTION_PT_retime": "spline_motion.retime_motion",
               "SPLINE_MOTION_PT_rotation": "spline_motion.smooth_rotation",
               "SPLINE_MOTION_PT_curve": "spline_motion.keys_to_curve",
               "SPLINE_MOTION_PT_measure": "spline_motion.measure_motion"}
    drawn = {}
    for cls in panel.CLASSES:
        record: list = []
        layout = _draw(cls, context, record)
        drawn[cls.__name__] = record
        if cls.__name__ in buttons:  # the button carries the scene's value of every option
            props = layout.buttons[buttons[cls.__name__]]
            options = [p.identifier for p in props.bl_rna.properties if p.identifier != "rna_type"]
            assert options and all(o in vars(props) for o in options), cls.__name__
    for name, idname in buttons.items():
        assert drawn[name][-1] == idname, (name, drawn[name])
    assert {"bank_factor", "bank_max", "tolerance_location", "tolerance_rotation"} <= set(drawn[
        "SPLINE_MOTION_PT_bake"])
    s.orientation, s.key_mode = "NONE", "EVERY"
    record = []
    _draw(panel.SPLINE_MOTION_PT_bake, context, record)
    assert "key_step" in record and not {"bank_factor", "forward_axis", "tolerance_location"} & set(record)
