"""Exceptions shared across evcorridor; a module of its own so that any package can raise them."""

from __future__ import annotations


class ConfigError(ValueError):
    """A configuration value or key is invalid; the message names it."""


__all__ = ["ConfigError"]
