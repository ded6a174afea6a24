"""The leaderboard: every controller on every track, paired statistics, tables, figures, submissions.

A track's plan (:mod:`.run`), its episodes run, then scored (:mod:`.board`):

>>> from evcorridor.evaluation.campaign import run_plan
>>> from evcorridor.leaderboard.board import score_track
>>> from evcorridor.leaderboard.run import plan_leaderboard
>>> (plan,) = plan_leaderboard(["roundabout"], quick=True, controllers=["give-way"])
>>> records = run_plan([t for ts in plan.tasks.values() for t in ts], backend="serial", time_limit_s=None)
>>> by_key = {r["key"]: r for r in records}
>>> table = score_track(plan.suite, {n: [by_key[t.key] for t in ts] for n, ts in plan.tasks.items()}, plan.reference)
>>> row = table["controllers"][0]
>>> row["name"], row["rank"], list(row["scenarios"])
('give-way', 1, ['medium', 'high'])
>>> round(row["scenarios"]["medium"]["ev_response_time_s"]["value"], 1)  # mean over 5 seeds [s]
58.5
"""
