"""Exceptions shared across evcorridor; a module of its own so that any package can raise them.

>>> from evcorridor.scenario.config import IntersectionConfig
>>> try:
...     IntersectionConfig.from_dict({"lanes": 3.0})
... except ConfigError as exc:
...     print(exc)
config field 'lanes' must be an integer in [2, 4], got 3.0 (float)
>>> issubclass(ConfigError, ValueError)  # callers may catch either
True
"""

from __future__ import annotations


class ConfigError(ValueError):
    """A configuration value or key is invalid; the message names it."""


__all__ = ["ConfigError"]
