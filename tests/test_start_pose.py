"""Jittered starts: each seed keeps its noise (reversed or drawn again only on the chains of links that would
start inside the bottle), every evaluation seed starts its own episode clear of the bottle on both backends
and stages, and the evaluation's run record counts the distinct starts."""

import csv
import dataclasses
import json
import subprocess

import numpy as np
import pytest

from vtao_lib.assets.hand_model import JOINT_NAMES, LINK_NAMES
from vtao_lib.config import load_config
from vtao_lib.eval.protocol import COLUMNS, episode_seed, run_episode, start_digest, write_rows
from vtao_lib.provenance import REPO
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.start_pose import (
    LEFT_BASE,
    LEFT_JOINTS,
    NOISE_SIZE,
    RESET_TRIES,
    RIGHT_JOINTS,
    draw_start_noise,
    settle_start,
)

FF_DISTAL = (0, LINK_NAMES.index("ffdistal"))  # the right first finger's tip
# What moves it: the right wrist (WRJ1, WRJ0) and the first finger (FFJ3 ... FFJ0), the first 6 joints.
FF_CHAIN = np.zeros(NOISE_SIZE, bool)
FF_CHAIN[[JOINT_NAMES.index(j) for j in ("WRJ1", "WRJ0", "FFJ3", "FFJ2", "FFJ1", "FFJ0")]] = True
FFJ0 = JOINT_NAMES.index("FFJ0")
SEEDS = range(6)  # episodes per bottle, as the evaluation numbers their reset seeds
SEEN = range(10)


def _noise() -> np.ndarray:
    return draw_start_noise(np.random.default_rng(3), 0.05, 0.01)


def _redraws():
    """The seed's next draws: from a generator of its own, and the same sequence again to check against."""
    mine, check = np.random.default_rng(9), np.random.default_rng(9)
    return (lambda: draw_start_noise(mine, 0.05, 0.01)), (lambda: draw_start_noise(check, 0.05, 0.01))


class FakeHands:
    """Poses are offsets; ``depth(offsets)`` gives the first finger's tip depth in the bottle (m)."""

    def __init__(self, depth):
        self.depth, self.poses = depth, []

    def pose(self, offsets: np.ndarray) -> None:
        self.poses.append(offsets.copy())

    def penetration(self) -> dict:
        depth = self.depth(self.poses[-1])
        return {FF_DISTAL: depth} if depth > 0.0 else {}

    def settle(self, noise: np.ndarray, redraw) -> np.ndarray:
        start = settle_start(noise, redraw, self.pose, self.penetration)
        np.testing.assert_array_equal(self.poses[-1], start)  # the start is the last pose
        return start


def test_the_noise_is_drawn_right_hand_left_hand_base():
    noise, rng = _noise(), np.random.default_rng(3)
    np.testing.assert_array_equal(noise[RIGHT_JOINTS], rng.uniform(-0.05, 0.05, 24))
    np.testing.assert_array_equal(noise[LEFT_JOINTS], rng.uniform(-0.05, 0.05, 24))
    np.testing.assert_array_equal(noise[LEFT_BASE], rng.uniform(-0.01, 0.01, 3))


def test_a_clear_start_keeps_the_whole_noise():
    hands = FakeHands(lambda offsets: 0.0)
    np.testing.assert_array_equal(hands.settle(_noise(), _redraws()[0]), _noise())
    assert len(hands.poses) == 1


def test_without_noise_the_start_is_the_pre_grasp_even_where_it_sinks_a_link():
    hands = FakeHands(lambda offsets: 0.002)
    np.testing.assert_array_equal(hands.settle(np.zeros(51), _redraws()[0]), 0.0)
    assert len(hands.poses) == 1


def test_a_link_pushed_in_has_its_chain_reversed_and_the_rest_kept():
    """Depth 0.1 x FFJ0's offset (m per rad): the seed's FFJ0 noise pushes the tip in, its reverse draws it
    out; only the tip's chain is reversed."""
    noise = _noise()
    noise[FFJ0] = 0.04
    hands = FakeHands(lambda offsets: 0.1 * offsets[FFJ0])
    start = hands.settle(noise, _redraws()[0])
    np.testing.assert_array_equal(start[FF_CHAIN], -noise[FF_CHAIN])
    np.testing.assert_array_equal(start[~FF_CHAIN], noise[~FF_CHAIN])
    assert len(hands.poses) == 2


def test_a_link_in_either_way_has_its_chain_drawn_again_until_it_clears():
    """In whenever |FFJ0| > 0.02 rad: 0.04 and its reverse are in; the chain takes the first of the seed's
    next draws with |FFJ0| <= 0.02, the rest of the noise stays."""
    noise = _noise()
    noise[FFJ0] = 0.04
    hands = FakeHands(lambda offsets: 0.01 if abs(offsets[FFJ0]) > 0.02 else 0.0)
    redraw, check = _redraws()
    start = hands.settle(noise, redraw)
    draws = [check() for _ in range(len(hands.poses) - 2)]
    assert [abs(d[FFJ0]) <= 0.02 for d in draws] == [False] * (len(draws) - 1) + [True]
    np.testing.assert_array_equal(start[FF_CHAIN], draws[-1][FF_CHAIN])
    np.testing.assert_array_equal(start[~FF_CHAIN], noise[~FF_CHAIN])


def test_without_a_clear_pose_the_start_is_the_one_no_deeper_than_the_pre_grasp():
    """2 mm deep at the pre-grasp whatever FFJ0 (the pinch's thumb in its cap), deeper where FFJ0 > 0: the
    seed's 0.04 rad puts the tip 4 mm deeper, its reverse leaves it at the pre-grasp's 2 mm, and no draw
    clears it: after 30 poses the start is the reversed one, the rest of the noise kept."""
    noise = _noise()
    noise[FFJ0] = 0.04
    hands = FakeHands(lambda offsets: 0.002 + 0.1 * max(offsets[FFJ0], 0.0))
    start = hands.settle(noise, _redraws()[0])
    assert len(hands.poses) == RESET_TRIES + 2  # then the pre-grasp (its own depths) and the start
    np.testing.assert_array_equal(start[FF_CHAIN], -noise[FF_CHAIN])
    np.testing.assert_array_equal(start[~FF_CHAIN], noise[~FF_CHAIN])


def test_a_link_deeper_at_any_noise_starts_its_hand_at_the_pre_grasp_the_other_keeps_its_noise():
    noise = _noise()
    hands = FakeHands(lambda offsets: 0.01 if offsets[FF_CHAIN].any() else 0.0)
    start = hands.settle(noise, _redraws()[0])
    np.testing.assert_array_equal(start[RIGHT_JOINTS], 0.0)
    np.testing.assert_array_equal(start[24:], noise[24:])


@pytest.fixture(scope="module")
def default_config():
    """The default profile: the pinch and the wrap pre-grasps (their pre-grasps sink the thumbs 0-2.7 mm)."""
    return load_config()


@pytest.mark.parametrize("backend", ["mujoco", "pybullet"])
@pytest.mark.parametrize("stage", [1, 2])
def test_every_evaluation_seed_starts_its_own_episode_clear_of_the_bottle(default_config, backend, stage):
    """6 seeds x 10 seen bottles: 60 distinct starts, none with a hand at its pre-grasp (which sink the
    thumbs into the bottle on MuJoCo) or a link inside the bottle."""
    cfg = dataclasses.replace(default_config, env=dataclasses.replace(default_config.env, backend=backend))
    env = BimanualBottleCapEnv(stage=stage, obs_keys=("joint_pos",), config=cfg)
    scene, starts = env.scene, set()
    try:
        for bottle in SEEN:
            for e in SEEDS:
                _, info = env.reset(seed=episode_seed(0, bottle, e), options={"bottle": bottle})
                start = np.array(info["start_state"])  # [54] right joints, left joints, left base
                (right_home, _), (left_home, _) = scene.right_home(), scene.left_home()
                assert not np.array_equal(start[:24], right_home), (bottle, e)
                assert not np.array_equal(start[24:48], left_home), (bottle, e)
                assert scene._link_penetration() == {}, (bottle, e)
                starts.add((bottle, start.tobytes()))
    finally:
        env.close()
    assert len(starts) == len(SEEN) * len(SEEDS)


class StillPolicy:
    def act(self, obs) -> np.ndarray:
        return np.zeros(46)


def test_an_evaluation_episode_carries_its_starts_digest(default_config):
    cfg = dataclasses.replace(default_config, env=dataclasses.replace(default_config.env, episode_length=2))
    env = BimanualBottleCapEnv(stage=1, obs_keys=("joint_pos",), config=cfg)
    try:
        summaries = [run_episode(env, StillPolicy(), episode_seed(0, 3, e), 3) for e in (0, 1, 0)]
        _, info = env.reset(seed=episode_seed(0, 3, 1), options={"bottle": 3})
    finally:
        env.close()
    starts = [s["start"] for s in summaries]
    assert starts[1] == start_digest(info["start_state"]) and starts[0] == starts[2] != starts[1]
    assert not any(s["physics_error"] for s in summaries)


def _row(bottle: int, episode: int, factor: int, start: str, physics_error: bool = False) -> dict:
    row = dict.fromkeys(COLUMNS, 0.0)
    row.update(method="VTAO", seed=0, bottle=bottle, split="seen", episode=episode, substeps_factor=factor)
    return {**row, "success": False, "honest_success": False, "start": start, "physics_error": physics_error}


def test_the_run_record_counts_distinct_starts_and_physics_errors(tmp_path, default_config):
    """Bottle 0's two episodes share a start (a duplicate), bottle 1's differs; the finer step replays
    bottle 0's first seed (the same start, counted apart); one episode was a physics error."""
    rows = [
        _row(0, 0, 1, "a"), _row(0, 1, 1, "a"), _row(1, 0, 1, "a", physics_error=True), _row(0, 0, 2, "a"),
    ]  # fmt: skip
    write_rows(rows, tmp_path / "0.csv", default_config)
    record = json.loads((tmp_path / "0.json").read_text())
    assert record["substeps_factors"] == {
        "1": {"episodes": 3, "distinct_starts": 2},
        "2": {"episodes": 1, "distinct_starts": 1},
    }
    assert record["episodes"] == 4 and record["physics_errors"] == 1
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True)
    assert record["commit"].removesuffix("+dirty") == head.stdout.strip()  # the commit, never "unknown"
    with open(tmp_path / "0.csv") as f:
        assert tuple(next(csv.reader(f))) == COLUMNS  # the CSV's contract is unchanged
