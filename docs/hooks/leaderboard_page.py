"""A build hook: the results page and the leaderboard's figures, generated from ``leaderboards/`` at build time."""

from __future__ import annotations

from pathlib import Path

from mkdocs.structure.files import File

from evcorridor.leaderboard.page import results_page

LEADERBOARDS = Path(__file__).resolve().parents[2] / "leaderboards"


def on_files(files, config):
    """Add ``results.md`` (rendered from the committed tables) and ``figures/*.png`` to the site."""
    files.append(File.generated(config, "results.md", content=results_page(LEADERBOARDS)))
    for png in sorted((LEADERBOARDS / "figures").glob("*.png")):
        files.append(File.generated(config, f"figures/{png.name}", abs_src_path=str(png)))
    return files
