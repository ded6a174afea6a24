"""Controllers: every one exposes stable-baselines3's ``predict()``; :mod:`.registry` names them."""

from __future__ import annotations

from evcorridor.controllers.base import Controller


def baseline_for(env) -> Controller:
    """Return the default non-learning baseline of ``env``: Webster fixed time for the
    intersection, the actuated timing for the multi-junction envs."""
    from evcorridor.controllers import registry

    return registry.get(registry.baseline_name(env)).make(env)


__all__ = ["Controller", "baseline_for"]
