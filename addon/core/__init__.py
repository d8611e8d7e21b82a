"""Spline Motion core: exact splines in numpy (no bpy, no mathutils).

Every curve type is a constructor onto one canonical form, ``PiecewiseBezier``. The shape
rule: ``curve(t)`` has shape ``t.shape + (d,)`` (rotation curves: ``t.shape + (4,)``), with
``(d,)`` dropped for a scalar channel built from 1-D input. Quaternion helpers (``(..., 4)``
arrays in Blender's order (w, x, y, z), broadcast over leading axes) are in ``quaternion``.
"""

__version__ = "0.1.0"  # the extension's version (blender_manifest.toml)

from . import quaternion
from .arclength import ArcLengthCurve, ArcLengthTable, equal_arc_parameters, points_at_distances
from .bezier import Bezier, Polyline
from .bspline import NURBS, BSpline, uniform_knots
from .cumulative import CumulativeBezier, CumulativeBSpline, CumulativeCatmullRom, CumulativeHermite, CumulativeNURBS
from .euler import EULER_ORDERS, from_euler, to_euler, to_euler_sequence
from .frames import PathFrames, PathOrientation, path_orientation
from .hermite import CatmullRom, Hermite, KochanekBartels
from .interpolating_rotation import InterpolatingBSpline
from .keyfit import FittedKeys, fit_keys
from .piecewise import PiecewiseBezier
from .projection import nearest_parameters
from .rotation_curves import ConstantAngularSpeed, RotationCurve, Slerp, SphericalCatmullRom, Squad
from .rotation_methods import ROTATION_METHODS, rotation_curve
from .speed_profiles import ConstantSpeed, EaseInOut, KeyedSpeed, SpeedProfile, parameters_at_times, path_distance

__all__ = [
    "__version__",
    "quaternion",
    "ConstantAngularSpeed",
    "CumulativeBezier",
    "CumulativeBSpline",
    "CumulativeCatmullRom",
    "CumulativeHermite",
    "CumulativeNURBS",
    "EULER_ORDERS",
    "InterpolatingBSpline",
    "PathFrames",
    "PathOrientation",
    "ROTATION_METHODS",
    "RotationCurve",
    "Slerp",
    "SphericalCatmullRom",
    "Squad",
    "from_euler",
    "path_orientation",
    "rotation_curve",
    "to_euler",
    "to_euler_sequence",
    "ArcLengthCurve",
    "ArcLengthTable",
    "Bezier",
    "BSpline",
    "CatmullRom",
    "ConstantSpeed",
    "EaseInOut",
    "FittedKeys",
    "Hermite",
    "KeyedSpeed",
    "KochanekBartels",
    "NURBS",
    "PiecewiseBezier",
    "nearest_parameters",
    "Polyline",
    "SpeedProfile",
    "equal_arc_parameters",
    "fit_keys",
    "parameters_at_times",
    "path_distance",
    "points_at_distances",
    "uniform_knots",
]
