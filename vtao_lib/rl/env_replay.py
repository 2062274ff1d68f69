"""Envs put back where they were: each env keeps the record of its current episode (how it was reset and
the actions since), and a resumed run rebuilds the env's state by replaying that record.

The simulator's state is not saved as such (the MuJoCo or PyBullet scene, the bottle loaded, the design
wrappers' own state, each in its own worker process): the episode's reset, drawn from the env's RNG state
as it was before that reset, and its actions, through the same deterministic code, give it back. A digest
of the last observation checks that they did; a replay that ends elsewhere stops the resume loudly.
"""

from __future__ import annotations

import copy
import hashlib

import gymnasium as gym
import numpy as np


def observation_digest(obs: dict[str, np.ndarray]) -> str:
    """The sha256 of an observation's arrays (keys in order, dtypes and shapes included)."""
    digest = hashlib.sha256()
    for key in sorted(obs):
        value = np.ascontiguousarray(obs[key])
        digest.update(f"{key}:{value.dtype.str}:{value.shape}".encode())
        digest.update(value.tobytes())
    return digest.hexdigest()


class EpisodeRecorder(gym.Wrapper):
    """Records the current episode: the reset's seed, options and the RNG state it drew from, then every
    action; :meth:`episode_record` returns it, :meth:`replay` plays one back into a fresh env."""

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        rng = copy.deepcopy(self.unwrapped.np_random.bit_generator.state)  # what an unseeded reset draws
        obs, info = self.env.reset(seed=seed, options=options)
        self._record = {"seed": seed, "options": copy.deepcopy(options), "rng": rng, "actions": []}
        self._obs = obs
        return obs, info

    def step(self, action):
        result = self.env.step(action)
        self._record["actions"].append(np.array(action, copy=True))
        self._obs = result[0]
        return result

    def episode_record(self) -> dict:
        """The current episode so far, with the digest of its last observation."""
        if not hasattr(self, "_record"):
            raise RuntimeError("EpisodeRecorder: the env was never reset, so it has no episode to record")
        return {
            **self._record,
            "actions": list(self._record["actions"]),
            "digest": observation_digest(self._obs),
        }

    def replay(self, record: dict) -> None:
        """Reset from ``record``'s RNG state (or seed) and step its actions: the env is then where the
        recorded one was. Raises RuntimeError when the last observation differs."""
        self.unwrapped.np_random.bit_generator.state = copy.deepcopy(record["rng"])
        self.reset(seed=record["seed"], options=record["options"])
        for action in record["actions"]:
            self.step(action)
        if observation_digest(self._obs) != record["digest"]:
            raise RuntimeError(
                f"replaying {len(record['actions'])} steps of the checkpointed episode ended in another "
                "observation than the checkpoint's: the simulation is not deterministic here (another "
                "machine, library version or thread count than the run's?), so the run cannot resume exactly"
            )
