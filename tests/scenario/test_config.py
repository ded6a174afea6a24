"""Typed config: strict keys, range checks, phase conflicts, round trip."""

from __future__ import annotations

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import evcorridor
from evcorridor.envs.registration import env_class
from evcorridor.scenario.config import (
    SENSING_PRESET_NAMES,
    WEATHER,
    ConfigError,
    CorridorConfig,
    GridConfig,
    IntersectionConfig,
    json_schema,
)
from evcorridor.sensing.presets import SENSING_PRESETS
from evcorridor.sim.params import PRESETS
from evcorridor.sim.weather import WEATHER_PRESETS

ENV = "EVCorridor/Intersection-v2"


def test_unknown_key_lists_valid_keys_and_suggests() -> None:
    with pytest.raises(ConfigError) as err:
        gym.make(ENV, config={"demand_vhp": (1, 2, 3, 4)})
    msg = str(err.value)
    assert "'demand_vhp'" in msg and "did you mean 'demand_vph'" in msg
    assert "valid keys:" in msg and "approach_length_m" in msg


def test_unknown_nested_key() -> None:
    with pytest.raises(ConfigError, match="'qeue'"):
        IntersectionConfig.from_dict({"reward_weights": {"qeue": 1.0}})


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("demand_vph", (-5.0, 0.0, 0.0, 0.0), "'demand_vph[0]' = -5.0 is out of range; allowed: [0.0, 3000.0]"),
        ("lanes", 0, "'lanes' = 0 is out of range; allowed: [2, 4]"),
        ("lanes", 2.5, "'lanes' must be an integer"),
        ("approach_length_m", 10.0, "'approach_length_m' = 10.0 is out of range"),
        ("turn_ratios", (0.5, 0.5, 0.5), "summing to 1"),
        ("ev_turn", "U", "'ev_turn' = 'U'"),
        ("idm_preset", "krauss", "'idm_preset' = 'krauss'"),
        ("yellow_s", "3", "'yellow_s' must be a number"),
        ("ev_entry_time_s", (50.0, 400.0), "must end before horizon_s"),
    ],
)
def test_out_of_range_values_name_the_field(key: str, value, needle: str) -> None:
    with pytest.raises(ConfigError) as err:
        gym.make(ENV, config={key: value})
    assert needle in str(err.value)


def test_phase_with_conflicting_movements_is_rejected() -> None:
    with pytest.raises(ConfigError, match=r"phase 0 .* contains conflicting movements NT and ET"):
        gym.make(ENV, config={"phases": (("NT", "ET"), ("ST",))})


def test_unknown_movement_in_phase() -> None:
    with pytest.raises(ConfigError, match=r"'phases\[0\]\[0\]' = 'NX'; allowed: 'NL', 'NT'"):
        IntersectionConfig.from_dict({"phases": [["NX"]]})


def test_round_trip_and_lists_become_tuples() -> None:
    cfg = IntersectionConfig.from_dict({"demand_vph": [100, 200, 300, 400], "reward_weights": {"queue": 0.5}})
    assert cfg.demand_vph == (100, 200, 300, 400)
    assert cfg.reward_weights.queue == 0.5 and cfg.reward_weights.ev_delay == 20.0
    assert IntersectionConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(AttributeError):
        cfg.lanes = 4  # frozen


def test_custom_phases_are_used() -> None:
    env = gym.make(
        ENV, config={"phases": (("NT", "ST", "NR", "SR"), ("ET", "WT", "ER", "WR"), ("NL", "SL", "EL", "WL")[:2])}
    )
    assert env.action_space.n == 3 * 5


@pytest.mark.parametrize("env_id", evcorridor.ENV_IDS)
def test_json_schema_lists_every_field_with_default_and_bounds(env_id: str) -> None:
    cls = env_class(env_id).config_class
    schema = json.loads(json.dumps(json_schema(env_id)))  # plain JSON all the way
    assert schema == json_schema(cls) == json_schema(env_class(env_id))
    assert schema["$schema"].endswith("2020-12/schema") and schema["additionalProperties"] is False
    props = schema["properties"]
    assert list(props) == cls.field_names()
    defaults = json.loads(json.dumps(cls().to_dict()))
    for name, prop in props.items():
        assert prop["default"] == defaults[name], name
        assert prop.get("description"), name
        prop = schema["$defs"][prop["$ref"].split("/")[-1]] if "$ref" in prop else prop
        if prop.get("type") in ("number", "integer"):
            assert "minimum" in prop and "maximum" in prop, name
        elif prop.get("type") == "array":
            items = prop.get("prefixItems") or [prop["items"]]
            for item in items:
                assert "enum" in item or "minimum" in item or item.get("type") == "array", name


def test_json_schema_of_unknown_env() -> None:
    with pytest.raises(ValueError, match="unknown env id"):
        json_schema("EVCorridor/Nope-v0")


def test_config_choices_match_their_tables() -> None:
    assert tuple(SENSING_PRESETS) == SENSING_PRESET_NAMES
    assert tuple(WEATHER_PRESETS) == WEATHER
    assert set(PRESETS) == set(json_schema(IntersectionConfig)["properties"]["idm_preset"]["enum"])


def test_frequency_is_a_whole_number_of_substeps() -> None:
    assert IntersectionConfig.from_dict({"simulation_frequency_hz": 10.0}).dt == 0.1
    assert IntersectionConfig.from_dict({"simulation_frequency_hz": np.int64(2)}).simulation_frequency_hz == 2
    with pytest.raises(ConfigError, match="'simulation_frequency_hz' = 1.5 must be a whole number"):
        IntersectionConfig.from_dict({"simulation_frequency_hz": 1.5})
    with pytest.raises(ConfigError, match="'simulation_frequency_hz' = 1 is out of range.*safe junction entry"):
        IntersectionConfig.from_dict({"simulation_frequency_hz": 1})


def test_entry_window_follows_the_horizon_unless_given() -> None:
    assert IntersectionConfig().ev_entry_time_s == (30.0, 90.0)
    short = IntersectionConfig.from_dict({"horizon_s": 60})
    assert short.ev_entry_time_s == pytest.approx((6.0, 18.0))
    assert short.replace(horizon_s=300).ev_entry_time_s == pytest.approx((30.0, 90.0))
    given = IntersectionConfig.from_dict({"ev_entry_time_s": (10, 20)})
    assert given.replace(horizon_s=60).ev_entry_time_s == (10.0, 20.0)
    with pytest.raises(ConfigError, match=r"'ev_entry_time_s' = \(10.0, 20.0\) must end before horizon_s = 15.0"):
        given.replace(horizon_s=15)


def test_numpy_and_python_values_give_equal_configs() -> None:
    np_cfg = CorridorConfig.from_dict(
        {
            "lanes": np.int64(2),
            "horizon_s": np.float32(100.0),
            "reserved_lane": np.bool_(True),
            "spacing_m": np.array([200, 300, 250]),
        }
    )
    py_cfg = CorridorConfig.from_dict(
        {"lanes": 2, "horizon_s": 100.0, "reserved_lane": True, "spacing_m": (200, 300, 250)}
    )
    assert np_cfg == py_cfg and hash(np_cfg) == hash(py_cfg)
    assert type(np_cfg.lanes) is int and type(np_cfg.spacing_m) is tuple and type(np_cfg.spacing_m[0]) is float


def test_grid_trip_is_checked_at_config_time() -> None:
    with pytest.raises(ConfigError, match="'ev_origin' = \\(4, 'W'\\) is not a boundary arm of the 3 x 3 grid"):
        GridConfig.from_dict({"ev_origin": (4, "W")})
    assert GridConfig.from_dict({"rows": 2, "ev_destination": (-1, "S")}).boundary_arm("ev_destination") == (5, 2)


def test_config_does_not_import_sensing() -> None:
    # the config and the sensing package used to import each other; each must now import alone
    code = (
        "import sys; import evcorridor.sensing.presets; import evcorridor.scenario.config as c; "
        "assert c.ConfigError is __import__('evcorridor.errors').errors.ConfigError; "
        "[sys.modules.pop(m) for m in list(sys.modules) if m.startswith('evcorridor')]; "
        "import evcorridor.scenario.config; assert 'evcorridor.sensing' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
