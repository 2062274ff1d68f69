"""Contact depth between glove sensor sites (spheres) and a bottle (z-aligned cylinders in its frame).

The tactile glove reads a voltage that grows with how far a sensor is pressed into the object; here the
press is the overlap of a sensor's sphere with the bottle's collision cylinders (the RL bottle's own
collision geometry, so the capture and the simulator agree on the shape).
"""

from __future__ import annotations

import numpy as np

from vtao_lib.assets.bottles import Bottle, CollisionCylinder


def bottle_cylinders(bottle: Bottle) -> np.ndarray:
    """(C, 3) [radius, z_min, z_max] of the body's collision cylinders and the cap, in the bottle frame."""
    body = bottle.body_collision or (CollisionCylinder(bottle.body_radius, 0.0, bottle.body_height),)
    cap_z = float(bottle.cap_joint_xyz[2])
    rows = [(c.radius, c.z_min, c.z_max) for c in body] + [
        (bottle.cap_radius, cap_z, cap_z + bottle.cap_height)
    ]
    return np.array(rows)


def cylinder_signed_distance(points: np.ndarray, cylinders: np.ndarray) -> np.ndarray:
    """Signed distance (m, negative inside) of points (..., 3) to the union of cylinders (C, 3) -> (...,)."""
    radial = np.linalg.norm(points[..., None, :2], axis=-1) - cylinders[:, 0]  # (..., C)
    axial = np.maximum(cylinders[:, 1] - points[..., None, 2], points[..., None, 2] - cylinders[:, 2])
    outside = np.hypot(np.maximum(radial, 0.0), np.maximum(axial, 0.0))  # (..., C)
    inside = np.minimum(np.maximum(radial, axial), 0.0)  # (..., C)
    return np.min(outside + inside, axis=-1)


def press_depth(centres: np.ndarray, radii: np.ndarray, cylinders: np.ndarray) -> np.ndarray:
    """How far each sensor sphere (centres (..., K, 3), radii (K,)) overlaps the bottle -> (..., K), >= 0."""
    return np.maximum(radii - cylinder_signed_distance(centres, cylinders), 0.0)
