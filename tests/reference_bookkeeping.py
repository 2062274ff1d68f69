"""The MuJoCo scene's per-substep honesty bookkeeping as it was written before the lean rewrite (commit
3f6ed12: ``MujocoScene._contacts`` and its helpers, ``contacts.measure_substep``, ``honesty.axial_speed``
and ``rotation_explained``), kept verbatim in substance as the reference ``tests/test_substeps.py`` checks
``sim/mujoco/substeps.SubstepMeter`` against. Straightforward numpy over a ``Contacts`` record: slow, clear.
"""

from __future__ import annotations

import numpy as np

from vtao_lib.sim.contacts import Contacts, rigid_point_velocity
from vtao_lib.sim.honesty import HonestyTracker

NOT_KICKED = np.zeros(2, bool)


def hand_bottle_pairs(scene) -> tuple[np.ndarray, np.ndarray]:
    """[n, 3] (contact id, hand geom, bottle geom) and distances [n]: the scene's own, unchanged since."""
    return scene._hand_bottle_pairs()


def normal_forces(scene, ids: np.ndarray) -> np.ndarray:
    d = scene.d
    return d.efc_force[d.contact.efc_address[ids]]


def point_velocities(scene, bodies: np.ndarray, points: np.ndarray) -> np.ndarray:
    cvel, com, root, out = scene.d.cvel, scene.d.subtree_com, scene.m.body_rootid, []
    for body, (px, py, pz) in zip(bodies.tolist(), points.tolist(), strict=True):
        wx, wy, wz, vx, vy, vz = cvel[body].tolist()
        cx, cy, cz = com[root[body]].tolist()
        out.append(rigid_point_velocity((vx, vy, vz), (wx, wy, wz), (px - cx, py - cy, pz - cz)))
    return np.array(out)


def contacts(scene, moving: bool) -> Contacts | None:
    pairs, dist = hand_bottle_pairs(scene)
    if not len(pairs):
        return None
    ids, hand, part = pairs.T
    position = scene.d.contact.pos[ids]  # [n, 3]
    on_cap = scene.geom_on_cap[part]  # [n]
    velocity = np.zeros(position.shape)
    if moving and on_cap.any():
        velocity[on_cap] = point_velocities(scene, scene.m.geom_bodyid[hand[on_cap]], position[on_cap])
    return Contacts(
        scene.geom_side[hand] - 1,
        scene.geom_link[hand],
        on_cap,
        position,
        velocity,
        normal_forces(scene, ids),
        np.maximum(-dist, 0.0),
    )


def cap_speed(scene) -> float:
    speed = float(scene.d.qvel[scene.cap_dadr])
    if scene.stage == 2:
        speed += float(scene.d.qvel[scene.free_dadr + 5])
    return speed


def kicked(scene) -> np.ndarray:
    hand_dadr = np.stack([scene.right.dadr, scene.left.dadr])  # [2, 24]
    return np.abs(scene.d.qvel[hand_dadr]).max(axis=1) > scene.cfg.honesty.max_hand_joint_speed


def cap_axis(scene) -> tuple[np.ndarray, np.ndarray]:
    d, body = scene.d, scene.bottle_body
    rot = d.xmat[body].reshape(3, 3)
    return d.xpos[body] + rot @ scene.bottle.cap_joint_xyz, rot[:, 2].copy()


def hand_hand_force(scene) -> float:
    d, side = scene.d, scene.geom_side.tolist()
    if not d.ncon:
        return 0.0
    ids = [k for k, (g1, g2) in enumerate(d.contact.geom.tolist()) if side[g1] * side[g2] == 2]
    return float(normal_forces(scene, np.array(ids, int)).sum()) if ids else 0.0


def axial_speed(points, velocities, axis_point, axis) -> np.ndarray:
    (ax, ay, az), (ox, oy, oz) = np.asarray(axis).tolist(), np.asarray(axis_point).tolist()
    out = []
    rows = zip(np.asarray(points).tolist(), np.asarray(velocities).tolist(), strict=True)
    for (px, py, pz), (vx, vy, vz) in rows:
        rx, ry, rz = px - ox, py - oy, pz - oz
        along = rx * ax + ry * ay + rz * az
        rx, ry, rz = rx - along * ax, ry - along * ay, rz - along * az
        r2 = rx * rx + ry * ry + rz * rz
        turning = ax * (ry * vz - rz * vy) + ay * (rz * vx - rx * vz) + az * (rx * vy - ry * vx)
        out.append(0.0 if r2 <= 1e-10 else turning / r2)
    return np.array(out)


def rotation_explained(d_theta, cap_speed, contact_speeds, tolerance) -> bool:
    if contact_speeds.size == 0:
        return False
    if d_theta >= 0.0:
        return bool(np.any(contact_speeds >= cap_speed - tolerance))
    return bool(np.any(contact_speeds <= cap_speed + tolerance))


def measure_substep(scene, d_theta: float, tracker: HonestyTracker, link_forces: np.ndarray) -> bool:
    """One substep recorded as ``MujocoScene.step`` did before the rewrite; returns c_flag."""
    moving = abs(d_theta) > 1e-9
    speed = cap_speed(scene)
    found = contacts(scene, moving)
    kick = kicked(scene) if moving else NOT_KICKED
    axis_point, axis = cap_axis(scene) if moving else (None, None)
    c_flag = False
    if found is None:
        tracker.record(d_theta, abs(d_theta) <= 1e-9, 0.0, 0.0, speed)
    else:
        side, on_cap, force = found.side.tolist(), found.on_cap.tolist(), found.normal_force.tolist()
        for s, link, f in zip(side, found.link.tolist(), force, strict=True):
            link_forces[s, link] += f
        explained = False
        if moving:
            driven = [k for k, (s, cap) in enumerate(zip(side, on_cap, strict=True)) if cap and not kick[s]]
            if driven:
                speeds = axial_speed(found.position[driven], found.velocity[driven], axis_point, axis)
                explained = rotation_explained(d_theta, speed, speeds, scene.cfg.honesty.slip_tolerance)
        tracker.record(
            d_theta, explained or abs(d_theta) <= 1e-9, max(found.penetration.tolist()), max(force), speed
        )
        c_flag = any(cap and s == 0 for s, cap in zip(side, on_cap, strict=True))
    tracker.record_hand_contact(hand_hand_force(scene))
    return c_flag
