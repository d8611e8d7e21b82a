"""Add-on preferences: the defaults new scene settings start from."""

from __future__ import annotations

from types import SimpleNamespace

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty

from .properties import AXES, DEFAULT_LOCATION_TOL, DEFAULT_ROTATION_TOL


def addon_package(package: str | None = __package__) -> str:
    """The add-on's package name (what ``preferences.addons`` is keyed by).

    ``addon.blender`` lives in the extension's root package: inside Blender that is
    ``bl_ext.<repo>.spline_motion`` (drop the trailing ``.addon.blender``). When the code
    is imported as plain ``addon`` (tests, scripts with the bpy module) there is no root
    package, and ``addon`` stands for it.
    """
    package = package or "addon.blender"
    suffix = ".addon.blender"
    if package.endswith(suffix):
        return package[: -len(suffix)]
    return package.rsplit(".", 1)[0] if package.endswith(".blender") else package


PACKAGE = addon_package()


class SPLINE_MOTION_AP_preferences(bpy.types.AddonPreferences):
    """Defaults for the Spline Motion settings of new scenes (and for "Reset Settings")."""

    bl_idname = PACKAGE

    tolerance_location: FloatProperty(
        name="Location Tolerance", description="Default tolerance of sparse location keys (scene units)",
        default=DEFAULT_LOCATION_TOL, min=1e-9, soft_max=1.0, precision=6, subtype="DISTANCE",
    )
    tolerance_rotation: FloatProperty(
        name="Rotation Tolerance", description="Default tolerance of sparse rotation keys",
        default=DEFAULT_ROTATION_TOL, min=1e-9, precision=4, subtype="ANGLE",
    )
    forward_axis: EnumProperty(
        name="Forward", description="Default object axis that points along the path", items=AXES, default="POS_Y",
    )
    up_axis: EnumProperty(
        name="Up", description="Default object axis that points up", items=AXES, default="POS_Z",
    )
    key_step: IntProperty(
        name="Key Every", description="Default spacing of dense keys (frames)", default=1, min=1,
    )
    progress_frames: IntProperty(
        name="Progress Above", description="Show a progress indicator on bakes of more frames than this "
        "(Smooth Rotation: the frames summed over the objects or bones)",
        default=2000, min=0,
    )

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        col = layout.column(heading="Sparse Keys")
        col.prop(self, "tolerance_location")
        col.prop(self, "tolerance_rotation")
        col = layout.column(heading="Follow Path")
        col.prop(self, "forward_axis")
        col.prop(self, "up_axis")
        layout.prop(self, "key_step")
        layout.prop(self, "progress_frames")


# The names above that also exist in the scene settings.
SHARED = ("tolerance_location", "tolerance_rotation", "forward_axis", "up_axis", "key_step")


def get_preferences(context=None):
    """The add-on preferences, or their defaults when the add-on is not enabled by name
    (code imported as ``addon`` in tests or scripts)."""
    context = context or bpy.context
    entry = context.preferences.addons.get(PACKAGE)
    if entry is not None and entry.preferences is not None:
        return entry.preferences
    return SimpleNamespace(**FALLBACK)


FALLBACK = {
    "tolerance_location": DEFAULT_LOCATION_TOL,
    "tolerance_rotation": DEFAULT_ROTATION_TOL,
    "forward_axis": "POS_Y",
    "up_axis": "POS_Z",
    "key_step": 1,
    "progress_frames": 2000,
}


CLASSES = (SPLINE_MOTION_AP_preferences,)
