"""The benchmark's gymnasium environments, registered as ``EVCorridor/...`` when evcorridor is imported.

One module per env (``intersection.py``, ``corridor.py``, ``grid.py``, ``arterial.py``,
``roundabout.py``; RESCO's scenarios read from SUMO files, ``resco.py``) on a shared base (``base.py``, ``network_env.py``); every episode reports its
metrics (:mod:`evcorridor.envs.metrics`) in the last step's ``info``.

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Roundabout-v3", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> done = False
>>> while not done:
...     obs, reward, terminated, truncated, info = env.step(0)  # the roundabout's one action
...     done = terminated or truncated
>>> info["metrics"]["collisions"], info["metrics"]["vehicles_served"] > 0
(0, True)
"""
