"""Every tutorial runs end to end, with the small budget CI gives it (an environment variable, never an edit)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TUTORIALS = sorted((ROOT / "docs" / "tutorials").glob("*.py"))
BUDGET = {
    "EVCORRIDOR_TUTORIAL_SEEDS": "3",
    "EVCORRIDOR_TUTORIAL_STEPS": "2000",  # train_dqn.py, per env
    "EVCORRIDOR_TUTORIAL_VIDEO_FPS": "2",  # first_episode.py
}


def test_every_tutorial_has_its_page() -> None:
    pages = {p.read_text() for p in (ROOT / "docs" / "tutorials").glob("*.md")}
    for tutorial in TUTORIALS:
        assert any(f'--8<-- "docs/tutorials/{tutorial.name}"' in page for page in pages), tutorial.name


@pytest.mark.slow  # about a minute each
@pytest.mark.parametrize("tutorial", TUTORIALS, ids=[t.stem for t in TUTORIALS])
def test_the_tutorial_runs(tutorial: Path, tmp_path: Path) -> None:
    env = {**os.environ, **BUDGET, "EVCORRIDOR_TUTORIAL_OUT": str(tmp_path)}
    run = subprocess.run([sys.executable, str(tutorial)], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "verified" in run.stdout or "submission" not in tutorial.read_text()
