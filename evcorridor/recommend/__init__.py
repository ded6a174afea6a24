"""Traffic-sense recommendations: what to do now, why, and what it is expected to do.

:mod:`evcorridor.recommend.operational` reads one sensed observation (Intersection-v2, or a network
env in the raw action mode) and returns recommendations, each a machine-readable action with a
reason naming the quantities it rests on;
:class:`~evcorridor.recommend.operational.RecommendationController` follows them.
:mod:`evcorridor.recommend.planning` measures the design what-ifs of a scenario.

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> controller = RecommendationController.for_env(env, record=True)
>>> done = False
>>> while not done:
...     action, _ = controller.predict(obs)
...     obs, reward, terminated, truncated, info = env.step(action)
...     done = terminated or truncated
>>> sorted({rec.rule for step in controller.log for rec in step})  # the rules that fired
['emergency-lane', 'green-split', 'preemption']
>>> info["metrics"]["ev_completed"]
True
"""

from evcorridor.recommend.operational import (
    NetworkRecommender,
    Recommendation,
    RecommendationController,
    Recommender,
    recommender_for,
)

__all__ = ["NetworkRecommender", "Recommendation", "RecommendationController", "Recommender", "recommender_for"]
