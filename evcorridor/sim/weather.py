"""Weather presets: lower desired speeds and longer headways, from published studies.

- rain (moderate, 2.5-10 mm/h): capacity at signalized intersections -9.18% for
  through traffic (Oyaro & Ben-Edigbe 2020, The Open Transportation Journal 14:214);
  arterial speeds on wet pavement -10% to -25% (FHWA Road Weather Management, "How do
  weather events impact roads?"): the lower bound, -10%, is used.
- snow (snow and slush building up): saturation flow -20%, speed -30% (Perrin, Martin &
  Hansen 2001, "Modifying signal timing during inclement weather", Transportation
  Research Record 1748, doi:10.3141/1748-08).

A preset scales the speed limits (desired speeds) and the IDM time gap and jam
distance; the headway factor was calibrated once so that the measured saturation flow
falls by the published share (tests/sim/test_weather.py measures it).

>>> from evcorridor.sim.params import URBAN
>>> snow = WEATHER_PRESETS["snow"]
>>> snowy = snow.apply(URBAN)
>>> snow.speed_factor, round(snowy.T, 2), round(snowy.s0, 2)  # 30% slower, time gap and jam distance +19%
(0.7, 1.19, 2.38)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from evcorridor.sim.params import DriverParams


@dataclass(frozen=True)
class Weather:
    """Multipliers applied to the clear-weather model."""

    speed_factor: float  # desired speeds and speed limits
    headway_factor: float  # IDM time gap T and jam distance s0
    target_saturation_drop: float  # the published reduction the preset reproduces

    def apply(self, params: DriverParams) -> DriverParams:
        """Return ``params`` with the longer headways of this weather."""
        return dataclasses.replace(params, T=params.T * self.headway_factor, s0=params.s0 * self.headway_factor)


WEATHER_PRESETS: dict[str, Weather] = {
    "clear": Weather(1.0, 1.0, 0.0),
    "rain": Weather(0.90, 1.12, 0.0918),
    "snow": Weather(0.70, 1.19, 0.20),
}
