"""Typed config: strict keys, range checks, phase conflicts, round trip."""

from __future__ import annotations

import gymnasium as gym
import pytest

import evcorridor  # noqa: F401
from evcorridor.scenario.config import ConfigError, IntersectionConfig

ENV = "EVCorridor/Intersection-v0"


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
    assert cfg.reward_weights.queue == 0.5 and cfg.reward_weights.ev_delay == 1.0
    assert IntersectionConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(AttributeError):
        cfg.lanes = 4  # frozen


def test_custom_phases_are_used() -> None:
    env = gym.make(
        ENV, config={"phases": (("NT", "ST", "NR", "SR"), ("ET", "WT", "ER", "WR"), ("NL", "SL", "EL", "WL")[:2])}
    )
    assert env.action_space.n == 3 * 5
