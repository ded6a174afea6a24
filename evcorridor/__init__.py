"""evcorridor: a benchmark for getting ambulances through signalized city traffic.

Importing the package registers the gymnasium environments (``EVCorridor/...``).

>>> import gymnasium as gym, evcorridor
>>> evcorridor.ENV_IDS[:2], evcorridor.RESCO_IDS[0]  # built-in networks; RESCO's scenarios ([sumo] extra)
(('EVCorridor/Intersection-v2', 'EVCorridor/Corridor-v2'), 'EVCorridor/RESCO-cologne1-v0')
>>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> env.observation_space.contains(obs)
True
"""

from evcorridor.envs.registration import ALL_IDS, ENV_IDS, RESCO_IDS, register_envs

__version__ = "0.4.0"
__all__ = ["ALL_IDS", "ENV_IDS", "RESCO_IDS", "__version__", "register_envs"]

register_envs()
