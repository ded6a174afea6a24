"""Benchmark suites: the tracks a controller is scored on, one TOML file per network.

A suite names an env id, the episode protocol (config every scenario starts from), named
scenarios (demand levels and conditions) and the public evaluation seeds. The shipped
suites live in the repository's ``envs/`` folder and are installed with the package as
``evcorridor.suites``: :func:`load_suite` takes a shipped name (``"corridor"``) or a path.
Every result records the suite's version and :attr:`Suite.hash`, a digest of its content
(comments and layout of the file do not count), so results of different suites never mix.

>>> suite = load_suite("intersection")
>>> suite.env_id, len(suite.hash)
('EVCorridor/Intersection-v2', 64)
"""

from __future__ import annotations

import hashlib
import importlib.resources
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from evcorridor.envs.registration import ENV_IDS, env_class
from evcorridor.evaluation.runner import duplicate_seeds
from evcorridor.files import canonical_json

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SUITES_PACKAGE = "evcorridor.suites"


class SuiteError(ValueError):
    """A suite file is malformed or unknown; the message names the file and the problem."""


class ScenarioSpec(BaseModel):
    """One scenario of a suite: a demand level, a condition and the env config overrides."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    demand_level: float = Field(
        gt=0.0, le=5.0, description="demand as a multiple of the track's medium demand (the x axis of demand plots)"
    )
    condition: str = Field(
        "baseline", min_length=1, description="what else differs: 'baseline', 'perfect sensing', 'rain', 'am peak', ..."
    )
    config: dict[str, Any] = Field(default_factory=dict, description="env config keys over the protocol's")


class SuiteSpec(BaseModel):
    """The content of a suite file."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=r"^[a-z0-9][a-z0-9-]*$", description="track name, e.g. 'corridor'")
    version: str = Field(pattern=r"^\d+\.\d+(\.\d+)?$", description="bumped on every change of content")
    description: str = ""
    env_id: str
    seeds: list[int] = Field(min_length=1, description="public evaluation seeds")
    protocol: dict[str, Any] = Field(default_factory=dict, description="env config every scenario starts from")
    scenarios: dict[str, ScenarioSpec] = Field(min_length=1)


@dataclass(frozen=True)
class Suite:
    """A loaded suite: its spec, the seeds it runs on and the file it came from."""

    spec: SuiteSpec
    seeds: tuple[int, ...]
    source: str

    @property
    def name(self) -> str:
        """Return the track name."""
        return self.spec.name

    @property
    def version(self) -> str:
        """Return the suite version."""
        return self.spec.version

    @property
    def env_id(self) -> str:
        """Return the env id every scenario runs."""
        return self.spec.env_id

    @property
    def scenarios(self) -> dict[str, ScenarioSpec]:
        """Return the scenarios by name, in file order."""
        return self.spec.scenarios

    @property
    def hash(self) -> str:
        """Return the SHA-256 (hex) of the suite's content as canonical JSON: public seeds included."""
        return hashlib.sha256(canonical_json(self.spec.model_dump(mode="json")).encode()).hexdigest()

    @property
    def public_seeds(self) -> bool:
        """Return whether the suite runs on its own public seeds (not an organiser's private list)."""
        return self.seeds == tuple(self.spec.seeds)

    def config(self, scenario: str) -> dict[str, Any]:
        """Return the env config of ``scenario``: the protocol updated by the scenario's own keys."""
        return {**self.spec.protocol, **self.spec.scenarios[scenario].config}

    def with_seeds(self, seeds: Sequence[int]) -> Suite:
        """Return this suite on other seeds (e.g. an organiser's private list); the hash stays the suite's."""
        return Suite(self.spec, _check_seeds([int(s) for s in seeds], "seeds"), self.source)

    def restricted(self, scenarios: Sequence[str] | None = None, n_seeds: int | None = None) -> Suite:
        """Return this suite cut to ``scenarios`` (by name) and its first ``n_seeds`` seeds (for quick runs);
        the hash is that of the cut suite, so its results never pass for the full suite's."""
        data = self.spec.model_dump()
        if scenarios is not None:
            unknown = [s for s in scenarios if s not in self.spec.scenarios]
            if unknown:
                raise SuiteError(f"suite {self.name!r} has no scenario {unknown}; it has {list(self.spec.scenarios)}")
            data["scenarios"] = {s: data["scenarios"][s] for s in scenarios}
        if n_seeds is not None:
            data["seeds"] = data["seeds"][:n_seeds]
        spec = SuiteSpec.model_validate(data)
        return Suite(spec, tuple(spec.seeds), self.source)


def _check_seeds(seeds: list[int], where: str) -> tuple[int, ...]:
    if not seeds or any(s < 0 for s in seeds):
        raise SuiteError(f"{where}: must be a non-empty list of non-negative integers, got {seeds!r}")
    repeated = duplicate_seeds(seeds)
    if repeated:
        raise SuiteError(f"{where}: 'seeds' repeat {repeated}: a repeated seed replays the same episode")
    return tuple(seeds)


def _validation_message(exc: ValidationError) -> str:
    """Return the first error of ``exc`` as "field.path: what was expected"."""
    err = exc.errors()[0]
    where = ".".join(str(p) for p in err["loc"]) or "(top level)"
    if err["type"] == "extra_forbidden":
        return f"unknown key {where!r}"
    return f"{where}: {err['msg']}"


def suite_names() -> list[str]:
    """Return the names of the suites installed with the package, sorted."""
    files = importlib.resources.files(SUITES_PACKAGE)
    return sorted(p.name[: -len(".toml")] for p in files.iterdir() if p.name.endswith(".toml"))


def suite_for_env(env_id: str) -> Suite:
    """Return the shipped suite (track) whose env is ``env_id``; SuiteError if none is."""
    for name in suite_names():
        suite = load_suite(name)
        if suite.env_id == env_id:
            return suite
    raise SuiteError(f"no shipped suite runs {env_id!r}")


def _read(name_or_path: str | Path) -> tuple[str, str]:
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        try:
            return path.read_text(), str(path)
        except OSError as exc:
            raise SuiteError(f"{path}: cannot read suite: {exc.strerror or exc}") from exc
    resource = importlib.resources.files(SUITES_PACKAGE) / f"{name_or_path}.toml"
    if not resource.is_file():
        raise SuiteError(f"unknown suite {str(name_or_path)!r}; shipped suites: {', '.join(suite_names())} (or a path)")
    return resource.read_text(), f"{name_or_path} ({SUITES_PACKAGE})"


def load_suite(name_or_path: str | Path) -> Suite:
    """Return the suite of a shipped name or a TOML path; every scenario config is validated against the env."""
    text, source = _read(name_or_path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SuiteError(f"{source}: not valid TOML: {exc}") from exc
    try:
        spec = SuiteSpec.model_validate(data)
    except ValidationError as exc:
        raise SuiteError(f"{source}: {_validation_message(exc)}") from exc
    if spec.env_id not in ENV_IDS:
        raise SuiteError(f"{source}: env_id {spec.env_id!r} is not an evcorridor env; registered: {', '.join(ENV_IDS)}")
    suite = Suite(spec, _check_seeds(list(spec.seeds), source), source)
    config_class = env_class(spec.env_id).config_class
    for scen in spec.scenarios:
        try:
            config_class.from_dict(suite.config(scen))
        except ValueError as exc:
            raise SuiteError(f"{source}: scenario {scen!r}: {exc}") from exc
    return suite
