"""Nothing silent in the physics: the run-time bounds past which an episode is a physics error.

The honesty gate reads the hands' contacts; a simulation can also fail where no hand is: a cap that
overlaps its body, a bottle driven into the table, a body flung off by the solver. Once per control step
the env reads, beside the non-finite check, every contact that is not a hand's on the bottle or on the
other hand (bottle-table, hand-table, cap-body, ...: :meth:`TaskScene.other_contacts`, the state at the
step's end), every body's speed (:meth:`TaskScene.body_speeds`, the same state) and the cap's largest
speed about its axis over the step's substeps (the honesty bookkeeping measures it each substep). Past a
bound of ``env.physics_bounds`` (each with its physical reference in the profile), the step is a physics
error: the episode ends, counts as no success, and names the bodies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from vtao_lib.config import PhysicsBoundsConfig
    from vtao_lib.sim.backend import TaskScene

CAP = "cap"  # the body whose spin about its axis is judged by ``max_cap_speed``, not the angular bound
NON_FINITE = "a non-finite physics state"


@dataclass(frozen=True)
class Breach:
    """One bound passed: the bodies involved and what was measured, in words."""

    bodies: tuple[str, ...]
    what: str


def physics_breaches(scene: TaskScene, cap_speed: float, bounds: PhysicsBoundsConfig) -> list[Breach]:
    """The bounds the scene's state passes now; ``cap_speed`` (rad/s) the cap's largest over the step."""
    names, linear, angular = scene.body_speeds()
    return [
        *contact_breaches(scene.other_contacts(), bounds.max_other_contact_force),
        *speed_breaches(names, linear, angular, bounds),
        *cap_breaches(cap_speed, bounds.max_cap_speed),
    ]


def contact_breaches(contacts: list[tuple[str, str, float]], bound: float) -> list[Breach]:
    """One breach per pair of bodies whose largest contact normal force (N) is above ``bound``; ``contacts``
    lists (body, body, normal force) per contact point."""
    largest: dict[tuple[str, str], float] = {}
    for first, second, force in contacts:
        pair = tuple(sorted((first, second)))
        largest[pair] = max(largest.get(pair, 0.0), force)
    return [
        Breach(pair, f"{pair[0]}-{pair[1]} contact {force:.3g} N > {bound:g} N")
        for pair, force in sorted(largest.items())
        if force > bound
    ]


def speed_breaches(
    names: list[str], linear: np.ndarray, angular: np.ndarray, bounds: PhysicsBoundsConfig
) -> list[Breach]:
    """One breach per body (``names`` [n]) faster than a bound: linear speed [n] (m/s) of its centre of mass,
    angular speed [n] (rad/s; the cap's spin is the cap bound's)."""
    out = []
    for name, v, w in zip(names, linear.tolist(), angular.tolist(), strict=True):
        if v > bounds.max_body_speed:
            out.append(Breach((name,), f"{name} at {v:.3g} m/s > {bounds.max_body_speed:g} m/s"))
        if name != CAP and w > bounds.max_body_angular_speed:
            out.append(Breach((name,), f"{name} at {w:.3g} rad/s > {bounds.max_body_angular_speed:g} rad/s"))
    return out


def cap_breaches(cap_speed: float, bound: float) -> list[Breach]:
    """The cap turning faster than ``bound`` (rad/s) about its axis."""
    if abs(cap_speed) > bound:
        return [Breach((CAP,), f"{CAP} turning at {abs(cap_speed):.3g} rad/s > {bound:g} rad/s")]
    return []


def describe(breaches: list[Breach]) -> tuple[str, list[str]]:
    """The cause in words ("" for none) and the bodies involved, sorted."""
    cause = "; ".join(b.what for b in breaches)
    return cause, sorted({body for b in breaches for body in b.bodies})
