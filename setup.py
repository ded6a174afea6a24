"""The one thing pyproject.toml cannot say: the suites in ``envs/`` install as the package ``evcorridor.suites``."""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["evcorridor*"]), "evcorridor.suites"],
    package_dir={"evcorridor.suites": "envs"},
)
