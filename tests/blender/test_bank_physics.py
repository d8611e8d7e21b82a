"""Banking with Bank Factor 1 is the physical roll of a coordinated turn (issue 12,
item 7): atan(v^2 / (g r)) with g in scene units from the scene's Unit Scale, measured
on the baked object through Blender (frame_set, matrix_world)."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest

import addon

GRAVITY = 9.80665  # m/s^2, standard gravity


@pytest.fixture
def scene(scene):
    addon.register()
    scene.frame_start, scene.frame_end = 1, 120
    return scene


def bake_on_circle(scene, radius, speed, max_bank_deg, frames=range(40, 80)):
    bpy.ops.curve.primitive_bezier_circle_add(radius=radius)
    path = bpy.context.active_object
    car = bpy.data.objects.new("Car", None)
    scene.collection.objects.link(car)
    bpy.context.view_layer.update()
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob in (car, path))
    bpy.context.view_layer.objects.active = path
    assert bpy.ops.spline_motion.bake_along_curve(orientation="BANK", bank_factor=1.0,
                                                  bank_max=math.radians(max_bank_deg), timing="SPEED",
                                                  speed=speed) == {"FINISHED"}
    leans = []
    for f in frames:
        scene.frame_set(f)
        up = np.array(car.matrix_world.to_3x3().col[2])
        leans.append(math.degrees(math.acos(min(1.0, up[2]))))
    return np.array(leans)


@pytest.mark.parametrize("unit_scale", [1.0, 0.5])
def test_bank_factor_one_is_the_physical_roll(scene, unit_scale):
    """3 units/s on a circle of radius 2, Max Bank 45: atan(v^2 / (g r)) = 24.65 degrees at
    unit scale 1 (half of Max Bank); at unit scale 0.5 a unit is half a metre, so g is
    19.6 units/s^2 and the roll 12.9 degrees."""
    scene.unit_settings.scale_length = unit_scale
    lean = bake_on_circle(scene, 2.0, 3.0, 45.0)
    want = math.degrees(math.atan(3.0**2 / (GRAVITY / unit_scale * 2.0)))
    print(f"unit scale {unit_scale}: lean {lean.min():.4f}..{lean.max():.4f} deg, atan(v^2/gr) {want:.4f}")
    # a Bezier circle is not exactly round (radius within 0.03 %): 1 % holds with room
    assert np.abs(lean - want).max() <= 0.01 * want


def test_bank_saturates_below_max_bank(scene):
    lean = bake_on_circle(scene, 2.0, 9.0, 45.0, range(10, 25))  # physical roll 76 degrees, still on the path
    assert lean.max() < 45.0 and lean.min() > 0.9 * 45.0
