"""Where RESCO's eight scenarios (Ault & Sharon 2021) live: their network and route files in the installed
``sumo-rl`` package (the ``[sumo]`` extra; not copied into this repository) and the window sumo-rl's
``resco_envs.py`` runs each for.

>>> RESCO["cologne1"].begin_s, RESCO["cologne1"].end_s  # 7:00-8:00
(25200.0, 28800.0)
>>> resco_dir("grid4x4").name
'grid4x4'
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Scenario:
    """One RESCO scenario: its files in sumo-rl's ``nets/RESCO/<name>/`` and the window sumo-rl runs [s]."""

    net: str
    routes: str
    begin_s: float
    end_s: float


RESCO: dict[str, Scenario] = {
    "cologne1": Scenario("cologne1.net.xml", "cologne1.rou.xml", 25200.0, 28800.0),
    "cologne3": Scenario("cologne3.net.xml", "cologne3.rou.xml", 25200.0, 28800.0),
    "cologne8": Scenario("cologne8.net.xml", "cologne8.rou.xml", 25200.0, 28800.0),
    "ingolstadt1": Scenario("ingolstadt1.net.xml", "ingolstadt1.rou.xml", 57600.0, 61200.0),
    "ingolstadt7": Scenario("ingolstadt7.net.xml", "ingolstadt7.rou.xml", 57600.0, 61200.0),
    "ingolstadt21": Scenario("ingolstadt21.net.xml", "ingolstadt21.rou.xml", 57600.0, 61200.0),
    "arterial4x4": Scenario("arterial4x4.net.xml", "arterial4x4_1.rou.xml", 0.0, 3600.0),
    "grid4x4": Scenario("grid4x4.net.xml", "grid4x4_1.rou.xml", 0.0, 3600.0),
}


def resco_dir(name: str) -> Path:
    """Return the directory of RESCO scenario ``name`` in the installed sumo-rl package; raises KeyError on an
    unknown name, ImportError without sumo-rl (``pip install "evcorridor[sumo]"``)."""
    if name not in RESCO:
        raise KeyError(f"unknown RESCO scenario {name!r}; known: {', '.join(RESCO)}")
    spec = importlib.util.find_spec("sumo_rl")  # (found, not imported: importing it needs SUMO_HOME)
    if spec is None or not spec.submodule_search_locations:
        raise ImportError('RESCO scenarios come with sumo-rl: pip install "evcorridor[sumo]"')
    return Path(next(iter(spec.submodule_search_locations))) / "nets" / "RESCO" / name
