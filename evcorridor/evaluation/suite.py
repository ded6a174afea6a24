"""Benchmark suites: TOML files under ``envs/`` naming an env id, scenarios and seeds."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

from evcorridor.envs.registration import env_class

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SUITE_KEYS = ("env_id", "seeds", "scenarios")


class SuiteError(ValueError):
    """A suite file is malformed; the message names the file and the problem."""


@dataclass(frozen=True)
class Suite:
    """An env id, named scenario configs and the seeds each scenario is run on."""

    env_id: str
    seeds: tuple[int, ...]
    scenarios: dict[str, dict[str, Any]]


def load_suite(path: str | Path) -> Suite:
    """Return the suite in ``path``; every scenario config is validated against the env."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise SuiteError(f"{path}: cannot read suite: {exc}") from exc
    unknown = sorted(set(data) - set(SUITE_KEYS))
    if unknown:
        raise SuiteError(f"{path}: unknown key(s) {unknown}; valid: {list(SUITE_KEYS)}")
    env_id = data.get("env_id")
    if env_id not in gym.registry:
        raise SuiteError(f"{path}: env_id {env_id!r} is not a registered env")
    seeds = data.get("seeds")
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise SuiteError(f"{path}: 'seeds' must be a non-empty list of non-negative integers, got {seeds!r}")
    scenarios = data.get("scenarios")
    if not isinstance(scenarios, dict) or not scenarios:
        raise SuiteError(f"{path}: 'scenarios' must be a table of named scenario configs")
    env_cls = env_class(env_id)
    for scen, cfg in scenarios.items():
        try:
            env_cls.config_class.from_dict(cfg)
        except ValueError as exc:
            raise SuiteError(f"{path}: scenario {scen!r}: {exc}") from exc
    return Suite(env_id, tuple(seeds), {k: dict(v) for k, v in scenarios.items()})
