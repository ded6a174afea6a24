"""The reward's queues: halted vehicles per approach plus the entry backlogs, as the arrival schedule says."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor

HEAVY = {
    "EVCorridor/Intersection-v2": {"demand_vph": (2400.0,) * 4},
    "EVCorridor/Corridor-v2": {"arterial_demand_vph": (3000.0, 3000.0), "side_demand_vph": (1500.0,)},
    "EVCorridor/Grid-v2": {"demand_vph": (1500.0,)},
    "EVCorridor/Arterial-v2": {"arterial_demand_vph": (3000.0, 3000.0), "side_demand_vph": (1500.0,)},
    "EVCorridor/Roundabout-v3": {"demand_vph": (2400.0,) * 4},
}


@pytest.mark.parametrize("env_id", evcorridor.ENV_IDS)
def test_approach_queues_are_the_halted_vehicles_plus_the_backlogs(env_id: str) -> None:
    env = gym.make(env_id, config={**HEAVY[env_id], "warmup_s": 60.0, "horizon_s": 200.0})
    u = env.unwrapped
    env.reset(seed=1)
    g = u.network.graph
    rows = g.approach_row_start()  # detector rows of each approach's lanes
    backlogged = 0
    for t in range(150):
        _, _, _, _, info = env.step(
            t // 20 % 2 * 2 % env.action_space.n
        )  # intersection: NS / EW through; network: none / preempt
        core, a = u.core, u.core.arrivals
        backlog = (a.time <= core.time + 1e-9).sum(axis=1) - core.arr_ptr  # every arrival not yet entered
        np.testing.assert_array_equal(core.backlog(), backlog)
        expected = np.add.reduceat(u.row_truth().halted[: rows[-1]], rows[:-1])
        expected[g.entry_approach] += backlog
        queues = u.approach_queues()
        np.testing.assert_array_equal(queues, expected)
        assert info["rewards"]["queue"] == float(expected.sum())
        queues[:] = -1.0  # a copy: the env's own buffer is untouched
        assert (u.approach_queues() >= 0).all()
        backlogged += int(backlog.sum() > 0)
    assert backlogged > 10, "the demand should fill an entry now and then"
