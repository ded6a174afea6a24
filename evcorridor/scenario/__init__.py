"""Scenario configuration: every env's typed, validated config (:mod:`.config`).

>>> from evcorridor.scenario.config import ConfigError, IntersectionConfig
>>> cfg = IntersectionConfig.from_dict({"horizon_s": 60, "lanes": 2})
>>> cfg.lanes, cfg.ev_entry_time_s  # the ambulance's entry window follows the horizon: (0.1, 0.3) x 60 s
(2, (6.0, 18.0))
>>> try:
...     IntersectionConfig.from_dict({"horizon": 60})
... except ConfigError as exc:
...     print(str(exc).split(";")[0])
unknown config key(s) for IntersectionConfig: 'horizon' (did you mean 'horizon_s'?)
>>> cfg.replace(lanes=4).lanes  # configs are frozen: a changed copy
4
"""
