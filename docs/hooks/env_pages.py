"""A build hook: one page per environment, with a frame the env draws itself, generated at build time."""

from __future__ import annotations

from mkdocs.structure.files import File

from evcorridor.envs.docs import env_frame, env_page, page_name, png
from evcorridor.envs.registration import ALL_IDS


def on_files(files, config):
    """Add ``environments/<task>.md`` and its ``.png`` frame for every current env id."""
    for env_id in ALL_IDS:
        name = page_name(env_id)
        files.append(File.generated(config, f"environments/{name}.md", content=env_page(env_id)))
        files.append(File.generated(config, f"environments/{name}.png", content=png(env_frame(env_id))))
    return files
