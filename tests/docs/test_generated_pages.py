"""The generated docs (the environment reference, the shipped models' table) match the code and the data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from evcorridor.envs.docs import PAGES, env_frame, env_page, page_name, png, render
from evcorridor.envs.registration import ENV_IDS, env_class
from evcorridor.envs.viewer import EV_COLOUR
from evcorridor.scenario.config import json_schema

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", PAGES)
def test_the_generated_pages_are_current(name: str) -> None:
    assert (ROOT / "docs" / name).read_text() == PAGES[name](), f"docs/{name} is stale: python -m evcorridor.envs.docs"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_each_env_page_has_every_option_its_history_and_a_frame_with_the_ambulance(env_id: str) -> None:
    page = env_page(env_id)
    for key in json_schema(env_class(env_id))["properties"]:
        assert f"| `{key}` |" in page, key
    history = page[page.index("## Version history") :]
    assert f"| `{env_id}` |" in history.splitlines()[4]  # the newest first
    frame = env_frame(env_id)
    assert (frame == np.array(EV_COLOUR, dtype=np.uint8)).all(axis=-1).sum() >= 40  # the ambulance is in it
    assert png(frame)[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_overview_links_every_env_page() -> None:
    for env_id in ENV_IDS:
        assert f"(environments/{page_name(env_id)}.md)" in render()


def test_the_shipped_models_table_is_current() -> None:
    from evcorridor.learning.train import cards_table

    text = (ROOT / "docs" / "learning.md").read_text()
    start = text.index("<!-- models-table")
    body = text[text.index("\n", start) + 1 : text.index("<!-- /models-table -->")].strip()
    assert body == cards_table(ROOT / "leaderboards" / "models"), "regenerate the table in docs/learning.md"


def test_the_api_reference_covers_every_subpackage() -> None:
    import importlib
    import pkgutil

    import evcorridor

    page = (ROOT / "docs" / "api.md").read_text()
    targets = [line.split(":::", 1)[1].strip() for line in page.splitlines() if line.startswith(":::")]
    for target in targets:
        importlib.import_module(target)  # a renamed module fails here, not only in the site build
    subpackages = {m.name for m in pkgutil.iter_modules(evcorridor.__path__) if m.ispkg}
    covered = {t.split(".")[1] for t in targets}
    assert subpackages <= covered, f"docs/api.md lists nothing from {sorted(subpackages - covered)}"


def _committed_leaderboards(tmp_path: Path) -> Path:
    """Return a folder with the committed ``leaderboards/*.json`` (the docs quote those): CI's main job
    re-runs the leaderboard without the rl extra first, which rewrites the tree's copies without the
    learned models. Outside a git checkout, the tree's own."""
    import subprocess

    names = [p.name for p in (ROOT / "leaderboards").glob("*.json")]
    for name in names:
        shown = subprocess.run(
            ["git", "-C", str(ROOT), "show", f"HEAD:leaderboards/{name}"], capture_output=True, text=True
        )  # fmt: skip
        if shown.returncode != 0:
            return ROOT / "leaderboards"
        (tmp_path / name).write_text(shown.stdout)
    return tmp_path


def test_the_learned_against_rules_table_is_current(tmp_path: Path) -> None:
    from evcorridor.leaderboard.page import learned_comparison

    text = (ROOT / "docs" / "learning.md").read_text()
    start = text.index("<!-- learned-table")
    body = text[text.index("\n", start) + 1 : text.index("<!-- /learned-table -->")].strip()
    expected = learned_comparison(_committed_leaderboards(tmp_path))
    assert body == expected, "regenerate the table in docs/learning.md"
