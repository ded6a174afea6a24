"""Versioned hyperparameter files, one per algorithm, with per-env tables (``load``)."""

from __future__ import annotations

import sys
from importlib import resources
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ALGOS = ("dqn", "ppo")


def load(algo: str, env_id: str) -> tuple[dict[str, Any], int]:
    """Return (the keyword arguments of ``algo``'s SB3 class for ``env_id``, the file's version): the
    ``[default]`` table updated by the table named ``env_id``, if any. ValueError for an unknown algo."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; available: {', '.join(ALGOS)}")
    data = tomllib.loads(resources.files(__name__).joinpath(f"{algo}.toml").read_text())
    params = {**data.get("default", {}), **data.get(env_id, {})}
    return params, int(data["version"])
