"""Traffic-sense recommendations: what to do now, why, and what it is expected to do.

:mod:`evcorridor.recommend.operational` reads one sensed observation of Intersection-v1 and
returns recommendations, each a machine-readable action with a reason naming the quantities it
rests on; :class:`~evcorridor.recommend.operational.RecommendationController` follows them.
"""

from evcorridor.recommend.operational import Recommendation, RecommendationController, Recommender

__all__ = ["Recommendation", "RecommendationController", "Recommender"]
