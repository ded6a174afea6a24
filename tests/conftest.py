"""Test-suite policy: the RESCO scenarios run on the network envs' own code, so the default run tests one of them
(cologne1, one light) wherever a test is parametrized over env ids, and the soak also cologne8 (its priority
junctions); every other RESCO case is marked slow and runs in CI's slow pass."""

from __future__ import annotations

import pytest

import evcorridor

DEFAULT_RESCO = {"EVCorridor/RESCO-cologne1-v0"}
DEFAULT_RESCO_SOAK = DEFAULT_RESCO | {"EVCorridor/RESCO-cologne8-v0"}
DEFAULT_IDS = evcorridor.ENV_IDS + tuple(sorted(DEFAULT_RESCO))  # (for a test that loops over env ids itself)


def _resco_scenarios(item: pytest.Item) -> set[str]:
    """Return the RESCO env ids (or ``resco-<scenario>`` kinds) among ``item``'s parameters."""
    callspec = getattr(item, "callspec", None)
    if callspec is None:
        return set()
    found = set()
    for value in callspec.params.values():
        if isinstance(value, str) and value in evcorridor.RESCO_IDS:
            found.add(value)
        elif isinstance(value, str) and value.startswith("resco-"):
            found.add(f"EVCorridor/RESCO-{value.removeprefix('resco-')}-v0")
    return found


@pytest.hookimpl(tryfirst=True)  # (before ``-m 'not slow'`` deselects)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:  # noqa: ARG001
    for item in items:
        default = DEFAULT_RESCO_SOAK if item.module.__name__.endswith("test_soak") else DEFAULT_RESCO
        if _resco_scenarios(item) - default:
            item.add_marker(pytest.mark.slow)


@pytest.fixture
def default_ids() -> tuple[str, ...]:
    """The env ids a test that loops over them itself takes in the default run (``DEFAULT_IDS``)."""
    return DEFAULT_IDS
