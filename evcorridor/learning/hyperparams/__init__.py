"""Versioned hyperparameter files, one per algorithm, with per-env tables (``load``).

Besides the SB3 class's keyword arguments a table may hold two keys of the run itself (as RL-Zoo's
``env_kwargs`` and frame skip): ``decision_s``, seconds each decision is held (the agent acts every
``decision_s`` simulated seconds, in training and in evaluation), ``env_config``, config fields
the agent trains under (a reward re-weighting, say) beneath the user's own, and
``train_scenarios``, scenarios of the env's track (``envs/*.toml``) drawn at random per training
episode (their demand, not their seeds); the held-out evaluations always run the env as
configured by the user.

>>> dqn, dqn_version = load("dqn", "EVCorridor/Corridor-v2")
>>> hybrid, hybrid_version = load("hybrid", "EVCorridor/Corridor-v2")
>>> sorted(set(hybrid) - set(dqn))  # the hybrid is DQN plus its advice
['advice_fraction', 'advice_initial', 'mask']
>>> hybrid_version % 1000 == dqn_version  # 1000 x hybrid.toml's version + dqn.toml's
True
>>> sorted(set(RUN_KEYS) & set(dqn))  # keys of the run, not of SB3's DQN
['decision_s', 'train_scenarios']
"""

from __future__ import annotations

import sys
from importlib import resources
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ALGOS = ("dqn", "hybrid", "qlearning", "ppo")
RUN_KEYS = ("decision_s", "env_config", "train_scenarios")  # keys of the run, not of the learner class
INHERITS = {"hybrid": "dqn"}
"""The hybrid is DQN plus its advice: it reads ``dqn.toml`` first, then its own file on top, so both train
with the same hyperparameters (and the same tuning)."""


def load(algo: str, env_id: str) -> tuple[dict[str, Any], int]:
    """Return (the hyperparameters of ``algo`` for ``env_id``, the file's version): the ``[default]``
    table updated by the table named ``env_id``, if any; ``RUN_KEYS`` among them. ValueError for an
    unknown algo."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; available: {', '.join(ALGOS)}")
    data = tomllib.loads(resources.files(__name__).joinpath(f"{algo}.toml").read_text())
    params = {**data.get("default", {}), **data.get(env_id, {})}
    if algo in INHERITS:
        base, base_version = load(INHERITS[algo], env_id)
        return {**base, **params}, int(data["version"]) * 1000 + base_version
    return params, int(data["version"])
