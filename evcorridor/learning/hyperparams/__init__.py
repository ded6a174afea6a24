"""Versioned hyperparameter files, one per algorithm, with per-env tables (``load``).

Besides the SB3 class's keyword arguments a table may hold two keys of the run itself (as RL-Zoo's
``env_kwargs`` and frame skip): ``decision_s``, seconds each decision is held (the agent acts every
``decision_s`` simulated seconds, in training and in evaluation), and ``env_config``, config fields
the agent trains under (a reward re-weighting, say) beneath the user's own; the held-out
evaluations always run the env as configured by the user.
"""

from __future__ import annotations

import sys
from importlib import resources
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ALGOS = ("dqn", "ppo")
RUN_KEYS = ("decision_s", "env_config")  # keys of the run, not of the SB3 class


def load(algo: str, env_id: str) -> tuple[dict[str, Any], int]:
    """Return (the hyperparameters of ``algo`` for ``env_id``, the file's version): the ``[default]``
    table updated by the table named ``env_id``, if any; ``RUN_KEYS`` among them. ValueError for an
    unknown algo."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; available: {', '.join(ALGOS)}")
    data = tomllib.loads(resources.files(__name__).joinpath(f"{algo}.toml").read_text())
    params = {**data.get("default", {}), **data.get(env_id, {})}
    return params, int(data["version"])
