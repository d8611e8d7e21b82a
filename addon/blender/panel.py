"""The sidebar panel: 3D Viewport > Sidebar (N) > Motion.

Each sub-panel shows the scene's settings (``scene.spline_motion``) for one operator
and a button that runs it with those settings.
"""

from __future__ import annotations

import bpy

from .properties import copy_to_operator


def _settings(context):
    return getattr(context.scene, "spline_motion", None)


def _button(layout, settings, idname: str, text: str, icon: str = "NONE"):
    op = layout.operator(idname, text=text, icon=icon)
    copy_to_operator(settings, op, idname)
    return op


def _frames(layout, s):
    col = layout.column(align=True)
    col.prop(s, "use_scene_range")
    sub = col.column(align=True)
    sub.enabled = not s.use_scene_range
    sub.prop(s, "frame_start")
    sub.prop(s, "frame_end")


def _keys(layout, s, *tolerances: str):
    col = layout.column(align=True)
    col.prop(s, "key_mode")
    if s.key_mode == "EVERY":
        col.prop(s, "key_step")
    else:
        for tolerance in tolerances:
            col.prop(s, tolerance)
    layout.prop(s, "new_action")


class _Base:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Motion"


class _SubPanel(_Base):
    """A sub-panel of the main one: each defines ``draw_settings(layout, s)``, which lays
    out the scene settings ``s`` of its operator and its button."""

    bl_parent_id = "SPLINE_MOTION_PT_main"

    def draw(self, context):
        s = _settings(context)
        if s is None:
            return
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        self.draw_settings(layout, s)


class SPLINE_MOTION_PT_main(_Base, bpy.types.Panel):
    """Spline Motion: exact constant-speed paths and smooth rotations"""

    bl_label = "Spline Motion"

    def draw(self, context):
        layout = self.layout
        if _settings(context) is None:
            layout.label(text="Spline Motion settings are not registered", icon="ERROR")
            return
        ob = context.active_object
        layout.label(text=f"Active: {ob.name}" if ob else "No active object", icon="OBJECT_DATA")
        layout.operator("spline_motion.reset_settings", icon="LOOP_BACK")


class SPLINE_MOTION_PT_bake(_SubPanel, bpy.types.Panel):
    """Move the selected objects (in Pose Mode the selected bones) along a curve at constant speed"""

    bl_label = "Bake Along Curve"

    def draw_settings(self, layout, s) -> None:
        layout.prop(s, "bake_path")
        _frames(layout, s)
        col = layout.column(align=True)
        col.prop(s, "timing")
        if s.timing == "DURATION":
            col.prop(s, "duration")
        elif s.timing == "SPEED":
            col.prop(s, "speed")
        col = layout.column(align=True)
        col.prop(s, "ease_in")
        col.prop(s, "ease_out")
        col.prop(s, "start_offset")
        col.prop(s, "spacing")
        col = layout.column(heading="Path")
        col.prop(s, "reverse")
        col.prop(s, "loop")
        col.prop(s, "spline_index")
        col.prop(s, "join_splines")
        col = layout.column(align=True)
        col.prop(s, "orientation")
        if s.orientation != "NONE":
            col.prop(s, "forward_axis")
            col.prop(s, "up_axis")
            col.prop(s, "use_tilt")
        if s.orientation == "BANK":
            col.prop(s, "bank_factor")
            col.prop(s, "bank_max")
        if s.orientation == "NONE":
            _keys(layout, s, "tolerance_location")
        else:  # the baked rotation is fitted too
            _keys(layout, s, "tolerance_location", "tolerance_rotation")
        _button(layout, s, "spline_motion.bake_along_curve", "Bake Along Curve", "CURVE_PATH")


class SPLINE_MOTION_PT_retime(_SubPanel, bpy.types.Panel):
    """Re-time keyed motion to constant speed"""

    bl_label = "Retime Motion"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_settings(self, layout, s) -> None:
        layout.prop(s, "retime_path_source")
        if s.retime_path_source == "CATMULL_ROM":
            layout.prop(s, "retime_alpha")
        layout.prop(s, "keep_holds")
        _keys(layout, s, "tolerance_location")
        _button(layout, s, "spline_motion.retime_motion", "Retime Motion", "TIME")


class SPLINE_MOTION_PT_rotation(_SubPanel, bpy.types.Panel):
    """Smooth rotation through the keyed orientations"""

    bl_label = "Smooth Rotation"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_settings(self, layout, s) -> None:
        layout.prop(s, "rotation_method")
        layout.prop(s, "constant_angular_speed")
        layout.prop(s, "shortest_turns")
        _keys(layout, s, "tolerance_rotation")
        _button(layout, s, "spline_motion.smooth_rotation", "Smooth Rotation", "DRIVER_ROTATIONAL_DIFFERENCE")


class SPLINE_MOTION_PT_curve(_SubPanel, bpy.types.Panel):
    """Make a curve object from keyed positions"""

    bl_label = "Keys to Curve"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_settings(self, layout, s) -> None:
        layout.prop(s, "curve_alpha")
        _button(layout, s, "spline_motion.keys_to_curve", "Keys to Curve", "CURVE_BEZCURVE")


class SPLINE_MOTION_PT_measure(_SubPanel, bpy.types.Panel):
    """Measure length and speed as Blender evaluates the scene"""

    bl_label = "Measure Motion"

    def draw_settings(self, layout, s) -> None:
        _frames(layout, s)
        layout.prop(s, "measure_samples")
        layout.prop(s, "key_speed")
        _button(layout, s, "spline_motion.measure_motion", "Measure Motion", "DRIVER_DISTANCE")
        if s.measured_object:
            box = layout.box()
            box.label(text=f"{s.measured_object}: length {s.measured_length:.5g}")
            box.label(text=f"speed {s.measured_speed_min:.5g} / {s.measured_speed_mean:.5g} / "
                      f"{s.measured_speed_max:.5g} per s")
            if s.measured_speed_min > 0:
                box.label(text=f"max/min {s.measured_speed_max / s.measured_speed_min:.6g}")


class SPLINE_MOTION_PT_live(_Base, bpy.types.Panel):
    """Live bakes: the active object's stored bakes follow their path when it changes"""

    bl_label = "Live Bakes"
    bl_parent_id = "SPLINE_MOTION_PT_main"

    def draw(self, context):
        from . import recipes

        s = _settings(context)
        if s is None or not hasattr(bpy.types.Object, "spline_motion_bakes"):
            return
        layout = self.layout
        layout.prop(s, "auto_update")
        layout.operator("spline_motion.update_bakes", text="Update All Bakes", icon="FILE_REFRESH")
        ob = context.active_object
        bakes = getattr(ob, "spline_motion_bakes", ()) if ob is not None else ()
        if not len(bakes):
            layout.label(text="The active object has no stored bake")
            return
        for i, r in enumerate(bakes):
            opts = recipes.options_of(r)
            state = recipes.state(context.scene, ob, r)
            box = layout.box()
            if r.bone:  # a bone's bake, carried by its armature object
                box.label(text=f"Bone: {r.bone}", icon="BONE_DATA")
            box.label(text=f"Path: {r.path.name if r.path else '(missing)'}", icon="CURVE_PATH")
            box.label(text=f"Frames {r.frame_start}..{r.frame_end}, timing {opts.timing.lower()}, "
                      f"keys {opts.key_mode.lower()}")
            box.label(text=f"State: {recipes.STATE_TEXT[state]}",
                      icon="CHECKMARK" if state == recipes.UP_TO_DATE else "ERROR")
            row = box.row(align=True)
            op = row.operator("spline_motion.update_bakes", text="Update", icon="FILE_REFRESH")
            op.scope, op.force, op.bake = "ACTIVE", state == recipes.EDITED, r.bake_id  # this bake (group) only
            if state == recipes.EDITED:  # the button discards the hand edits: say so
                box.label(text="Update discards the hand edits", icon="INFO")
            row.operator("spline_motion.select_bake_path", text="Select Path", icon="RESTRICT_SELECT_OFF").index = i
            row.operator("spline_motion.forget_bake", text="Forget", icon="X").index = i


CLASSES = (
    SPLINE_MOTION_PT_main,
    SPLINE_MOTION_PT_bake,
    SPLINE_MOTION_PT_retime,
    SPLINE_MOTION_PT_rotation,
    SPLINE_MOTION_PT_curve,
    SPLINE_MOTION_PT_measure,
    SPLINE_MOTION_PT_live,
)
