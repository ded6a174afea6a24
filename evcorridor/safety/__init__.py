"""Safety verification: an independent per-substep checker and soak runs over random actions."""

from evcorridor.safety.checker import CHECKS, SafetyMonitor, SafetyReport
from evcorridor.safety.soak import SoakResult, soak

__all__ = ["CHECKS", "SafetyMonitor", "SafetyReport", "SoakResult", "soak"]
