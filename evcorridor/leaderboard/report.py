"""Write a scored track as ``<track>.json``, ``<track>.md`` and seaborn figures (PNG).

Every number in the Markdown tables and the figures is read from the track's JSON data, so
the three never disagree. Figures: per-metric bars with their 95% intervals, the ambulance's
response time against the delay to others (a Pareto view), and both against demand level.

Every estimate in the tables is written one way:

>>> ci_text({"value": 46.396, "low": 44.907, "high": 49.181})
'46.4 [44.9, 49.2]'
>>> signed_text({"value": -9.84, "low": -10.96, "high": -8.6})  # a difference to the reference
'-9.8 [-11.0, -8.6]'

:func:`markdown` is a track's page (``write_track`` writes it with the figures and the JSON), here of a
one-scenario cut of the roundabout track with made-up records:

>>> from evcorridor.evaluation.suite import load_suite
>>> from evcorridor.leaderboard.board import score_track
>>> suite = load_suite("roundabout").restricted(["light"], n_seeds=2)
>>> metrics = {"ev_response_time_s": 60.0, "ev_delay_s": 20.0, "mean_delay_s": 15.0, "mean_queue_veh": 3.0,
...            "throughput_vph": 900.0, "ev_completed": True, "collisions": 0, "red_violations": 0}
>>> records = [{"status": "ok", "scenario": "light", "seed": s, "metrics": metrics, "decisions": None}
...            for s in suite.seeds]
>>> page = markdown(score_track(suite, {"give-way": records}, reference="give-way"))
>>> page.splitlines()[0]
'# Leaderboard: roundabout'
>>> [line for line in page.splitlines() if line.startswith("## ")]
['## Ranking', '## Decision quality', '## Scenario `light`: demand level 0.5, baseline', '## Definitions']
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from evcorridor.files import write_bytes_atomic, write_json_atomic, write_text_atomic
from evcorridor.leaderboard.board import DEFINITIONS, SAFETY_COUNTERS, TABLE_METRICS

FIGURES = ("bars", "pareto", "demand")


def ci_text(e: dict[str, float], digits: int = 1) -> str:
    """Return an estimate as ``value [low, high]``."""
    return f"{e['value']:.{digits}f} [{e['low']:.{digits}f}, {e['high']:.{digits}f}]"


def signed_text(e: dict[str, float], digits: int = 1) -> str:
    """Return an estimate as ``+value [+low, +high]`` (a difference)."""
    return f"{e['value']:+.{digits}f} [{e['low']:+.{digits}f}, {e['high']:+.{digits}f}]"


def _seed_text(seeds: list[int]) -> str:
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(map(str, seeds))


def markdown(table: dict[str, Any], figure_names: dict[str, str] | None = None) -> str:
    """Return the track's leaderboard page as Markdown: ranking, one table per scenario, definitions."""
    suite, ref = table["suite"], table["reference"]
    complete = [c for c in table["controllers"] if c["complete"]]
    incomplete = [c for c in table["controllers"] if not c["complete"]]
    seeds = suite["seeds"]
    lines = [
        f"# Leaderboard: {table['track']}",
        "",
        f"{suite['description']} (`{suite['env_id']}`). Suite `{suite['name']}` version {suite['version']}, "
        f"content hash `{suite['hash'][:16]}`; evcorridor {table['evcorridor_version']}. "
        f"{len(seeds)} {'public' if suite['public_seeds'] else 'private'} seeds per scenario "
        f"({_seed_text(seeds)}), the same for every controller; reference: `{ref}`. "
        "Means over seeds with 95% bootstrap intervals; differences are paired by seed.",
        "",
        "## Ranking",
        "",
        "| rank | controller | score IQM [95% CI] | mean ambulance response time over scenarios [s] | what it does |",
        "| --- | --- | --- | --- | --- |",
    ]
    for c in complete:
        lines.append(
            f"| {c['rank']} | `{c['name']}` | {ci_text(c['score'], 3)} | {c['mean_ev_response_time_s']:.1f} | "
            f"{c['description']} |"
        )
    for c in incomplete:
        lines.append(
            f"| - | `{c['name']}` | incomplete: {c['failed_episodes']} of {c['episodes']} episodes failed | | "
            f"{c['description']} |"
        )
    lines += ["", f"Score: {DEFINITIONS['score']}. Ties: {table['tie_break']}.", ""]
    lines += [
        "## Decision quality",
        "",
        f"{DEFINITIONS['decisions'][0].upper()}{DEFINITIONS['decisions'][1:]}; all scenarios and seeds.",
        "",
        "| controller | accuracy | precision | recall | F1 | decisions counted |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for c in complete:
        d = c.get("decisions")
        if d is None or d["n"] == 0:
            lines.append(f"| `{c['name']}` | n/a | n/a | n/a | n/a | 0 |")
            continue
        cells = " | ".join("n/a" if d[k] is None else f"{d[k]:.3f}" for k in ("accuracy", "precision", "recall", "f1"))
        lines.append(f"| `{c['name']}` | {cells} | {d['n']:,} |")
    lines.append("")
    if figure_names:
        lines += [f"![{kind}]({name})" for kind, name in figure_names.items()] + [""]
    for scen, spec in suite["scenarios"].items():
        lines += [
            f"## Scenario `{scen}`: demand level {spec['demand_level']:g}, {spec['condition']}",
            "",
            "| controller | "
            + " | ".join(h for h, _ in TABLE_METRICS.values())
            + f" | response time vs `{ref}` [s] | delay to others vs `{ref}` [s] | P(ambulance faster than `{ref}`) "
            "| ambulances through | collisions | red violations | score |",
            "| --- |" + " --- |" * (len(TABLE_METRICS) + 8),
        ]
        for c in complete:
            cell = c["scenarios"][scen]
            values = " | ".join(ci_text(cell[k], 0 if k == "throughput_vph" else 1) for k in TABLE_METRICS)
            lines.append(
                f"| `{c['name']}` | {values} | {signed_text(cell['ev_response_time_s_vs_reference'])} | "
                f"{signed_text(cell['mean_delay_s_vs_reference'])} | {ci_text(cell['p_better_ev'], 2)} | "
                f"{cell['ev_completed']}/{cell['n']} | {cell['collisions']} | {cell['red_violations']} | "
                f"{cell['score']:.3f} |"
            )
        lines.append("")
    if incomplete:
        lines += ["## Failed episodes", ""]
        for c in incomplete:
            for f in c["failures"]:
                lines.append(f"- `{c['name']}`, scenario `{f['scenario']}`, seed {f['seed']}: {f['error']}")
        lines.append("")
    lines += ["## Definitions", ""]
    summed = "; in the tables, summed over the scenario's episodes"
    lines += [f"- `{k}`: {v}{summed if k in SAFETY_COUNTERS else ''}" for k, v in DEFINITIONS.items()]
    return "\n".join(lines) + "\n"


def _frame(table: dict[str, Any]) -> Any:
    """Return one row per (controller, scenario) with each metric's value and interval, from the JSON."""
    import pandas as pd

    rows = []
    for c in table["controllers"]:
        if not c["complete"]:
            continue
        for scen, cell in c["scenarios"].items():
            spec = table["suite"]["scenarios"][scen]
            row = {"controller": c["name"], "scenario": scen, **spec}
            for k in TABLE_METRICS:
                row[k], row[f"{k}_low"], row[f"{k}_high"] = cell[k]["value"], cell[k]["low"], cell[k]["high"]
            rows.append(row)
    return pd.DataFrame(rows)


def figures(table: dict[str, Any]) -> dict[str, bytes]:
    """Return the track's figures as PNG bytes by kind (see FIGURES), drawn with seaborn from the JSON."""
    import matplotlib

    matplotlib.use("Agg")  # files only, no screen
    import matplotlib.pyplot as plt
    import seaborn as sns

    df = _frame(table)
    order = [c["name"] for c in table["controllers"] if c["complete"]]
    sns.set_theme(style="whitegrid", context="notebook")
    out: dict[str, bytes] = {}

    def png(fig: Any) -> bytes:
        import io

        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
        plt.close(fig)
        return buf.getvalue()

    # bars: each metric on the medium (or first baseline) scenario, 95% intervals from the JSON
    base = df[df["condition"] == "baseline"]
    scen = "medium" if "medium" in set(df["scenario"]) else str(df["scenario"].iloc[0])
    one = df[df["scenario"] == scen].set_index("controller").loc[order].reset_index()
    keys = ["ev_response_time_s", "mean_delay_s", "mean_queue_veh", "throughput_vph"]
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 0.45 * len(order) + 1.6), sharey=True)
    for ax, key in zip(axes, keys, strict=True):
        sns.barplot(data=one, y="controller", x=key, ax=ax, color=sns.color_palette()[0], errorbar=None)
        ax.errorbar(
            one[key],
            range(len(one)),
            xerr=[one[key] - one[f"{key}_low"], one[f"{key}_high"] - one[key]],
            fmt="none",
            ecolor="black",
            capsize=3,
        )
        ax.set_xlabel(TABLE_METRICS[key][0])
        ax.set_ylabel("")
    fig.suptitle(f"{table['track']}: scenario {scen}, means with 95% CI")
    out["bars"] = png(fig)

    # Pareto: ambulance response time against delay to others, one point per controller and scenario
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    sns.scatterplot(
        data=base,
        x="mean_delay_s",
        y="ev_response_time_s",
        hue="controller",
        hue_order=order,
        style="scenario",
        s=70,
        ax=ax,
    )
    ax.errorbar(
        base["mean_delay_s"],
        base["ev_response_time_s"],
        xerr=[base["mean_delay_s"] - base["mean_delay_s_low"], base["mean_delay_s_high"] - base["mean_delay_s"]],
        yerr=[
            base["ev_response_time_s"] - base["ev_response_time_s_low"],
            base["ev_response_time_s_high"] - base["ev_response_time_s"],
        ],
        fmt="none",
        ecolor="grey",
        alpha=0.5,
        zorder=0,
    )
    ax.set_xlabel(TABLE_METRICS["mean_delay_s"][0])
    ax.set_ylabel(TABLE_METRICS["ev_response_time_s"][0])
    ax.set_title(f"{table['track']}: the ambulance against everybody else (lower left is better)")
    ax.legend(bbox_to_anchor=(1.02, 1), loc="upper left", fontsize="small")
    out["pareto"] = png(fig)

    # demand: both against demand level, baseline-condition scenarios
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, key in zip(axes, ["ev_response_time_s", "mean_delay_s"], strict=True):
        sns.lineplot(
            data=base.sort_values("demand_level"),
            x="demand_level",
            y=key,
            hue="controller",
            hue_order=order,
            marker="o",
            ax=ax,
            legend=ax is axes[-1],
            errorbar=None,
        )
        for name, g in base.groupby("controller"):
            g = g.sort_values("demand_level")
            color = sns.color_palette(n_colors=len(order))[order.index(name)]
            ax.fill_between(g["demand_level"], g[f"{key}_low"], g[f"{key}_high"], alpha=0.12, color=color)
        ax.set_xlabel("demand level (x the track's medium demand)")
        ax.set_ylabel(TABLE_METRICS[key][0])
    axes[-1].legend(bbox_to_anchor=(1.02, 1), loc="upper left", fontsize="small")
    fig.suptitle(f"{table['track']}: against demand, means with 95% CI")
    out["demand"] = png(fig)
    return out


def write_track(table: dict[str, Any], out_dir: str | Path) -> dict[str, Path]:
    """Write ``<track>.json``, ``<track>.md`` and ``figures/<track>-<kind>.png`` under ``out_dir``
    (each atomically); return the paths by kind ("json", "md", and each figure kind)."""
    out = Path(out_dir)
    track = table["track"]
    paths: dict[str, Path] = {"json": out / f"{track}.json", "md": out / f"{track}.md"}
    names = {}
    for kind, data in figures(table).items():
        path = out / "figures" / f"{track}-{kind}.png"
        write_bytes_atomic(path, data)
        paths[kind] = path
        names[kind] = f"figures/{path.name}"
    write_json_atomic(paths["json"], table)
    write_text_atomic(paths["md"], markdown(table, names))
    return paths
