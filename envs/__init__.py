"""The benchmark's suites (one TOML file per track), installed as ``evcorridor.suites``.

Load one with ``evcorridor.evaluation.suite.load_suite(name)``; this file only makes the
folder a package so the TOML files install with evcorridor.
"""
