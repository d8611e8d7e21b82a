"""Object-level wrappers of the target model for the operators: basis-to-world maps of
one object and the channel values they imply (see ``targets`` and ``core.channels``)."""

from __future__ import annotations

import bpy
import numpy as np

from ..core import channels
from . import targets
from .errors import SplineMotionError

# The basis-to-world maps come from the target model (``targets``): what Blender
# evaluates, parent-curve paths and linear constraints included.
_is_animated = targets.is_animated
parent_is_static = targets.is_static


def parent_matrices(scene, ob, frames: np.ndarray, progress=None) -> np.ndarray:
    """(n, 4, 4) basis-to-world maps at ``frames`` (one (1, 4, 4) when nothing above the
    object moves), measured from Blender's evaluation; the current frame is restored."""
    return targets.read_targets(bpy.context, scene or bpy.context.scene, [ob], np.atleast_1d(frames),
                                progress)[ob].maps


def world_to_location(ob, world: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Location channel values (n, 3) that put the object's origin at ``world`` (n, 3)
    under basis-to-world maps ``parents`` ((n or 1), 4, 4); delta location removed."""
    try:
        return channels.location_from_world(world, parents, ob.delta_location)
    except ValueError:
        raise SplineMotionError(f"the parent of {ob.name} has zero scale: no location can place the object") from None


def location_to_world(ob, location: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """World positions (n, 3) of location channel values (n, 3) (delta location added)."""
    return channels.location_to_world(location, parents, ob.delta_location)


EULER_MODES = channels.EULER_MODES


def delta_rotation_quaternion(ob) -> np.ndarray:
    """The object's delta rotation as a quaternion (4,) (R_basis = R_delta @ R_channels)."""
    return channels.delta_quaternion(ob.rotation_mode, ob.delta_rotation_euler, ob.delta_rotation_quaternion)


def world_rotation_to_channels(ob, world_q: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Quaternions (n, 4) for the rotation channels that give the object the world
    orientations ``world_q`` (n, 4) under basis-to-world maps ``parents``; refuses
    mirrored objects and parents that mirror, shear or scale unevenly."""
    return targets.Target(ob, parents).channel_quaternions(world_q)


def rotation_channel_values(ob, quats: np.ndarray, reference=None) -> tuple[str, np.ndarray]:
    """The object's own rotation channel and its values for quaternions (n, 4),
    continuous from ``reference`` (values of that channel), by default the value its
    F-curves give at the current frame (the property's value where it has none)."""
    path = targets.rotation_path(ob.rotation_mode)
    if reference is None:
        reference = np.array(getattr(ob, path), dtype=float)
    return channels.rotation_values(quats, ob.rotation_mode, reference)
