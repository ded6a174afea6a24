"""Instantaneous fuel and CO2 of ordinary traffic: SUMO's HBEFA3-based model.

SUMO (Krajzewicz et al., "Second generation of pollutant emission models for SUMO",
2015, doi:10.1007/978-3-319-15024-6_12) fits HBEFA 3.1 per emission class as

    E = max((c0 + c1 a v + c2 a^2 v + c3 v + c4 v^2 + c5 v^3) / 3.6, 0)   [mg/s]

with v in m/s and a in m/s2 (the fit is in g/h; / 3.6 gives mg/s). Coefficients of
the class PC_G_EU4 (petrol passenger car, Euro 4; SUMO's long-time default) from
eclipse-sumo/sumo ``src/utils/emissions/HelpersHBEFA3.cpp``. The core integrates the
rate of every ordinary vehicle every substep; fuel mass converts to litres at 742 g/l.

>>> def rates_mg_s(v, a):  # fuel and CO2 [mg/s] at speed v [m/s] and acceleration a [m/s2]
...     return HBEFA3_PC_G_EU4 @ np.array([1.0, a * v, a * a * v, v, v**2, v**3])
>>> [round(float(r), 1) for r in rates_mg_s(0.0, 0.0)]  # standing, engine running (SUMO reports the same)
[837.2, 2624.7]
>>> fuel, co2 = rates_mg_s(13.9, 0.0)  # cruising at 50 km/h
>>> round(float(fuel) * 3.6 / PETROL_DENSITY_G_PER_L, 2)  # [l/h]
3.62
"""

from __future__ import annotations

import numpy as np

# rows: fuel (mass), CO2; columns c0..c5 of the formula above, already divided by 3.6
HBEFA3_PC_G_EU4 = (
    np.array(
        [
            [3014.0, 299.3, 0.0, -149.0, 9.014, 0.0],  # fuel
            [9449.0, 938.4, 0.0, -467.1, 28.26, 0.0],  # CO2
        ]
    )
    / 3.6
)
PETROL_DENSITY_G_PER_L = 742.0
