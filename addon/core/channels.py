"""World motion to channel values and back (pure numpy, vectorized).

A target's basis (its location / rotation / scale channels, deltas included) is mapped
to world space by a 4x4 map ``P`` per frame (parents, parent-curve paths, linear
constraints): ``world = P @ basis``. Maps are arrays (n or 1, 4, 4); one map serves
every frame when nothing above the target moves. Raises ``ValueError`` on input that
no channel value can satisfy.
"""

from __future__ import annotations

import numpy as np

from .euler import from_euler, to_euler_sequence
from .quaternion import conjugate, from_matrix, make_continuous, multiply, to_axis_angle

EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


def location_from_world(world: np.ndarray, maps: np.ndarray, delta_location) -> np.ndarray:
    """Location channel values (n, 3) that put the origin at ``world`` (n, 3) under
    ``maps`` ((n or 1), 4, 4); the delta location is removed."""
    lin, off = maps[:, :3, :3], maps[:, :3, 3]
    if np.abs(np.linalg.det(lin)).min() < 1e-12:
        raise ValueError("the parent has zero scale: no location can place the object")
    inv = np.linalg.inv(lin)
    if len(inv) == 1:
        local = (world - off[0]) @ inv[0].T
    else:
        local = np.einsum("nij,nj->ni", inv, world - off)
    return local - np.asarray(delta_location, dtype=float)


def location_to_world(location: np.ndarray, maps: np.ndarray, delta_location) -> np.ndarray:
    """World positions (n, 3) of location channel values (n, 3) (delta added)."""
    loc = location + np.asarray(delta_location, dtype=float)
    return np.einsum("nij,nj->ni", maps[:, :3, :3], loc) + maps[:, :3, 3]


def delta_quaternion(mode: str, delta_euler, delta_quat) -> np.ndarray:
    """The delta rotation (4,) that Blender applies before the channels (R = R_delta R)."""
    if mode in EULER_MODES:
        return from_euler(np.asarray(delta_euler, dtype=float), mode)
    if mode == "QUATERNION":
        q = np.asarray(delta_quat, dtype=float)
        return q / np.linalg.norm(q)
    return np.array([1.0, 0.0, 0.0, 0.0])


def rotation_from_world(world_q: np.ndarray, maps: np.ndarray, delta_q: np.ndarray) -> np.ndarray:
    """Channel quaternions (n, 4) giving world orientations ``world_q`` (n, 4) under
    ``maps``; ValueError when a map mirrors, shears or scales unevenly."""
    lin = maps[:, :3, :3]
    gram = np.einsum("nji,njk->nik", lin, lin)
    scale2 = np.trace(gram, axis1=1, axis2=2) / 3.0
    if np.linalg.det(lin).min() <= 0 or np.abs(gram / scale2[:, None, None] - np.eye(3)).max() > 1e-6:
        raise ValueError("the parent mirrors, shears or scales unevenly")
    q_parent = from_matrix(lin / np.sqrt(scale2)[:, None, None])
    return multiply(conjugate(delta_q), multiply(conjugate(q_parent), world_q))


def rotation_values(quats: np.ndarray, mode: str, reference) -> tuple[str, np.ndarray]:
    """(data path, values) of the rotation channel of ``mode`` for quaternions (n, 4),
    continuous from ``reference`` (a value of that channel: quaternion sign, Euler turn
    count and axis-angle turn count continue from it)."""
    ref = np.asarray(reference, dtype=float)
    if mode == "QUATERNION":
        return "rotation_quaternion", make_continuous(quats, reference=ref)
    if mode in EULER_MODES:
        return "rotation_euler", to_euler_sequence(quats, mode, compat=ref)
    q = make_continuous(quats)
    axis, angle = to_axis_angle(q, continuous=True)
    turned = np.abs(np.sin(angle / 2)) > 1e-12  # the axis of a zero rotation carries nothing
    if turned.any():
        first = int(np.argmax(turned))
        if np.dot(axis[first], ref[1:]) < 0:  # the reference's side of the axis
            axis, angle = -axis, -angle
        # zero rotations keep the axis of the turned sample before them (the first one's before it)
        last = np.maximum.accumulate(np.where(turned, np.arange(turned.size), first))
        axis = np.where(turned[:, None], axis, axis[last])
    angle = angle + 2 * np.pi * np.round((ref[0] - angle[0]) / (2 * np.pi))
    return "rotation_axis_angle", np.column_stack([angle, axis])
