"""evcorridor: a benchmark for getting ambulances through signalized city traffic.

Importing the package registers the gymnasium environments (``EVCorridor/...``).
"""

from evcorridor.envs.registration import ENV_IDS, register_envs

__version__ = "0.4.0"
__all__ = ["ENV_IDS", "__version__", "register_envs"]

register_envs()
