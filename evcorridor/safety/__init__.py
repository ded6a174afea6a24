"""Safety verification: an independent per-substep checker and soak runs over random actions.

>>> result = soak("EVCorridor/Intersection-v2", 2, horizon_s=30)  # 2 episodes at maximum demand
>>> result.episodes, result.steps, result.ev_entered, result.findings
(2, 60, 2, 0)
"""

from evcorridor.safety.checker import CHECKS, SafetyMonitor, SafetyReport
from evcorridor.safety.soak import SoakResult, soak

__all__ = ["CHECKS", "SafetyMonitor", "SafetyReport", "SoakResult", "soak"]
