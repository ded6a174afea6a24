"""The controller registry: built-ins, declared support, entry points and module:factory names."""

from __future__ import annotations

import importlib.metadata
import os
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest

import evcorridor
from evcorridor.controllers import baseline_for, registry
from evcorridor.controllers.actuated import ActuatedController
from evcorridor.controllers.fixed_time import FixedTimeController

INTERSECTION, CORRIDOR, GRID, ARTERIAL, ROUNDABOUT = evcorridor.ENV_IDS
PLUGIN = '''
from evcorridor.controllers.actuated import OperatorRuleController
from evcorridor.controllers.registry import ControllerEntry
from evcorridor.envs.network_env import NetworkEnv


def make(env):
    """Preempt the next junction every step."""
    return OperatorRuleController.for_env(env, "preempt")


ENTRY = ControllerEntry("ignored", make, "preempt ahead of the ambulance", envs=(NetworkEnv,), action_modes=("operator",))
'''


@pytest.fixture
def plugin(tmp_path, monkeypatch) -> str:
    """Return the name of an importable module holding a controller entry and a factory."""
    name = f"evc_plugin_{tmp_path.name.replace('-', '_')}"
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(PLUGIN))
    monkeypatch.syspath_prepend(str(tmp_path))
    yield name
    sys.modules.pop(name, None)


def fake_entry_points(monkeypatch, **values: str) -> None:
    """Make importlib.metadata report ``name=value`` entry points in the controllers group."""
    eps = [importlib.metadata.EntryPoint(n, v, registry.ENTRY_POINT_GROUP) for n, v in values.items()]
    real = importlib.metadata.entry_points

    def entry_points(**kw):
        return eps if kw.get("group") == registry.ENTRY_POINT_GROUP else real(**kw)

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)


def test_builtins_declare_what_they_support() -> None:
    fixed, actuated, wave = (registry.get(n) for n in ("fixed-time", "actuated", "green-wave"))
    assert fixed.supports(INTERSECTION, None) and not fixed.supports(CORRIDOR, "operator")
    for entry in (actuated, wave):
        assert entry.supports(CORRIDOR, "operator") and entry.supports(GRID, "operator")
        assert not entry.supports(GRID, "raw")
    assert actuated.supports(INTERSECTION, None) and not wave.supports(INTERSECTION, None)
    assert registry.action_mode(GRID) == "operator" and registry.action_mode(GRID, {"action_mode": "raw"}) == "raw"
    assert registry.action_mode(INTERSECTION) is None


def test_check_names_controller_env_and_what_is_supported() -> None:
    with pytest.raises(registry.ControllerSupportError) as exc:
        registry.get("green-wave").check(INTERSECTION, None)
    msg = str(exc.value)
    assert "\n" not in msg and "'green-wave'" in msg and INTERSECTION in msg and CORRIDOR in msg and "operator" in msg
    with pytest.raises(registry.ControllerSupportError, match="Grid-v2 with action_mode 'raw'"):
        registry.get("green-wave").check(GRID, "raw")


def test_every_env_has_a_baseline_that_supports_it() -> None:
    for env_id in evcorridor.ENV_IDS:
        entry = registry.get(registry.baseline_name(env_id))
        assert entry.supports(env_id, registry.action_mode(env_id)), env_id
    assert isinstance(baseline_for(gym.make(INTERSECTION)), FixedTimeController)
    assert isinstance(baseline_for(gym.make(GRID)), ActuatedController)


def test_make_builds_with_parameters_and_refuses_in_one_line() -> None:
    wave = registry.get("green-wave").make(gym.make(CORRIDOR))
    assert wave.action == 3  # OPERATOR_ACTIONS.index("green_wave")
    with pytest.raises(registry.ControllerSupportError, match="cannot drive EVCorridor/Grid-v2"):
        registry.get("actuated").make(gym.make(GRID, config={"action_mode": "raw"}))


def test_unknown_names_list_what_is_available() -> None:
    with pytest.raises(registry.ControllerLookupError, match="unknown controller 'nope'; available: fixed-time"):
        registry.get("nope")
    with pytest.raises(registry.ControllerLookupError, match="cannot load 'no_such_module:make'"):
        registry.get("no_such_module:make")


def test_module_factory_names_a_factory_or_an_entry(plugin) -> None:
    entry = registry.get(f"{plugin}:make")
    assert entry.name == f"{plugin}:make" and entry.description == "Preempt the next junction every step."
    assert entry.envs is None and entry.make(gym.make(GRID)).action == 2
    declared = registry.get(f"{plugin}:ENTRY")
    assert declared.name == f"{plugin}:ENTRY" and declared.supports(GRID, "operator")
    assert declared.env_names() == [
        CORRIDOR,
        GRID,
        ARTERIAL,
        ROUNDABOUT,
        *evcorridor.RESCO_IDS,
    ]  # a class is shown as the ids registered for it


def test_entry_points_are_listed_and_resolved(plugin, monkeypatch) -> None:
    fake_entry_points(
        monkeypatch, preempt=f"{plugin}:ENTRY", bare=f"{plugin}:make", broken="no_such_module:x", actuated="x:y"
    )
    found, errors = registry.entries()
    names = [e.name for e in found]
    assert names[:3] == ["fixed-time", "actuated", "green-wave"] and {"preempt", "bare"} <= set(names)
    assert len(errors) == 1 and "'broken'" in errors[0] and "no_such_module" in errors[0]
    entry = registry.get("preempt")
    assert entry.description == "preempt ahead of the ambulance" and not entry.supports(INTERSECTION, None)
    assert registry.get("actuated").factory != "x:y"  # a built-in name is not taken over
    with pytest.raises(registry.ControllerLookupError, match="'broken'.*cannot be loaded"):
        registry.get("broken")


@pytest.mark.parametrize(
    ("env_id", "config", "factory"),
    [
        (INTERSECTION, {}, "evcorridor.controllers.fixed_time:FixedTimeController.for_env"),
        (INTERSECTION, {}, "evcorridor.controllers.actuated:IntersectionActuatedController.for_env"),
        (INTERSECTION, {}, "evcorridor.controllers.max_pressure:MaxPressureController.for_env"),
        (INTERSECTION, {}, "evcorridor.controllers.preemption:PreemptionController.for_env"),
        (CORRIDOR, {"action_mode": "raw"}, "evcorridor.controllers.max_pressure:MaxPressureController.for_env"),
        (CORRIDOR, {"action_mode": "raw"}, "evcorridor.controllers.preemption:CorridorPreemptionController.for_env"),
        (GRID, {}, "evcorridor.controllers.preemption:OperatorPreemptionController.for_env"),
        (CORRIDOR, {}, "evcorridor.controllers.actuated:ActuatedController.for_env"),
    ],
)
def test_every_rule_based_controller_records_its_decisions(env_id: str, config: dict, factory: str) -> None:
    env = gym.make(env_id, config={**config, "horizon_s": 20.0})
    obs, _ = env.reset(seed=0)
    controller = registry.load_object(factory)(env, record=True)
    for _ in range(5):
        action, _ = controller.predict(obs)
        obs, *_ = env.step(action)
    assert controller.decisions and all(d.rule and d.reason for d in controller.decisions)


DECLARED = [(e.name, env_id) for e in registry.entries()[0] for env_id in (e.envs or ()) if isinstance(env_id, str)]


@pytest.mark.parametrize(("name", "env_id"), DECLARED)  # (RESCO's scenarios but one: slow, tests/conftest.py)
def test_every_builtin_drives_every_env_it_declares_through_sb3_evaluate_policy(name: str, env_id: str) -> None:
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    entry = registry.get(name)
    config = {"horizon_s": 40.0, "ev_entry_time_s": (0.0, 5.0)}
    if registry.action_mode(env_id) is not None:  # the env has action modes: the controller's first
        config["action_mode"] = (entry.action_modes or ("operator",))[0]
    venv = DummyVecEnv([lambda: gym.make(env_id, config=config)] * 2)
    controller = entry.make(venv.envs[0])
    rewards, lengths = evaluate_policy(
        controller, venv, n_eval_episodes=2, deterministic=True, warn=False, return_episode_rewards=True
    )
    assert lengths == [40, 40] and np.isfinite(rewards).all()


def test_support_text_names_the_action_modes_only_for_envs_that_have_them() -> None:
    text = registry.get("fixed-time").support_text()
    assert text == (
        "it supports EVCorridor/Intersection-v2; EVCorridor/Corridor-v2, EVCorridor/Grid-v2, EVCorridor/Arterial-v2, "
        + ", ".join(evcorridor.RESCO_IDS)
        + " with action_mode 'raw'"
    )


def test_every_env_and_action_mode_has_its_rule_based_controllers() -> None:
    on = {env_id: {n for n, e in DECLARED if e == env_id} for _, env_id in DECLARED}
    rules = {"fixed-time", "actuated", "max-pressure", "preemption", "recommendations"}
    assert all(on[env_id] >= rules for env_id in (INTERSECTION, CORRIDOR, GRID, ARTERIAL)), on
    assert {"operator-preemption", "green-wave"} <= on[GRID] and on["EVCorridor/Roundabout-v3"] == {"give-way"}


def test_an_installed_package_s_controller_is_listed_and_evaluated_by_name(tmp_path) -> None:
    # an installed distribution as pip leaves it: the module, and a dist-info naming the entry point
    (tmp_path / "evc_tiny_rules.py").write_text(textwrap.dedent(PLUGIN))
    info = tmp_path / "evc_tiny_rules-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: evc-tiny-rules\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[{registry.ENTRY_POINT_GROUP}]\ntiny-preempt = evc_tiny_rules:ENTRY\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    cli = [sys.executable, "-m", "evcorridor.cli"]
    listed = subprocess.run([*cli, "controllers"], env=env, capture_output=True, text=True, timeout=120)
    assert listed.returncode == 0 and "tiny-preempt" in listed.stdout, listed.stdout + listed.stderr
    run = [*cli, "evaluate", "--controller", "tiny-preempt", "--env", "EVCorridor/Corridor-v2", "--seeds", "1"]
    evaluated = subprocess.run(run, env=env, capture_output=True, text=True, timeout=300)
    assert evaluated.returncode == 0, evaluated.stdout + evaluated.stderr
    assert "ev_response_time_s" in evaluated.stdout


def test_an_env_of_ones_own_under_another_id_is_driven_like_the_env_it_subclasses() -> None:
    from evcorridor.envs.corridor import CorridorEnv

    class HarbourStreet(CorridorEnv):
        pass

    gym.register(id="MyCity/HarbourStreet-v0", entry_point=HarbourStreet)
    try:
        entry = registry.get("max-pressure")
        assert entry.supports("MyCity/HarbourStreet-v0", "raw") and not entry.supports(
            "MyCity/HarbourStreet-v0", "operator"
        )
        assert not registry.get("give-way").supports("MyCity/HarbourStreet-v0", None)  # a roundabout's rule
        env = gym.make("MyCity/HarbourStreet-v0", config=registry.config_for(entry, "MyCity/HarbourStreet-v0"))
        obs, _ = env.reset(seed=0)
        env.step(entry.make(env).predict(obs)[0])
    finally:
        del gym.registry["MyCity/HarbourStreet-v0"]
