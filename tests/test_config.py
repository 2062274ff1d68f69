"""Profiles load, mistakes fail with the key's full path, definitions agree, the schema copy is current."""

import copy
import json
from pathlib import Path

import pytest
import yaml

import vtao_lib.config as config_module
from vtao_lib.config import (
    DEFINITION_SECTIONS,
    Config,
    ConfigError,
    config_from_dict,
    json_schema,
    load_config,
    to_dict,
)

ROOT = Path(__file__).resolve().parents[1]
PROFILES = {name: ROOT / "config" / f"{name}.yaml" for name in ("default", "smoke", "paper", "long")}


@pytest.fixture(scope="module")
def default_data() -> dict:
    """config/default.yaml as plain data (it inherits nothing)."""
    data = yaml.safe_load(PROFILES["default"].read_text())
    assert "inherit" not in data
    return data


def _with(data: dict, path: str, value=None, *, delete: bool = False) -> dict:
    """A deep copy of data with the dotted key set to value (or deleted)."""
    out = copy.deepcopy(data)
    *parents, last = path.split(".")
    node = out
    for key in parents:
        node = node[key]
    if delete:
        del node[last]
    else:
        node[last] = value
    return out


def _get(tree: dict, dotted: str):
    for key in dotted.split("."):
        tree = tree[key]
    return tree


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_profiles_load(name):
    cfg = load_config(PROFILES[name])
    assert isinstance(cfg, Config)
    assert cfg.name == name


def test_default_profile_is_the_default_and_smoke_overrides_sizes():
    assert load_config() == load_config(PROFILES["default"])
    smoke = load_config(PROFILES["smoke"])
    assert smoke.env.episode_length == 40 and smoke.env.image_size == 64
    assert smoke.learnability.n_envs == 1
    # What smoke does not override comes from default.
    assert smoke.env.physics == load_config().env.physics


def test_default_data_validates(default_data):
    assert config_from_dict(default_data) == load_config()


def test_unknown_key_names_its_full_path(default_data):
    data = _with(default_data, "env.physics.physcs_hz", 480)
    with pytest.raises(ConfigError, match=r"'env\.physics\.physcs_hz'") as err:
        config_from_dict(data)
    assert "physics_hz" in str(err.value)  # the keys it expected
    with pytest.raises(ConfigError, match=r"'colour'"):
        config_from_dict(_with(default_data, "colour", "red"))


def test_unknown_key_in_a_profile_file(tmp_path):
    profile = tmp_path / "typo.yaml"
    profile.write_text(f"inherit: {PROFILES['default']}\nenv:\n  reward:\n    alpha6: 1.0\n")
    with pytest.raises(ConfigError, match=r"'env\.reward\.alpha6'"):
        load_config(profile)


def test_profile_inherit_merges_underneath(tmp_path):
    profile = tmp_path / "small.yaml"
    profile.write_text(f"inherit: {PROFILES['default']}\nname: small\nenv:\n  physics:\n    control_hz: 60\n")
    cfg = load_config(profile)
    assert cfg.name == "small" and cfg.env.physics.control_hz == 60
    assert cfg.env.physics.physics_hz == load_config().env.physics.physics_hz


@pytest.mark.parametrize(
    ("path", "value", "expected"),
    [
        ("env.physics.physics_hz", "fast", "integer"),
        ("env.physics.physics_hz", 480.5, "integer"),
        ("env.physics.control_hz", True, "integer"),  # a bool is not an int here
        ("env.reward.alpha1", "minus five", "number"),
        ("env.physics.hand_self_collision", "no", "boolean"),
        ("name", 3, "string"),
        ("bottles.seen", 3, "list"),
        ("env.physics", 5, "mapping"),
    ],
)
def test_wrong_type_names_key_and_expected_type(default_data, path, value, expected):
    with pytest.raises(ConfigError) as err:
        config_from_dict(_with(default_data, path, value))
    message = str(err.value)
    assert f"'{path}'" in message and expected in message


def test_int_is_accepted_for_a_float():
    cfg = load_config()
    data = _with(to_dict(cfg), "env.reward.alpha1", -5)
    assert config_from_dict(data).env.reward.alpha1 == -5.0


@pytest.mark.parametrize(
    ("path", "value", "expected"),
    [
        ("env.image_size", 8, "[16, 1024]"),
        ("env.image_size", 2048, "[16, 1024]"),
        ("env.honesty.min_explained_fraction", 1.5, "[0.0, 1.0]"),
        ("env.physics.control_hz", 1, "[5, 240]"),
        ("seed", -1, "[0, None]"),
    ],
)
def test_out_of_range_names_key_and_range(default_data, path, value, expected):
    with pytest.raises(ConfigError) as err:
        config_from_dict(_with(default_data, path, value))
    message = str(err.value)
    assert f"'{path}'" in message and expected in message and repr(value) in message


def test_bad_choice_names_the_choices(default_data):
    with pytest.raises(ConfigError, match=r"'device'.*'auto', 'cpu', 'cuda'"):
        config_from_dict(_with(default_data, "device", "tpu"))


@pytest.mark.parametrize("path", ["env.reward.alpha3", "env.honesty", "bottles.unseen", "seed"])
def test_missing_key_is_named(default_data, path):
    with pytest.raises(ConfigError, match=rf"'{path}' is missing"):
        config_from_dict(_with(default_data, path, delete=True))


def test_physics_hz_must_be_a_multiple_of_control_hz(default_data):
    data = _with(default_data, "env.physics.physics_hz", 500)
    data["env"]["physics"]["control_hz"] = 30
    with pytest.raises(ConfigError, match=r"env\.physics\.physics_hz.*multiple.*control_hz"):
        config_from_dict(data)
    data["env"]["physics"]["physics_hz"] = 480
    assert config_from_dict(data).env.physics.physics_hz == 480  # 16 * 30


@pytest.mark.parametrize(
    "key, value", [("critic_warmup_steps", 1024), ("target_kl", 0.01), ("demo_episodes", 4)]
)
def test_ppo_settings_refused_for_sac(default_data, key, value):
    data = _with(default_data, f"learnability.{key}", value)
    data["learnability"]["algorithm"] = "sac"
    with pytest.raises(ConfigError, match=rf"learnability\.{key}.*PPO.*'sac'"):
        config_from_dict(data)
    data["learnability"]["algorithm"] = "ppo"
    assert getattr(config_from_dict(data).learnability, key) == value


def test_seen_and_unseen_must_not_overlap(default_data):
    data = _with(default_data, "bottles.unseen", [9, 10, 11, 12, 13])
    with pytest.raises(ConfigError, match=r"bottles\.unseen"):
        config_from_dict(data)


def test_bottle_ids_must_exist(default_data):
    data = _with(default_data, "bottles.unseen", [10, 11, 12, 13, 15])  # count is 15: ids 0..14
    with pytest.raises(ConfigError, match=r"15"):
        config_from_dict(data)


def test_missing_and_invalid_profile_files(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("env: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(bad)


def test_definition_sections_are_the_same_in_every_profile():
    """The one documented exception: from the left wrap pre-grasp the stage-2 left target p_t is the wrap's
    palm (offset 0), the point the paper's p_t names from its palm pre-grasp (6 cm on, from 6 cm off the
    body: the body's surface)."""
    assert set(DEFINITION_SECTIONS) >= {"env.reward", "env.honesty"}
    trees = {name: to_dict(load_config(path)) for name, path in PROFILES.items()}
    paper_env = trees["paper"]["env"]
    assert (paper_env["left_pregrasp"], paper_env["reward"]["left_target_offset_y"]) == ("palm", -0.06)
    for tree in trees.values():
        if tree["env"]["left_pregrasp"] == "wrap" and tree["env"]["reward"]["left_target_offset_y"] == 0.0:
            tree["env"]["reward"]["left_target_offset_y"] = -0.06
    for section in DEFINITION_SECTIONS:
        reference = _get(trees["paper"], section)
        for name, tree in trees.items():
            assert _get(tree, section) == reference, f"{section} differs between {name} and paper"


def test_committed_schema_is_current():
    committed = (ROOT / "config" / "schema.json").read_text()
    assert json.loads(committed) == json_schema(), (
        "regenerate: python -m vtao_lib.config > config/schema.json"
    )
    assert committed == json.dumps(json_schema(), indent=2) + "\n"


def test_schema_describes_every_key_and_rejects_others():
    schema = json_schema()
    physics = schema["properties"]["env"]["properties"]["physics"]
    assert physics["additionalProperties"] is False
    assert physics["properties"]["physics_hz"]["type"] == "integer"
    assert physics["properties"]["physics_hz"]["minimum"] == 60
    assert schema["properties"]["device"]["enum"] == ["auto", "cpu", "cuda"]
    # Every leaf key of the default profile appears in the schema.
    default = to_dict(load_config())

    def leaves(tree, node, prefix=""):
        for key, value in tree.items():
            assert key in node["properties"], f"{prefix}{key} is not in the schema"
            if isinstance(value, dict):
                leaves(value, node["properties"][key], f"{prefix}{key}.")

    leaves(default, schema)


def test_paper_profile_holds_the_papers_numbers():
    cfg = load_config(PROFILES["paper"])
    r = cfg.env.reward
    assert (r.alpha1, r.alpha2, r.alpha3, r.alpha4, r.alpha5) == (-5.0, 0.05, 0.5, 1.1, 0.5)
    assert (r.beta1, r.beta2, r.beta3) == (1.0, 1.0, 1.0)
    assert r.angle_cap == 4.0  # min(a_c, 4.0)
    assert r.left_target_offset_y == -0.06  # p_t = (x0, y0 - 0.06, z0)
    assert cfg.env.honesty.success_angle == 4.0
    assert cfg.env.image_size == 224
    assert cfg.bottles.count == 15
    assert len(cfg.bottles.seen) == 10 and len(cfg.bottles.unseen) == 5
    assert set(cfg.bottles.seen) | set(cfg.bottles.unseen) == set(range(15))


def test_config_is_frozen():
    cfg = load_config()
    with pytest.raises(AttributeError):
        cfg.env.reward.alpha1 = 0.0  # type: ignore[misc]


def test_config_error_is_a_value_error():
    assert issubclass(config_module.ConfigError, ValueError)
