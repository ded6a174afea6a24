"""The traffic simulation: seeded demand, driver models, signal timing and the compiled core.

:mod:`.demand` draws an episode's arrivals, :class:`~evcorridor.sim.core.TrafficCore` runs them on a
network's lane graph with a driver model (:mod:`.params`, :mod:`.weather`) in compiled code
(:mod:`.kernel`); the envs command its signals, emergency lanes and routes.

>>> import numpy as np
>>> from evcorridor.network.intersection import build_intersection
>>> from evcorridor.scenario.config import IntersectionConfig
>>> from evcorridor.sim import kernel as K
>>> from evcorridor.sim.core import CoreSettings, TrafficCore
>>> from evcorridor.sim.demand import poisson_arrivals
>>> from evcorridor.sim.params import PRESETS
>>> cfg = IntersectionConfig(lanes=2)
>>> core = TrafficCore(build_intersection(cfg).graph, PRESETS["urban"], CoreSettings.from_config(cfg))
>>> arrivals = poisson_arrivals(np.random.default_rng(0), np.array(cfg.demand_vph), np.array(cfg.turn_ratios), 600.0)
>>> core.reset(arrivals, ev_time=20.0, ev_approach=3)  # the ambulance enters from the west at 20 s
>>> for t in range(0, 120, 20):  # each phase in turn for 20 s
...     core.request_phase(0, (t // 20) % 4)
...     core.advance(20.0)
>>> core.time, core.ev_done(), round(float(core.sf[K.SF_EV_EXIT]), 1)  # it left at 52.8 s
(120.0, True, 52.8)
"""
