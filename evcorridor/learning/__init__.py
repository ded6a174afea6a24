"""Learned controllers: training agents on the benchmark envs, reproducibly.

:func:`evcorridor.learning.train.train` (``evcorridor train``) trains an agent with the
hyperparameters of :mod:`evcorridor.learning.hyperparams`, evaluates it on held-out seeds as it
learns, and leaves checkpoints, logs, the best model and a model card in its output directory.
The learners: stable-baselines3's DQN and PPO, the hybrid (:mod:`evcorridor.learning.hybrid`, DQN
with the traffic-sense recommendations) and tabular Q-learning (:mod:`evcorridor.learning.qlearning`).
They need the ``rl`` extra (stable-baselines3 and torch); only the modules in ``NEEDS_RL`` import
them when imported, everything else lazily.

>>> from evcorridor.learning.hyperparams import ALGOS
>>> ALGOS  # what ``evcorridor train --algo`` takes
('dqn', 'hybrid', 'qlearning', 'ppo')
>>> NEEDS_RL  # import these only with the rl extra; evcorridor.learning.train itself needs no torch
('evcorridor.learning.hybrid', 'evcorridor.learning.qlearning')
"""

NEEDS_RL: tuple[str, ...] = ("evcorridor.learning.hybrid", "evcorridor.learning.qlearning")
"""Modules that import torch and stable-baselines3 at import (their classes subclass SB3's)."""
