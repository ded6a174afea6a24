"""Evaluation: controllers over seeded episodes, scored with confidence intervals.

A suite (:mod:`.suite`) names a track's scenarios and seeds; :mod:`.campaign` plans one task per
episode (:mod:`.tasks`) and runs them on a backend (:mod:`.backends`), logging every record as it
finishes (:mod:`.store`); :mod:`.statistics` summarizes the metrics. :func:`.runner.evaluate` is the
plain loop over seeds.

>>> from evcorridor.evaluation.campaign import plan_tasks, run_plan
>>> from evcorridor.evaluation.statistics import summarize
>>> from evcorridor.evaluation.suite import load_suite
>>> suite = load_suite("roundabout").restricted(["light"], n_seeds=3)
>>> records = run_plan(plan_tasks("give-way", suite), backend="serial", time_limit_s=None)
>>> [(r["scenario"], r["seed"], r["status"]) for r in records]
[('light', 10000, 'ok'), ('light', 10001, 'ok'), ('light', 10002, 'ok')]
>>> s = summarize([r["metrics"]["ev_response_time_s"] for r in records])
>>> round(s.mean, 1), s.n
(45.5, 3)
"""
