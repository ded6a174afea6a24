"""Traffic-sense recommendations: what to do now, why, and what it is expected to do.

:mod:`evcorridor.recommend.operational` reads one sensed observation (Intersection-v2, or a network
env in the raw action mode) and returns recommendations, each a machine-readable action with a
reason naming the quantities it rests on;
:class:`~evcorridor.recommend.operational.RecommendationController` follows them.
:mod:`evcorridor.recommend.planning` measures the design what-ifs of a scenario.
"""

from evcorridor.recommend.operational import (
    NetworkRecommender,
    Recommendation,
    RecommendationController,
    Recommender,
    recommender_for,
)

__all__ = ["NetworkRecommender", "Recommendation", "RecommendationController", "Recommender", "recommender_for"]
