"""Learned controllers: training stable-baselines3 agents on the benchmark envs, reproducibly.

:func:`evcorridor.learning.train.train` (``evcorridor train``) trains an agent with the
hyperparameters of :mod:`evcorridor.learning.hyperparams`, evaluates it on held-out seeds as it
learns, and leaves checkpoints, logs, the best model and a model card in its output directory.
Needs the ``rl`` extra (stable-baselines3 and torch); nothing else in evcorridor imports them.
"""
