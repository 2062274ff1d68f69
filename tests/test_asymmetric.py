"""The asymmetric critic: its extra inputs reach the value networks and never the policy."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.env_util import DummyVecEnv

from vtao_lib.rl.asymmetric import AsymmetricActorCriticPolicy, AsymmetricSACPolicy, SubsetExtractor


class _DictEnv:
    """A tiny Dict-observation env: 'state' [3] for everyone, 'cap_state' [2] for critics only."""

    observation_space = spaces.Dict(
        {"state": spaces.Box(-1, 1, (3,), np.float32), "cap_state": spaces.Box(-1, 1, (2,), np.float32)}
    )
    action_space = spaces.Box(-1, 1, (2,), np.float32)


def _random_env_class(space: spaces.Dict):
    """A gymnasium env class observing random samples of ``space``, with a [2] action."""
    import gymnasium as gym

    class Env(gym.Env):
        observation_space, action_space = space, spaces.Box(-1, 1, (2,), np.float32)

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            return self.observation_space.sample(), {}

        def step(self, action):
            return self.observation_space.sample(), 0.0, False, False, {}

    return Env


def _gym_env():
    return _random_env_class(_DictEnv.observation_space)()


def _obs(cap: float) -> dict[str, th.Tensor]:
    return {"state": th.tensor([[0.1, -0.2, 0.3]]), "cap_state": th.tensor([[cap, -cap]])}


def test_subset_extractor_concatenates_the_chosen_keys_in_order():
    ext = SubsetExtractor(_DictEnv.observation_space, ("state",))
    assert ext.features_dim == 3
    np.testing.assert_allclose(ext(_obs(0.9)).numpy(), [[0.1, -0.2, 0.3]], rtol=1e-6)
    assert SubsetExtractor(_DictEnv.observation_space, ("cap_state", "state")).features_dim == 5


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_critic_only_inputs_move_the_value_and_never_the_action(algo):
    venv = DummyVecEnv([_gym_env])
    if algo == "ppo":
        model = PPO(AsymmetricActorCriticPolicy, venv, n_steps=8, batch_size=8, seed=0, device="cpu")
        policy = model.policy
        assert policy.pi_features_extractor.keys == ("state",)
        assert policy.vf_features_extractor.keys == ("cap_state", "state")

        def value(obs):
            return policy.predict_values(obs)
    else:
        model = SAC(AsymmetricSACPolicy, venv, learning_starts=0, batch_size=8, seed=0, device="cpu")
        policy = model.policy
        assert policy.actor.features_extractor.keys == ("state",)
        assert policy.critic.features_extractor.keys == ("cap_state", "state")
        assert policy.critic_target.features_extractor.keys == ("cap_state", "state")

        def value(obs):
            return policy.critic(obs, th.zeros(1, 2))[0]

    with th.no_grad():
        a, b = policy._predict(_obs(-0.8), deterministic=True), policy._predict(_obs(0.8), deterministic=True)
        th.testing.assert_close(a, b)  # the policy never sees cap_state
        assert not th.allclose(value(_obs(-0.8)), value(_obs(0.8)))  # the critic does
    model.learn(16)  # and both train


def test_a_checkpoint_loads_after_its_policy_module_moved(tmp_path):
    """The zip pickles the policy class by module path; ``load_learner`` takes the class from the config,
    so a checkpoint saved before a move of the code (here: a module path that no longer exists) loads."""
    import base64
    import zipfile

    from vtao_lib.config import load_config
    from vtao_lib.rl.learners import load_learner

    lc = load_config("config/study/asym_explained_ppo_mujoco.yaml").learnability
    model = PPO(AsymmetricActorCriticPolicy, DummyVecEnv([_gym_env]), n_steps=8, batch_size=8, device="cpu")
    model.save(tmp_path / "model.zip")
    moved = tmp_path / "moved.zip"
    with zipfile.ZipFile(tmp_path / "model.zip") as old, zipfile.ZipFile(moved, "w") as new:
        for item in old.infolist():
            data = old.read(item)
            if item.filename == "data":
                # the same length, so the pickle stays valid and names a module that does not exist
                here, gone = b"vtao_lib.rl.asymmetric", b"vtao_lib.go.asymmetric"
                text = data.decode()
                start = text.index('":serialized:": "', text.index('"policy_class"')) + len(
                    '":serialized:": "'
                )
                end = text.index('"', start)
                pickled = base64.b64decode(text[start:end])
                assert here in pickled
                data = (
                    text[:start] + base64.b64encode(pickled.replace(here, gone)).decode() + text[end:]
                ).encode()
            new.writestr(item, data)
    with pytest.raises(ModuleNotFoundError):
        PPO.load(moved, device="cpu")
    loaded = load_learner(moved, lc)
    assert type(loaded.policy) is AsymmetricActorCriticPolicy
    for a, b in zip(model.policy.parameters(), loaded.policy.parameters(), strict=True):
        assert th.equal(a, b)


def test_a_methods_extractor_serves_both_networks_with_the_keys_it_does_not_read_after_it():
    """With Base+Obj's extractor (phi(P) [p] + object_state [9]): the actor's features are that extractor's
    then the gait phase [3]; the critic's the same then cap_state [4] after the phase; cap_state never
    moves the action."""
    from vtao_lib.rl.policies import ProprioExtractor

    space = spaces.Dict(
        {
            "joint_pos": spaces.Box(-1, 1, (48,), np.float32),
            "joint_vel": spaces.Box(-1, 1, (48,), np.float32),
            "object_state": spaces.Box(-1, 1, (9,), np.float32),
            "gait_phase": spaces.Box(-1, 1, (3,), np.float32),
            "cap_state": spaces.Box(-1, 1, (4,), np.float32),
        }
    )

    kwargs = {"features_extractor_class": ProprioExtractor, "features_extractor_kwargs": {"proprio_dim": 8}}
    env = _random_env_class(space)
    model = PPO(
        AsymmetricActorCriticPolicy, DummyVecEnv([env]), n_steps=8, batch_size=8, policy_kwargs=kwargs
    )
    actor, critic = model.policy.pi_features_extractor, model.policy.vf_features_extractor
    for extractor, appended in ((actor, ("gait_phase",)), (critic, ("cap_state", "gait_phase"))):
        assert type(extractor.method) is ProprioExtractor and extractor.extra.keys == appended
        assert set(extractor.method._observation_space.spaces) == {"joint_pos", "joint_vel", "object_state"}
    assert actor.features_dim == 8 + 9 + 3 and critic.features_dim == 8 + 9 + 4 + 3

    rng = np.random.default_rng(0)
    obs = {key: th.as_tensor(rng.uniform(-1, 1, (1, *s.shape)), dtype=th.float32) for key, s in space.items()}
    other = {**obs, "cap_state": -obs["cap_state"]}
    with th.no_grad():
        features = critic(obs)  # [1, 17 + 4 + 3]
        th.testing.assert_close(features[:, :17], critic.method(obs))
        th.testing.assert_close(features[:, 17:], th.cat([obs["cap_state"], obs["gait_phase"]], dim=1))
        th.testing.assert_close(actor(obs)[:, 17:], obs["gait_phase"])
        a, b = (
            model.policy._predict(obs, deterministic=True),
            model.policy._predict(other, deterministic=True),
        )
        th.testing.assert_close(a, b)
        assert not th.allclose(model.policy.predict_values(obs), model.policy.predict_values(other))
    model.learn(16)


def test_without_a_design_key_the_actor_has_the_methods_extractor_alone():
    """Base+Obj on an arm without a gait (no ``gait_phase``): the actor's features are the method's
    extractor's own, phi(P) [8] + object_state [9]; the critic's that then cap_state [4]."""
    from vtao_lib.rl.policies import ProprioExtractor

    space = spaces.Dict(
        {
            "joint_pos": spaces.Box(-1, 1, (48,), np.float32),
            "joint_vel": spaces.Box(-1, 1, (48,), np.float32),
            "object_state": spaces.Box(-1, 1, (9,), np.float32),
            "cap_state": spaces.Box(-1, 1, (4,), np.float32),
        }
    )
    env = _random_env_class(space)
    kwargs = {"features_extractor_class": ProprioExtractor, "features_extractor_kwargs": {"proprio_dim": 8}}
    model = PPO(
        AsymmetricActorCriticPolicy, DummyVecEnv([env]), n_steps=8, batch_size=8, policy_kwargs=kwargs
    )
    actor, critic = model.policy.pi_features_extractor, model.policy.vf_features_extractor
    assert type(actor) is ProprioExtractor and actor.features_dim == 8 + 9
    assert set(actor._observation_space.spaces) == {"joint_pos", "joint_vel", "object_state"}
    assert critic.extra.keys == ("cap_state",) and critic.features_dim == 8 + 9 + 4
    model.learn(16)
