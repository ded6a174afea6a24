"""The generated docs (the environment reference, the shipped models' table) match the code and the data."""

from __future__ import annotations

from pathlib import Path

from evcorridor.envs.docs import render

ROOT = Path(__file__).resolve().parents[2]


def test_environments_page_is_current() -> None:
    page = Path(__file__).resolve().parents[2] / "docs" / "environments.md"
    assert page.read_text() == render(), (
        "docs/environments.md is stale: python -m evcorridor.envs.docs > docs/environments.md"
    )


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
