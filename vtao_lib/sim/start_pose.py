"""Jittered starts that keep each seed's noise: what a reset draws, and how a penetration changes it.

A reset draws one noise vector from its generator (:func:`draw_start_noise`: the right hand's 24 joints, the
left hand's 24, the left base's x, y, z) and poses both hands at their pre-grasps plus it. Where a hand link
then lies inside the bottle, :func:`settle_start` changes only the noise of the joints that carry it (its
chain from the hand's root, and the left base for a left link): first reversed (a joint that pushed the link
in then draws it out as far), then drawn again from the seed's generator, up to ``RESET_TRIES`` poses;
every other joint keeps the seed's noise. Should no pose be clear, the start is the one that puts no link
deeper than the pre-grasps do (the pinch's thumb tip and the wrap's thumb base sink 0-2.7 mm into the MuJoCo
cap and body), or the nearest to it with the hands that still do at their pre-grasps.

Redrawing the whole noise instead, and falling back to the noise-free pre-grasps after 10 penetrating draws,
gave 26 of 60 resets (the default profile's pinch and wrap, 6 seeds x 10 seen bottles, either stage) one
shared start per bottle: their episodes were the same deterministic one. With 30 poses all 60 start clear
and distinct, on both backends (``tests/test_start_pose.py``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from vtao_lib.assets.hand_model import JOINT_NAMES, LINK_NAMES, hand_links

RESET_TRIES = 30  # poses before the fallback (a pose and its check: 0.2 ms on MuJoCo, 0.9 ms on PyBullet)
DEPTH_TOLERANCE = 1e-4  # m the fallback may put a link deeper than its pre-grasp (1/50 of the gate's 5 mm)
N_JOINTS = len(JOINT_NAMES)  # 24 per hand
RIGHT_JOINTS = slice(0, N_JOINTS)
LEFT_JOINTS = slice(N_JOINTS, 2 * N_JOINTS)
LEFT_BASE = slice(2 * N_JOINTS, 2 * N_JOINTS + 3)  # the base's x, y, z slides (m)
NOISE_SIZE = LEFT_BASE.stop  # 51
Link = tuple[int, int]  # (side: 0 right, 1 left; index into LINK_NAMES)


def draw_start_noise(rng: np.random.Generator, joint_noise: float, base_noise: float) -> np.ndarray:
    """[51] uniform noise: right joints, left joints (+- ``joint_noise`` rad), left base x, y, z (+-
    ``base_noise`` m), drawn in that order."""
    right = rng.uniform(-joint_noise, joint_noise, size=N_JOINTS)
    left = rng.uniform(-joint_noise, joint_noise, size=N_JOINTS)
    base = rng.uniform(-base_noise, base_noise, size=3)
    return np.concatenate([right, left, base])


def _chain_masks() -> np.ndarray:
    """[2, 25, 51] bool: for each side (right, left) and link (``LINK_NAMES``), the noise components that
    move it: the joints from the hand's root to the link, and the left base for every left link."""
    links = hand_links("right")  # the left hand mirrors the same tree
    by_name = {link.name: link for link in links}
    masks = np.zeros((2, len(LINK_NAMES), NOISE_SIZE), bool)
    for k, link in enumerate(links):
        node = link
        while node.joint is not None:
            j = JOINT_NAMES.index(node.joint)
            masks[0, k, RIGHT_JOINTS.start + j] = masks[1, k, LEFT_JOINTS.start + j] = True
            node = by_name[node.parent]
        masks[1, k, LEFT_BASE] = True
    return masks


CHAINS = _chain_masks()
HANDS = CHAINS.any(axis=1)  # [2, 51] each hand's components


def settle_start(
    noise: np.ndarray,
    redraw: Callable[[], np.ndarray],
    pose: Callable[[np.ndarray], None],
    penetration: Callable[[], dict[Link, float]],
    tries: int = RESET_TRIES,
) -> np.ndarray:
    """The offsets [51] of the start, posed: the pre-grasps plus ``noise`` [51], changed on the chains of
    links inside the bottle until none is (reversed, then ``redraw()``: [51] new noise from the seed's
    generator); after ``tries`` poses without a clear one, :func:`_fallback`'s.

    ``pose(offsets)`` poses both hands at the pre-grasps plus ``offsets`` [51]; ``penetration()`` maps each
    posed hand link inside the bottle to its depth (m)."""
    offsets, changed, tried = noise.copy(), np.zeros(NOISE_SIZE, bool), []
    if not noise.any():  # a noise-free profile: the pre-grasps themselves, with nothing to change
        pose(offsets)
        return offsets
    for _ in range(tries):
        pose(offsets)
        depths = penetration()
        if not depths:
            return offsets
        tried.append((offsets, depths))
        moved = CHAINS[tuple(zip(*depths, strict=True))].any(axis=0)  # once, however many links of a chain
        offsets = _changed_chains(offsets, moved, changed, redraw)
        changed |= moved
    return _fallback(tried, pose, penetration)


def _changed_chains(offsets: np.ndarray, moved: np.ndarray, changed: np.ndarray, redraw) -> np.ndarray:
    """``offsets`` [51] with its ``moved`` [51] components reversed, or drawn again where they were
    ``changed`` [51] before."""
    out = np.where(moved, -offsets, offsets)
    again = moved & changed
    if again.any():
        out[again] = redraw()[again]
    return out


def _fallback(
    tried: list[tuple[np.ndarray, dict[Link, float]]],
    pose: Callable[[np.ndarray], None],
    penetration: Callable[[], dict[Link, float]],
) -> np.ndarray:
    """The tried offsets [51] (with their depths) whose deepest link is least deeper than at the pre-grasps,
    with the hands that still put a link deeper (beyond ``DEPTH_TOLERANCE``) at their pre-grasps; posed."""
    pose(np.zeros(NOISE_SIZE))
    allowed = penetration()  # the pre-grasps' own depths

    def excess(depths: dict[Link, float]) -> dict[Link, float]:
        return {key: depth - allowed.get(key, 0.0) for key, depth in depths.items()}

    offsets, depths = min(tried, key=lambda pair: max(excess(pair[1]).values()))
    deeper = [side for (side, _), e in excess(depths).items() if e > DEPTH_TOLERANCE]
    if deeper:
        offsets = np.where(HANDS[deeper].any(axis=0), 0.0, offsets)
    pose(offsets)
    return offsets
