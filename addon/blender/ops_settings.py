"""``spline_motion.reset_settings``: the scene's Spline Motion settings back to their
defaults, taking tolerances, axes and key spacing from the add-on preferences."""

from __future__ import annotations

import bpy

from .ops_common import SplineMotionOperator
from .preferences import SHARED, get_preferences


class SPLINE_MOTION_OT_reset_settings(SplineMotionOperator, bpy.types.Operator):
    """Reset this scene's Spline Motion settings to the defaults (tolerances, axes and key spacing from the
    add-on preferences)"""

    bl_idname = "spline_motion.reset_settings"
    bl_label = "Reset Settings"
    modes = None  # settings only: any mode

    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "spline_motion")

    def run(self, context) -> str:
        s = context.scene.spline_motion
        for prop in s.bl_rna.properties:
            if prop.identifier != "rna_type" and not prop.is_readonly:
                s.property_unset(prop.identifier)
        prefs = get_preferences(context)
        for name in SHARED:
            setattr(s, name, getattr(prefs, name))
        return f"Spline Motion settings of scene {context.scene.name} reset to the defaults"


CLASSES = (SPLINE_MOTION_OT_reset_settings,)
