"""Road networks: a layout as data (:mod:`.spec`), its generators, and the builder of the lane graph.

A generator (:mod:`.lattice`, :mod:`.arterial`, :mod:`.roundabout`; :mod:`.intersection` for one
junction; :mod:`.sumo` reads a SUMO network) writes a :class:`~evcorridor.network.spec.NetworkSpec`; :func:`~evcorridor.network.build.build_network`
turns any spec into the :class:`~evcorridor.network.lane_graph.LaneGraph` the traffic core runs on.
A T-junction, the west-east road with a stem to the south:

>>> from evcorridor.network.build import build_network
>>> from evcorridor.network.spec import ArmSpec, JunctionSpec, NetworkSpec
>>> road = ArmSpec(lanes_in=2, lanes_out=2, to=-1, entry_length_m=100.0, exit_length_m=100.0)  # to the boundary
>>> t_junction = JunctionSpec(0.0, 0.0, arms=(None, road, road, road))  # arms N, E, S, W
>>> spec = NetworkSpec((t_junction,), speed_limit_mps=13.9, turn_lateral_accel_mps2=2.0, ev_speed_factor=1.3,
...                    max_route_junctions=1, name="T-junction")
>>> network = build_network(spec)
>>> network.phases  # the default plan: one phase per approach
(('EL', 'ET'), ('WT', 'WR'), ('SL', 'SR'))
>>> network.graph.n_approaches, network.graph.n_lanes
(3, 30)
"""
