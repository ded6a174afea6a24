"""Driver-model parameter presets for the vectorized core.

The car-following law is highway-env's IDM (``IDMVehicle.acceleration``):

    a = a_max_comf * (1 - (v / v0)**delta - (s_star / s)**2)
    s_star = s0 + v * T + v * dv / (2 * sqrt(a_max_comf * b))

where ``s`` is the gap to the leader. highway-env measures ``s`` centre to centre
(its ``DISTANCE_WANTED`` = 10 m includes a 5 m car length); the core measures it
front to front minus ``l_eff``, so ``l_eff = 0`` reproduces highway-env exactly and
``l_eff = leader length`` gives the usual bumper-to-bumper IDM.

>>> PRESETS["urban"].T, PRESETS["highway-env"].T  # desired time gap [s]
(1.0, 1.5)
>>> URBAN.jam_spacing_m(5.0), HIGHWAY_ENV.jam_spacing_m(5.0)  # standing cars of 5 m, front to front [m]
(7.0, 10.0)
>>> float(URBAN.as_array()[P_T])  # the kernel reads the parameters by index
1.0
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DriverParams:
    """IDM + MOBIL parameters (units in comments)."""

    a: float  # comfortable acceleration [m/s2]
    b: float  # comfortable deceleration, positive [m/s2]
    s0: float  # jam distance, measured as the gap minus l_eff [m]
    T: float  # desired time gap [s]
    delta: float  # free-road exponent [-]
    acc_max: float  # acceleration clip, both signs [m/s2]
    length_in_gap: bool  # True: gap is bumper to bumper; False: front to front (highway-env)
    politeness: float  # MOBIL politeness [-]
    lc_min_gain: float  # MOBIL threshold [m/s2]
    lc_max_braking: float  # max braking a lane change may impose on the new follower [m/s2]
    lc_delay: float  # time between discretionary lane-change decisions [s]
    anticipate_turns: bool  # slow down before a slower turn (highway-env's IDMVehicle does not)

    def jam_spacing_m(self, vehicle_length_m: float) -> float:
        """Return the front-to-front spacing of standing vehicles of ``vehicle_length_m`` [m]."""
        if self.length_in_gap:
            return vehicle_length_m + self.s0
        # front to front (highway-env): s0 includes the length; at least 0.5 m between bumpers
        return vehicle_length_m + max(self.s0 - vehicle_length_m, 0.5)

    def as_array(self) -> np.ndarray:
        """Return the parameters in the order the core kernel reads them (``P_*``)."""
        return np.array(
            [
                self.a,
                self.b,
                self.s0,
                self.T,
                self.delta,
                self.acc_max,
                1.0 if self.length_in_gap else 0.0,
                self.politeness,
                self.lc_min_gain,
                self.lc_max_braking,
                self.lc_delay,
                1.0 if self.anticipate_turns else 0.0,
            ],
            dtype=np.float64,
        )


# Index of each parameter in ``DriverParams.as_array()``.
P_A, P_B, P_S0, P_T, P_DELTA, P_ACC_MAX, P_LEN_IN_GAP, P_POLITE, P_LC_GAIN, P_LC_BRAKE, P_LC_DELAY, P_ANTICIPATE = (
    range(12)
)

HIGHWAY_ENV = DriverParams(
    # highway_env.vehicle.behavior.IDMVehicle's class constants, unchanged.
    a=3.0,
    b=5.0,
    s0=10.0,  # DISTANCE_WANTED = 5 m + LENGTH, centre to centre
    T=1.5,
    delta=4.0,
    acc_max=6.0,
    length_in_gap=False,
    politeness=0.0,
    lc_min_gain=0.2,
    lc_max_braking=2.0,
    lc_delay=1.0,
    anticipate_turns=False,
)

URBAN = DriverParams(
    # Calibrated for signalized arterials: Treiber & Kesting's city-traffic T = 1.0 s and
    # s0 = 2 m (bumper to bumper), with a and b raised from their 1.0 / 1.5 m/s2 so that a
    # standing queue discharges at about 1,800 veh/h/lane, inside HCM's base saturation
    # flow band (docs/traffic-model.md; measured in tests/sim/test_traffic_sanity.py).
    a=2.0,
    b=3.0,
    s0=2.0,
    T=1.0,
    delta=4.0,
    acc_max=6.0,
    length_in_gap=True,
    politeness=0.1,
    lc_min_gain=0.2,
    lc_max_braking=2.0,
    lc_delay=1.0,
    anticipate_turns=True,
)

PRESETS: dict[str, DriverParams] = {"urban": URBAN, "highway-env": HIGHWAY_ENV}
