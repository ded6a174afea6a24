"""A build hook: the docstrings' ``>>>`` sessions render as Python console code, not as block quotes.

Markdown reads ``>>>`` as a nested quote and ``[10000, 10001]`` as a link; mkdocstrings renders the
docstrings with the site's Markdown extensions, so one preprocessor (registered before the fenced
code one) turns each run of ``>>>`` lines and their output into a fenced ``pycon`` block.
"""

from __future__ import annotations

from markdown import Extension
from markdown.preprocessors import Preprocessor


class _DoctestFences(Preprocessor):
    def run(self, lines: list[str]) -> list[str]:
        out: list[str] = []
        in_fence = in_session = False
        for line in lines:
            stripped = line.lstrip()
            if stripped.startswith("```"):
                in_fence = not in_fence
            if not in_fence and not in_session and stripped.startswith(">>>"):
                indent = line[: len(line) - len(stripped)]
                out += ["", f"{indent}```pycon"]
                in_session = True
            elif in_session and not stripped:
                out += [f"{indent}```", ""]
                in_session = False
            out.append(line)
        if in_session:
            out.append(f"{indent}```")
        return out


class DoctestFences(Extension):
    """Fence ``>>>`` sessions as ``pycon`` code."""

    def extendMarkdown(self, md) -> None:  # noqa: N802 (Markdown's name)
        md.preprocessors.register(_DoctestFences(md), "doctest_fences", 40)  # before fenced code (25)


def on_config(config):
    """Add the extension to the site's (and so to mkdocstrings') Markdown."""
    config.markdown_extensions.append(DoctestFences())
    return config
