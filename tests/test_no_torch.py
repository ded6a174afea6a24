"""The benchmark needs no torch: no evcorridor module but the learners (``NEEDS_RL``) and no run of
the main job imports torch or stable-baselines3 (they come only with the ``rl`` and ``test`` extras)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAIN_JOB = """
import importlib, pkgutil, sys
import evcorridor
from evcorridor.cli import app
from evcorridor.learning import NEEDS_RL
for info in pkgutil.walk_packages(evcorridor.__path__, prefix="evcorridor."):
    if info.name not in NEEDS_RL:
        importlib.import_module(info.name)
for args in (["evaluate", "--controller", "fixed-time", "--seeds", "1"], ["controllers"]):
    try:
        app(args)
    except SystemExit as exc:
        assert exc.code in (0, None), (args, exc.code)
print(sorted({m.split(".")[0] for m in sys.modules} & {"torch", "stable_baselines3"}))
"""


def test_main_job_imports_neither_torch_nor_sb3() -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(
        [sys.executable, "-c", MAIN_JOB], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]", proc.stdout
