"""The leaderboard as one web page: every track's results in a table the reader sorts and filters.

:func:`results_page` reads the committed ``<track>.json`` files (the same data as the Markdown
tables and the figures) and returns a Markdown page with one HTML table, a row per controller and
scenario, filters for track and demand level and every track's figures. The documentation site
builds it at build time (``docs/hooks/leaderboard_page.py``), so it never goes stale;
``docs/javascripts/results.js`` sorts by a clicked column and applies the filters, in the
browser, with no server.

>>> from pathlib import Path
>>> page = results_page(Path(__file__).resolve().parents[2] / "leaderboards")
>>> "# Results" in page and 'data-track="corridor"' in page
True
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

from evcorridor.leaderboard.report import FIGURES, ci_text, signed_text
from evcorridor.learning.hyperparams import ALGOS

# (column title, the scenario's key in <track>.json); the definitions follow the table
COLUMNS: tuple[tuple[str, str], ...] = (
    ("ambulance response time [s]", "ev_response_time_s"),
    ("vs reference [s]", "ev_response_time_s_vs_reference"),
    ("mean delay [s/veh]", "mean_delay_s"),
    ("delay vs reference [s/veh]", "mean_delay_s_vs_reference"),
    ("mean queue [veh]", "mean_queue_veh"),
    ("score", "score"),
)


def _tracks(leaderboards: Path) -> list[dict[str, Any]]:
    return [json.loads(p.read_text()) for p in sorted(leaderboards.glob("*.json")) if p.stem != "submission.schema"]


def _cell(value: Any, digits: int = 1) -> str:
    """One numeric cell: the value with its interval shown, the value alone in ``data-value`` for sorting."""
    if value is None:  # an incomplete controller's missing scenario
        return '<td data-value="">-</td>'
    if isinstance(value, dict):
        return f'<td data-value="{value["value"]:.6g}">{ci_text(value, digits)}</td>'
    return f'<td data-value="{float(value):.6g}">{float(value):.{max(digits, 3)}f}</td>'


def results_page(leaderboards: Path) -> str:
    """Return the results page (Markdown with one HTML table) for the tracks in ``leaderboards``."""
    tracks = _tracks(leaderboards)
    levels = sorted({s["demand_level"] for t in tracks for s in t["suite"]["scenarios"].values()})
    out = [
        "---",
        "hide: [navigation, toc]",  # the table needs the page's width
        "---",
        "",
        "# Results",
        "",
        "Every controller on every track and scenario of the leaderboard, as committed in `leaderboards/`:",
        "means over the suite's seeds with 95% bootstrap intervals; differences against the track's",
        "reference controller are paired by seed. Click a column title to sort by it (again to reverse);",
        "the filters hide the other tracks or demand levels. The definitions are below the table.",
        "",
        '<div class="evc-filters">',
        '<label>track <select class="evc-filter" data-key="track"><option value="">all</option>',
        *(f'<option value="{html.escape(t["track"])}">{html.escape(t["track"])}</option>' for t in tracks),
        "</select></label>",
        '<label>demand level <select class="evc-filter" data-key="level"><option value="">all</option>',
        *(f'<option value="{lv:g}">{lv:g}</option>' for lv in levels),
        "</select></label>",
        "</div>",
        "",
        '<div class="evc-table"><table class="evc-results">',
        "<thead><tr>",
        '<th data-sort="text">track</th><th data-sort="text">scenario</th><th data-sort="number">demand level</th>'
        '<th data-sort="text">controller</th><th data-sort="number">rank</th>',
        *(f'<th data-sort="number">{html.escape(title)}</th>' for title, _ in COLUMNS),
        "</tr></thead>",
        "<tbody>",
    ]
    for t in tracks:
        for c in t["controllers"]:
            for name, s in c["scenarios"].items():
                spec = t["suite"]["scenarios"][name]
                rank = c["rank"] if c.get("rank") is not None else ""
                out.append(
                    f'<tr data-track="{html.escape(t["track"])}" data-level="{spec["demand_level"]:g}">'
                    f"<td>{html.escape(t['track'])}</td><td>{html.escape(name)}</td>"
                    f'<td data-value="{spec["demand_level"]:g}">{spec["demand_level"]:g}</td>'
                    f"<td><code>{html.escape(c['name'])}</code></td>"
                    f'<td data-value="{rank}">{rank}</td>'
                    + "".join(_cell(s.get(key), 3 if key == "score" else 1) for _, key in COLUMNS)
                    + "</tr>"
                )
    out += ["</tbody>", "</table></div>", "", "## Definitions", ""]
    definitions = tracks[0]["definitions"] if tracks else {}
    for key, text in definitions.items():
        out.append(f"- `{key}`: {text if isinstance(text, str) else json.dumps(text)}")
    out += ["", "Rank: the track's ranking by score IQM over its scenarios (see each track's table).", ""]
    for t in tracks:
        out += [f"## {t['track']}", "", f"{t['suite']['description']}; reference `{t['reference']}`.", ""]
        out += [f"![{t['track']} {fig}](figures/{t['track']}-{fig}.png)" for fig in FIGURES]
        out.append("")
    return "\n".join(out)


def learned_comparison(leaderboards: Path, scenarios: tuple[str, ...] = ("medium", "high")) -> str:
    """Return a Markdown table: per track, the learned controllers and the best rule (by score IQM) with
    their score IQM and, per scenario (learned: rows named by an algorithm of ``hyperparams.ALGOS``, as the
    leaderboard names the shipped models), the ambulance response time and the paired differences to the
    reference in response time and mean delay (95% intervals)."""
    head = "| track | controller | score IQM | scenario | ambulance response [s] | vs reference [s] | delay vs reference [%] |"
    lines = [head, "| --- | --- | --- | --- | --- | --- | --- |"]
    for t in _tracks(leaderboards):
        by_name = {c["name"]: c for c in t["controllers"] if c["complete"]}
        rules = [c for n, c in by_name.items() if n not in ALGOS and n != t["reference"]]
        if not any(n in by_name for n in ALGOS) or not rules:
            continue
        best = max(rules, key=lambda c: c["score"]["value"])
        ref = by_name[t["reference"]]["scenarios"]
        for c in [by_name[n] for n in ALGOS if n in by_name] + [best]:
            label = f"`{c['name']}`" + (" (best rule)" if c is best else "")
            for i, sc in enumerate(scenarios):
                s, base = c["scenarios"][sc], ref[sc]["mean_delay_s"]["value"]
                d = s["mean_delay_s_vs_reference"]
                pct = f"{100 * d['value'] / base:+.1f} [{100 * d['low'] / base:+.1f}, {100 * d['high'] / base:+.1f}]"
                lines.append(
                    f"| {t['track'] if i == 0 else ''} | {label if i == 0 else ''} | "
                    f"{ci_text(c['score'], 3) if i == 0 else ''} | {sc} | {ci_text(s['ev_response_time_s'])} | "
                    f"{signed_text(s['ev_response_time_s_vs_reference'])} | {pct} |"
                )
    return "\n".join(lines)
