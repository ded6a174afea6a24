"""Controllers: every one exposes stable-baselines3's ``predict()``; :mod:`.registry` names them.

>>> import gymnasium as gym, evcorridor
>>> from evcorridor.controllers import baseline_for
>>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> controller = baseline_for(env)  # Webster fixed time on the intersection
>>> action, state = controller.predict(obs)
>>> int(action), state  # phase 1; the recurrent state is the plan's clock [s]
(1, (array([1.]),))
>>> obs, reward, terminated, truncated, info = env.step(action)
"""

from __future__ import annotations

from evcorridor.controllers.base import Controller


def baseline_for(env) -> Controller:
    """Return the default non-learning baseline of ``env``: Webster fixed time for the
    intersection, the actuated timing for the multi-junction envs."""
    from evcorridor.controllers import registry

    return registry.get(registry.baseline_name(env)).make(env)


__all__ = ["Controller", "baseline_for"]
