"""The controller registry: every controller ``evcorridor evaluate`` can name, and what it supports.

An entry names a controller, says in one line what it does, how to build it
(``factory(env, **parameters)``) and which envs and action modes it can drive, so a
mismatch is refused before any env is built. The built-ins are registered here.
Other packages add theirs through the entry point group ``evcorridor.controllers``
(``[project.entry-points."evcorridor.controllers"] my-rule = "my_pkg.rules:ENTRY"``): each
entry point loads a :class:`ControllerEntry` or a factory ``env -> controller``. A name
``"module:factory"`` loads a factory directly.

>>> entry = get("max-pressure")
>>> entry.supports("EVCorridor/Roundabout-v3", None)
False
>>> config_for(entry, "EVCorridor/Corridor-v2", {"horizon_s": 60})  # the action mode it drives, set
{'horizon_s': 60, 'action_mode': 'raw'}
>>> try:
...     config_for(entry, "EVCorridor/Corridor-v2", {"action_mode": "operator"})
... except ControllerSupportError as exc:
...     print(str(exc).split(";")[0])  # then what it does support
controller 'max-pressure' does not support EVCorridor/Corridor-v2 with action_mode 'operator'
>>> baseline_name("EVCorridor/Grid-v2")
'actuated'
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium as gym

from evcorridor.controllers.base import Controller
from evcorridor.envs.registration import ALL_IDS, RESCO_IDS, env_class

ENTRY_POINT_GROUP = "evcorridor.controllers"


class ControllerLookupError(LookupError):
    """No controller of that name could be found or loaded; the message is one line."""


class ControllerSupportError(ValueError):
    """A controller cannot drive an env; the message is one line naming both."""


def load_object(spec: str) -> Any:
    """Return the object named by ``"module:attr"`` (``attr`` may be dotted, e.g. ``Class.for_env``)."""
    if ":" not in spec:
        raise ControllerLookupError(f"{spec!r} is not of the form module:factory")
    try:
        return importlib.metadata.EntryPoint(name=spec, value=spec, group=ENTRY_POINT_GROUP).load()
    except (ImportError, AttributeError) as exc:
        raise ControllerLookupError(f"cannot load {spec!r}: {type(exc).__name__}: {exc}") from exc


def action_mode(env_id: str, config: Mapping[str, Any] | None = None) -> str | None:
    """Return the ``action_mode`` ``env_id`` runs with under ``config``, or None if the env has only one."""
    if config and "action_mode" in config:
        return str(config["action_mode"])
    config_class = getattr(env_class(env_id), "config_class", None)
    return getattr(config_class(), "action_mode", None) if config_class is not None else None


@dataclass(frozen=True)
class ControllerEntry:
    """A named controller: how to build it and which envs and action modes it drives.

    ``factory`` is a callable ``(env, **parameters) -> controller`` or a ``"module:attr"``
    string imported on first use (so listing the registry imports no controller code).
    ``envs`` holds env ids and/or env classes (the envs of subclasses match too, under any id), ``action_modes`` the
    values of the env config's ``action_mode`` (envs without one always match); None means any.
    """

    name: str
    factory: Callable[..., Controller] | str
    description: str
    envs: tuple[str | type, ...] | None = None
    action_modes: tuple[str, ...] | None = None
    parameters: Mapping[str, Any] = field(default_factory=dict)

    def make(self, env: gym.Env) -> Controller:
        """Return a fresh controller for ``env``; a ValueError of the factory becomes ControllerSupportError."""
        factory = load_object(self.factory) if isinstance(self.factory, str) else self.factory
        try:
            return factory(env, **self.parameters)
        except ValueError as exc:  # the factories refuse envs they cannot drive with a ValueError
            env_name = env.spec.id if env.spec is not None else type(env.unwrapped).__name__
            raise ControllerSupportError(f"controller {self.name!r} cannot drive {env_name}: {exc}") from exc

    def _supports_env(self, env_id: str) -> bool:
        if self.envs is None or env_id in self.envs:
            return True
        # an env of one's own, registered under another id, is driven like the env it subclasses
        cls = env_class(env_id)
        return any(issubclass(cls, env_class(item) if isinstance(item, str) else item) for item in self.envs)

    def supports(self, env_id: str, mode: str | None) -> bool:
        """Return whether this controller drives ``env_id`` in action mode ``mode``."""
        # (an env with one action space has no mode: the modes constrain only envs that have several)
        return self._supports_env(env_id) and (self.action_modes is None or mode is None or mode in self.action_modes)

    def check(self, env_id: str, mode: str | None) -> None:
        """Raise ControllerSupportError (one line, naming what is supported) unless ``supports``."""
        if not self.supports(env_id, mode):
            # name the mode only when the env itself is supported: then the mode is what is wrong
            on = env_id if not self._supports_env(env_id) else f"{env_id} with action_mode {mode!r}"
            raise ControllerSupportError(f"controller {self.name!r} does not support {on}; {self.support_text()}")

    def env_names(self) -> list[str]:
        """Return the supported envs as ids (a class as the evcorridor ids registered for it), or ['any']."""
        if self.envs is None:
            return ["any"]
        names: list[str] = []
        for item in self.envs:
            if isinstance(item, str):
                names.append(item)
            else:
                ids = [i for i in ALL_IDS if issubclass(env_class(i), item)]
                names += ids or [item.__qualname__]
        return names

    def support_text(self) -> str:
        """Return what this controller supports as a phrase, e.g. "it supports X; Y, Z with action_mode 'raw'"
        (the modes named only for the envs that have several)."""
        if self.envs is None:
            names, one_space = ["any env"], []
        else:
            names = self.env_names()
            one_space = [
                n for n in names if n in ALL_IDS and "action_mode" not in env_class(n).config_class.model_fields
            ]
        if self.action_modes is None:
            return f"it supports {', '.join(names)}"
        modes = " with action_mode " + " or ".join(map(repr, self.action_modes))
        moded = [n for n in names if n not in one_space]
        parts = ([", ".join(one_space)] if one_space else []) + ([", ".join(moded) + modes] if moded else [])
        return "it supports " + "; ".join(parts)


_REGISTRY: dict[str, ControllerEntry] = {}


def register(entry: ControllerEntry, *, replace_existing: bool = False) -> ControllerEntry:
    """Add ``entry`` under its name and return it; a taken name raises ValueError unless ``replace_existing``."""
    if entry.name in _REGISTRY and not replace_existing:
        raise ValueError(f"a controller named {entry.name!r} is already registered")
    _REGISTRY[entry.name] = entry
    return entry


def _as_entry(name: str, obj: Any, origin: str) -> ControllerEntry:
    """Return ``obj`` (an entry, a class with ``for_env`` or a factory) as an entry named ``name``."""
    if isinstance(obj, ControllerEntry):
        return obj if obj.name == name else replace(obj, name=name)
    factory = getattr(obj, "for_env", obj)  # a controller class is built by its for_env, as the built-ins are
    if not callable(factory):
        raise ControllerLookupError(f"{origin} is neither a ControllerEntry nor a factory env -> controller")
    doc = (getattr(obj, "__doc__", None) or "").strip().splitlines()
    return ControllerEntry(name, factory, doc[0] if doc else f"from {origin}")


def _entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    """Return the installed packages' controller entry points by name (built-in names win)."""
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP) if ep.name not in _REGISTRY}


def _load_entry_point(ep: importlib.metadata.EntryPoint) -> ControllerEntry:
    try:
        obj = ep.load()
    except Exception as exc:  # a broken plug-in must be named, not crash the listing with a traceback
        raise ControllerLookupError(
            f"controller {ep.name!r} (entry point {ep.value}) cannot be loaded: {type(exc).__name__}: {exc}"
        ) from exc
    return _as_entry(ep.name, obj, f"entry point {ep.name} = {ep.value}")


def get(name: str) -> ControllerEntry:
    """Return the entry for a registered name, an installed entry point's name or a ``"module:factory"``."""
    if name in _REGISTRY:
        return _REGISTRY[name]
    eps = _entry_points()
    if name in eps:
        return _load_entry_point(eps[name])
    if ":" in name:
        return _as_entry(name, load_object(name), name)
    raise ControllerLookupError(
        f"unknown controller {name!r}; available: {', '.join([*_REGISTRY, *eps])} (or module:factory)"
    )


def resolve(spec: str) -> ControllerEntry:
    """Return the entry of any controller spec: a registered or entry-point name, a ``"module:factory"``,
    or the path of a model saved by ``evcorridor train`` (``.zip``; needs the ``rl`` extra). Every
    failure raises ControllerLookupError with one line."""
    if spec.endswith(".zip"):
        try:
            from evcorridor.learning.train import model_entry
        except ImportError as exc:
            raise ControllerLookupError(
                f"a model file needs stable-baselines3: pip install 'evcorridor[rl]' ({exc})"
            ) from exc
        try:
            return model_entry(spec)
        except ValueError as exc:
            raise ControllerLookupError(str(exc)) from exc
    return get(spec)


def config_for(entry: ControllerEntry, env_id: str, config: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Return ``config`` with the action mode ``entry`` drives set (its first, unless ``config`` names one):
    the traffic is the same in every mode, so each controller runs a scenario in its own. Raises
    ControllerSupportError when ``entry`` cannot drive ``env_id`` so configured."""
    config = dict(config or {})
    has_modes = "action_mode" in env_class(env_id).config_class.model_fields
    if has_modes and entry.action_modes is not None and "action_mode" not in config:
        config["action_mode"] = entry.action_modes[0]
    entry.check(env_id, action_mode(env_id, config))
    return config


def entries() -> tuple[list[ControllerEntry], list[str]]:
    """Return every available entry (registered first, then entry points) and the errors of those that failed."""
    found, errors = list(_REGISTRY.values()), []
    for ep in _entry_points().values():
        try:
            found.append(_load_entry_point(ep))
        except ControllerLookupError as exc:
            errors.append(str(exc))
    return found, errors


def baseline_name(env: gym.Env | str) -> str:
    """Return the name of the non-learning baseline of ``env`` (an env or an env id): Webster fixed
    time for the intersection, the actuated timing for the multi-junction envs, giving way (nothing to
    command) for the roundabout."""
    from evcorridor.envs.intersection import IntersectionEnv
    from evcorridor.envs.roundabout import RoundaboutEnv

    cls = env_class(env) if isinstance(env, str) else type(env.unwrapped)
    if issubclass(cls, RoundaboutEnv):
        return "give-way"
    return "fixed-time" if issubclass(cls, IntersectionEnv) else "actuated"


_NETWORK_ENVS = ("EVCorridor/Corridor-v2", "EVCorridor/Grid-v2", "EVCorridor/Arterial-v2", *RESCO_IDS)
register(
    ControllerEntry(
        "fixed-time",
        "evcorridor.controllers.fixed_time:FixedTimeController.for_env",
        "Webster fixed-time plan from the configured demand (networks: coordinated on a common cycle, "
        "offsets for eastbound progression); never opens an emergency lane",
        envs=("EVCorridor/Intersection-v2", *_NETWORK_ENVS),
        action_modes=("raw",),
    )
)
register(
    ControllerEntry(
        "actuated",
        "evcorridor.controllers.actuated:actuated_for_env",
        "gap-out/max-out actuated timing at every junction (networks: their own, no intervention)",
        envs=("EVCorridor/Intersection-v2", *_NETWORK_ENVS),
        action_modes=("operator",),
    )
)
register(
    ControllerEntry(
        "green-wave",
        "evcorridor.controllers.actuated:OperatorRuleController.for_env",
        "green wave over the junctions ahead of the ambulance, every step",
        envs=_NETWORK_ENVS,
        action_modes=("operator",),
        parameters={"intervention": "green_wave"},
    )
)
register(
    ControllerEntry(
        "max-pressure",
        "evcorridor.controllers.max_pressure:MaxPressureController.for_env",
        "max-pressure (Varaiya 2013) phase choice at every junction after a minimum green",
        envs=("EVCorridor/Intersection-v2", *_NETWORK_ENVS),
        action_modes=("raw",),
    )
)
register(
    ControllerEntry(
        "preemption",
        "evcorridor.controllers.preemption:for_env",
        "ambulance's phase early enough to flush its queue (a green wave timed to its speed on a "
        "corridor), its lane opened if that cannot clear in time; fixed-time / max-pressure otherwise",
        envs=("EVCorridor/Intersection-v2", *_NETWORK_ENVS),
        action_modes=("raw",),
    )
)
register(
    ControllerEntry(
        "recommendations",
        "evcorridor.recommend.operational:RecommendationController.for_env",
        "follows the traffic-sense recommendations: preemption, emergency lane, adaptive green split "
        "(and rerouting the ambulance on a grid)",
        envs=("EVCorridor/Intersection-v2", *_NETWORK_ENVS),
        action_modes=("raw",),
    )
)
register(
    ControllerEntry(
        "operator-preemption",
        "evcorridor.controllers.preemption:OperatorPreemptionController.for_env",
        "once the ambulance is detected: its emergency lanes opened where its path ahead is queued, "
        "else a green wave ahead of it; lanes closed after it",
        envs=_NETWORK_ENVS,
        action_modes=("operator",),
    )
)
register(
    ControllerEntry(
        "operator-preemption-reroute",
        "evcorridor.controllers.preemption:OperatorPreemptionController.for_env",
        "operator-preemption that also reroutes the ambulance when another next link is estimated "
        "10 s faster (free-flow time plus 2 s per halted vehicle)",
        envs=("EVCorridor/Grid-v2",),
        action_modes=("operator",),
        parameters={"reroute": True},
    )
)
register(
    ControllerEntry(
        "give-way",
        "evcorridor.controllers.give_way:GiveWayController.for_env",
        "nothing to command: drivers give way at every entry (the roundabout's only policy)",
        envs=("EVCorridor/Roundabout-v3",),
    )
)
