"""Settings: one definition per option, shared by the operators and the scene settings.

Each ``*_props()`` function returns fresh property definitions (name -> bpy property).
The operators use them as their own properties; ``SplineMotionSettings`` (stored per
scene as ``scene.spline_motion``, so it is saved in the .blend) holds the same names,
which is what the sidebar panel shows and hands to the operators.
"""

from __future__ import annotations

from math import radians

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

AXES = [
    ("POS_X", "X", "The object's +X axis"),
    ("POS_Y", "Y", "The object's +Y axis"),
    ("POS_Z", "Z", "The object's +Z axis"),
    ("NEG_X", "-X", "The object's -X axis"),
    ("NEG_Y", "-Y", "The object's -Y axis"),
    ("NEG_Z", "-Z", "The object's -Z axis"),
]
# Core names of the axes above.
AXIS_NAMES = {"POS_X": "X", "POS_Y": "Y", "POS_Z": "Z", "NEG_X": "-X", "NEG_Y": "-Y", "NEG_Z": "-Z"}

DEFAULT_LOCATION_TOL = 1e-4  # scene units: 0.1 mm at metre scale
DEFAULT_ROTATION_TOL = radians(0.01)


def frame_props() -> dict:
    """Which frames to bake."""
    return {
        "use_scene_range": BoolProperty(
            name="Scene Range",
            description="Bake over the scene's frame range (Output Properties > Frame Range); "
            "off: use Start and End below",
            default=True,
        ),
        "frame_start": IntProperty(
            name="Start", description="First frame to bake (when Scene Range is off)", default=1,
        ),
        "frame_end": IntProperty(
            name="End", description="Last frame to bake (when Scene Range is off)", default=250,
        ),
    }


def key_props() -> dict:
    """How the result is keyed."""
    return {
        "key_mode": EnumProperty(
            name="Keys",
            description="How the baked motion is keyed",
            items=[
                ("EVERY", "Every N Frames", "A linear key every N frames (exact at each key, straight between)"),
                ("SPARSE", "Sparse", "Few Bezier keys with free handles that stay within a tolerance of the "
                 "exact motion (editable by hand)"),
            ],
            default="EVERY",
        ),
        "key_step": IntProperty(
            name="Every", description="Key every N frames (the last frame is always keyed)", default=1, min=1,
            soft_max=100,
        ),
        "tolerance_location": FloatProperty(
            name="Location Tolerance",
            description="Sparse keys: the largest world-space distance allowed between the keyed and the "
            "exact position (scene units)",
            default=DEFAULT_LOCATION_TOL, min=1e-9, soft_max=1.0, precision=6, subtype="DISTANCE",
        ),
        "tolerance_rotation": FloatProperty(
            name="Rotation Tolerance",
            description="Sparse keys: the largest angle allowed between the keyed and the exact orientation",
            default=DEFAULT_ROTATION_TOL, min=1e-9, soft_max=radians(5.0), precision=4, subtype="ANGLE",
        ),
        "new_action": BoolProperty(
            name="New Action",
            description="Bake into a copy of the object's action and leave the original action untouched "
            "(kept with a fake user); needed for an action shared with other objects or linked from a library",
            default=False,
        ),
    }


def orientation_props() -> dict:
    """Orientation along a path."""
    return {
        "orientation": EnumProperty(
            name="Orientation",
            description="How the baked objects turn along the path",
            items=[
                ("NONE", "Unchanged", "Leave rotation as it is: only location is baked"),
                ("FOLLOW", "Follow Path", "Turn with the path (rotation-minimizing frame: no flips, no twist "
                 "beyond the curve's tilt)"),
                ("BANK", "Follow with Banking", "Follow the path and roll into turns"),
            ],
            default="NONE",
        ),
        "forward_axis": EnumProperty(
            name="Forward", description="The object axis that points along the path", items=AXES, default="POS_Y",
        ),
        "up_axis": EnumProperty(
            name="Up", description="The object axis that points along the path's normal, as the path's Twist Method "
            "sets it: Minimum (world +Z at the start, then carried along without twisting, so on a spiral it may "
            "end upside down) or Z-Up (the curve's +Z made perpendicular to the path, as Follow Path does)",
            items=AXES, default="POS_Z",
        ),
        "use_tilt": BoolProperty(
            name="Curve Tilt", description="Add the curve's tilt (per control point) as a roll about the path",
            default=True,
        ),
        "bank_factor": FloatProperty(
            name="Bank Factor", description="How strongly the object rolls into turns (1 = as a vehicle would at "
            "this speed under standard gravity)", default=1.0, min=0.0, soft_max=5.0,
        ),
        "bank_max": FloatProperty(
            name="Max Bank", description="The largest roll angle banking may reach", default=radians(45.0),
            min=0.0, max=radians(90.0), subtype="ANGLE",
        ),
    }


def bake_props() -> dict:
    """Options of ``spline_motion.bake_along_curve``."""
    return {
        "path": StringProperty(
            name="Path", description="The name of the curve object to move along (a Curve or Curves object): when "
            "set, every selected object, or in Pose Mode every selected bone, moves along it; empty: the active "
            "object is the path, selected last as for Follow Path (in Pose Mode the path must be named here)",
            default="",
        ),
        **frame_props(),
        "timing": EnumProperty(
            name="Timing",
            description="How fast the objects travel",
            items=[
                ("RANGE", "Frame Range", "From the start to the end of the path over the frame range, "
                 "at constant speed"),
                ("DURATION", "Duration", "Travel the whole path in the given number of seconds"),
                ("SPEED", "Speed", "Travel at the given speed (scene units per second)"),
            ],
            default="RANGE",
        ),
        "duration": FloatProperty(
            name="Duration", description="Seconds to travel the whole path (the scene's frame rate converts "
            "it to frames)", default=10.0, min=1e-3, soft_max=600.0, unit="TIME_ABSOLUTE",
        ),
        "speed": FloatProperty(
            name="Speed", description="Speed along the path in scene units per second (world space)",
            default=1.0, min=1e-6, soft_max=100.0, unit="VELOCITY",
        ),
        "ease_in": FloatProperty(
            name="Ease In", description="Frames spent accelerating from rest at the start (0: start at full speed)",
            default=0.0, min=0.0, soft_max=250.0,
        ),
        "ease_out": FloatProperty(
            name="Ease Out", description="Frames spent slowing to rest at the end (0: stop at full speed)",
            default=0.0, min=0.0, soft_max=250.0,
        ),
        "start_offset": FloatProperty(
            name="Start Offset", description="Distance along the path (scene units, world space) where the "
            "motion starts", default=0.0, min=0.0, soft_max=100.0, subtype="DISTANCE",
        ),
        "spacing": FloatProperty(
            name="Spacing", description="Distance along the path (scene units, world space) between consecutive "
            "selected objects: the one furthest along the path leads and follows the timing, each next one keeps "
            "exactly this far behind it (0: all move together)", default=0.0, min=0.0, soft_max=100.0,
            subtype="DISTANCE",
        ),
        "reverse": BoolProperty(
            name="Reverse", description="Travel from the end of the path to its start", default=False,
        ),
        "loop": BoolProperty(
            name="Loop", description="On a cyclic path, go round again instead of stopping at the end",
            default=False,
        ),
        "spline_index": IntProperty(
            name="Spline", description="Which spline of the curve to follow (0 is the first, as Follow Path uses)",
            default=0, min=0,
        ),
        "join_splines": BoolProperty(
            name="Join Splines", description="Follow all splines joined end to end (they must touch)",
            default=False,
        ),
        **orientation_props(),
        **key_props(),
    }


def retime_props() -> dict:
    """Options of ``spline_motion.retime_motion``."""
    return {
        "path_source": EnumProperty(
            name="Path",
            description="Which path through the keyed positions to re-time",
            items=[
                ("CATMULL_ROM", "Through Keys", "A Catmull-Rom spline through the keyed positions"),
                ("FCURVES", "F-Curves", "The path the location F-curves trace now, as Blender evaluates them"),
            ],
            default="CATMULL_ROM",
        ),
        "alpha": FloatProperty(
            name="Alpha", description="Catmull-Rom parameterization: 0 uniform, 0.5 centripetal (no cusps or "
            "self-loops), 1 chordal", default=0.5, min=0.0, max=1.0,
        ),
        "keep_holds": BoolProperty(
            name="Keep Holds", description="Keys in a row at the same place stay a hold; each moving stretch "
            "between holds is re-timed to constant speed within its own frames. Off: one constant speed from "
            "the first to the last key, through the holds without stopping",
            default=True,
        ),
        "key_step": key_props()["key_step"],
        "key_mode": key_props()["key_mode"],
        "tolerance_location": key_props()["tolerance_location"],
        "new_action": key_props()["new_action"],
    }


ROTATION_METHODS = [
    ("CATMULL_ROM", "Catmull-Rom", "Spherical Catmull-Rom through the keys at their frames (C1, local)"),
    ("C2", "Smooth (C2)", "Interpolating quaternion spline through the keys with continuous angular "
     "acceleration (C2, global)"),
    ("SQUAD", "Squad", "Shoemake's spherical quadrangle interpolation through the keys (C1)"),
    ("SLERP", "Slerp", "Great-circle arcs between keys at constant angular speed per segment (C0)"),
    ("BSPLINE", "B-Spline", "Cumulative cubic B-spline with the keys as control rotations: smoothest, but "
     "passes near the keys, not through them"),
]


def rotation_props() -> dict:
    """Options of ``spline_motion.smooth_rotation``."""
    k = key_props()
    return {
        "method": EnumProperty(
            name="Method", description="The spherical spline through the keyed orientations",
            items=ROTATION_METHODS, default="CATMULL_ROM",
        ),
        "constant_angular_speed": BoolProperty(
            name="Constant Angular Speed", description="Re-time the rotation so that it turns at a constant "
            "angular speed between the first and the last key (the keys are no longer hit at their frames)",
            default=False,
        ),
        "shortest_turns": BoolProperty(
            name="Shortest Turns", description="Euler keys: turn the short way between keys, as after Blender's "
            "Discontinuity (Euler) Filter (a key 360 degrees off does not spin). Off: pass through each keyed "
            "Euler value and turn as many times between keys as the keys say (wheels, turntables); axis-angle "
            "keys too. Quaternion keys always turn the short way",
            default=False,
        ),
        "key_step": k["key_step"],
        "key_mode": k["key_mode"],
        "tolerance_rotation": k["tolerance_rotation"],
        "new_action": k["new_action"],
    }


def curve_props() -> dict:
    """Options of ``spline_motion.keys_to_curve``."""
    return {
        "alpha": FloatProperty(
            name="Alpha", description="Catmull-Rom parameterization of the new curve: 0 uniform, "
            "0.5 centripetal, 1 chordal", default=0.5, min=0.0, max=1.0,
        ),
    }


def measure_props() -> dict:
    """Options of ``spline_motion.measure_motion``."""
    return {
        **frame_props(),
        "samples_per_frame": IntProperty(
            name="Samples per Frame", description="Positions measured per frame (more catches motion between "
            "frames)", default=1, min=1, max=64,
        ),
        "key_speed": BoolProperty(
            name="Key Speed", description="Key the measured speed (scene units per second) into the custom "
            "property \"speed\" of the object, one key per frame, to see it in the Graph Editor",
            default=False,
        ),
    }


def _is_curve(_settings, ob) -> bool:
    """Poll of the panel's Path search field: only Curve and Curves objects."""
    return ob.type in {"CURVE", "CURVES"}


def _settings_annotations() -> dict:
    ann = {}
    for fn in (bake_props, retime_props, rotation_props, curve_props, measure_props):
        for name, prop in fn().items():
            ann.setdefault(name, prop)
    # Operator-specific names that would clash in one group get their own names here.
    ann["retime_alpha"] = retime_props()["alpha"]
    ann["retime_path_source"] = retime_props()["path_source"]
    ann["curve_alpha"] = curve_props()["alpha"]
    ann["rotation_method"] = rotation_props()["method"]
    ann["measure_samples"] = measure_props()["samples_per_frame"]
    for name in ("alpha", "path_source", "method", "samples_per_frame", "path"):
        ann.pop(name, None)
    # Bake Along Curve's Path as a search field over the curve objects (the operator takes its name). bpy 4.x
    # crashes at interpreter exit after a PointerProperty with a Python poll was registered (seen with 4.2.23,
    # even after unregister): there the field lists every object, and the bake refuses one that is no curve.
    poll = {"poll": _is_curve} if bpy.app.version >= (5, 0, 0) else {}
    ann["bake_path"] = PointerProperty(
        type=bpy.types.Object, name="Path", **poll,
        description="The curve object to move along: when set, every selected object, or in Pose Mode every "
        "selected bone, moves along it; empty: the active object is the path, selected last (in Pose Mode the "
        "path must be set here)",
    )
    # Live bakes (recipes.py, live.py).
    ann["auto_update"] = BoolProperty(
        name="Auto Update",
        description="Re-bake the objects that follow a path as soon as the path (its points, handles or "
        "transform) or their parents change (from the first scene update after turning it on, which brings "
        "every stale bake up to date); keys edited by hand are kept",
        default=False,
    )
    # The last measurement, shown in the panel.
    ann["measured_object"] = StringProperty(name="Measured Object", description="Object of the last measurement")
    for name, text in (("measured_length", "Length travelled over the measured range (scene units)"),
                       ("measured_speed_min", "Lowest speed of the last measurement (scene units per second)"),
                       ("measured_speed_mean", "Mean speed of the last measurement (scene units per second)"),
                       ("measured_speed_max", "Highest speed of the last measurement (scene units per second)")):
        ann[name] = FloatProperty(name=name.replace("measured_", "").replace("_", " ").title(), description=text)
    return ann


# Panel setting name -> operator property name, where they differ.
RENAMED = {
    "spline_motion.bake_along_curve": {"bake_path": "path"},
    "spline_motion.retime_motion": {"retime_alpha": "alpha", "retime_path_source": "path_source"},
    "spline_motion.keys_to_curve": {"curve_alpha": "alpha"},
    "spline_motion.smooth_rotation": {"rotation_method": "method"},
    "spline_motion.measure_motion": {"measure_samples": "samples_per_frame"},
}


SplineMotionSettings = type(
    "SplineMotionSettings",
    (bpy.types.PropertyGroup,),
    {"__annotations__": _settings_annotations(), "__doc__": "Spline Motion settings of a scene (saved in the .blend)"},
)


def copy_to_operator(settings, op_props, idname: str) -> None:
    """Fill an operator's properties (from ``layout.operator``) from the scene settings."""
    renamed = {v: k for k, v in RENAMED.get(idname, {}).items()}
    for prop in op_props.bl_rna.properties:
        name = prop.identifier
        if name == "rna_type":
            continue
        src = renamed.get(name, name)
        if src in settings.bl_rna.properties:
            value = getattr(settings, src)
            if prop.type == "STRING" and not isinstance(value, str):  # an object picked in a search field
                value = value.name if value is not None else ""
            setattr(op_props, name, value)


CLASSES = (SplineMotionSettings,)


def register_extra() -> None:
    bpy.types.Scene.spline_motion = PointerProperty(
        type=SplineMotionSettings, name="Spline Motion", description="Spline Motion settings of this scene",
    )


def unregister_extra() -> None:
    if hasattr(bpy.types.Scene, "spline_motion"):
        del bpy.types.Scene.spline_motion
