"""The ``evcorridor`` command line: evaluate controllers, benchmark speed.

Every command runs as ``evcorridor COMMAND`` (or ``python -m evcorridor COMMAND``); in Python, through
typer's test runner:

>>> import json
>>> from typer.testing import CliRunner
>>> args = ["evaluate", "give-way", "--env", "EVCorridor/Roundabout-v3", "--seeds", "2", "--output", "json"]
>>> result = CliRunner().invoke(app, args)
>>> result.exit_code
0
>>> summary = json.loads(result.stdout)["results"][0]
>>> summary["title"], summary["episodes"], summary["metrics"]["collisions"]["mean"]
('give-way on EVCorridor/Roundabout-v3', 2, 0.0)
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

import evcorridor
from evcorridor.controllers import registry

app = typer.Typer(
    help="evcorridor: ambulances through signalized traffic. Run the leaderboard, evaluate, train and submit "
    "controllers, read recommendations, check safety, benchmark speed.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode="markdown",  # docstring paragraphs reflow to the terminal width
)
console = Console()
err_console = Console(stderr=True)


@app.callback()
def _consoles() -> None:
    # fresh consoles per invocation: a Console fixes its width from COLUMNS when it is made, and a
    # program calling the app more than once (a test runner, a notebook) may change it in between
    global console, err_console
    console, err_console = Console(), Console(stderr=True)


def _fail(message: str) -> typer.Exit:
    """Print ``message`` as one red line on stderr; return the exit (code 2, a usage error) to raise."""
    err_console.print(f"[red]error:[/red] {escape(message)}", soft_wrap=True)
    return typer.Exit(2)


def _seed_label(seeds: list[int]) -> str:
    """Return ``seeds`` as "0..4" when three or more are consecutive, else listed: "0, 3, 7"."""
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))) and len(seeds) > 2:
        return f"{seeds[0]}..{seeds[-1]}"
    return ", ".join(map(str, seeds))


def _print_summary(title: str, episodes: list[dict]) -> None:
    from evcorridor.evaluation.statistics import METRIC_DEFINITIONS, summarize_episodes

    episodes = sorted(episodes, key=lambda e: e["seed"])
    n = len(episodes)
    summary = summarize_episodes(episodes)
    table = Table(title=escape(f"{title}: {n} seed{'s' if n != 1 else ''}, mean and 95% bootstrap CI"))
    for col, justify in (("metric", "left"), ("definition", "left"), ("mean", "right"), ("95% CI", "right")):
        table.add_column(col, justify=justify)
    for key, definition in METRIC_DEFINITIONS.items():
        s = summary[key]
        ci = f"[{s.low:.2f}, {s.high:.2f}]" if s.has_ci else f"n/a ({s.n} seed)"
        table.add_row(key, escape(definition), f"{s.mean:.2f}", escape(ci))
    completed = sum(bool(e["ev_completed"]) for e in episodes)
    table.add_row("ev_completed", "ambulance reached its destination before the horizon", f"{completed}/{n}", "")
    seeds = _seed_label([int(e["seed"]) for e in episodes])
    table.add_row(
        f"los by seed {seeds}", "HCM level of service from mean_delay_s", " ".join(e["los"] for e in episodes), ""
    )
    console.print(table)


def _resolve_controller(name: str | None, env_id: str) -> registry.ControllerEntry:
    """Return the registry entry for ``name`` (default: the env's baseline; a ``.zip``: a model saved by
    ``evcorridor train``); a failure exits with one line. Whether it drives ``env_id`` is checked by
    :func:`registry.config_for`, which also picks its action mode."""
    if name is not None and ":" in name and os.getcwd() not in sys.path:
        # as for any module:attr command-line target, a module in the current directory is importable
        sys.path.insert(0, os.getcwd())
    try:
        return registry.resolve(name or registry.baseline_name(env_id))
    except registry.ControllerLookupError as exc:
        raise _fail(str(exc)) from exc


OUTPUTS = ("table", "json", "csv", "md")
# options shared by the commands that run episodes on a backend
WorkersOption = Annotated[int | None, typer.Option(min=1, help="Workers (default: every core).", show_default=False)]
AddressOption = Annotated[
    str | None, typer.Option(help="With --backend ray: an existing cluster's address.", show_default=False)
]


@app.command()
def evaluate(
    controller_name: Annotated[
        str | None,
        typer.Argument(
            metavar="[CONTROLLER]", help="The controller, as --controller (either form).", show_default=False
        ),
    ] = None,
    controller: Annotated[
        str | None,
        typer.Option(
            help="Controller name from 'evcorridor controllers', module:factory, or a model .zip from "
            "'evcorridor train'. Default: the env's baseline (fixed-time on Intersection-v2, actuated on the networks).",
            show_default=False,
        ),
    ] = None,
    env_id: Annotated[str, typer.Option("--env", help="Registered env id.")] = "EVCorridor/Intersection-v2",
    seeds: Annotated[int, typer.Option(min=1, help="Number of seeds (first_seed .. first_seed + N - 1).")] = 5,
    first_seed: Annotated[int, typer.Option(min=0, help="First seed.")] = 0,
    suite: Annotated[
        str | None,
        typer.Option(
            help="A suite: a shipped name (intersection, corridor, ...) or a TOML path; its env, scenarios "
            "and seeds replace the above.",
            show_default=False,
        ),
    ] = None,
    private_seeds: Annotated[
        Path | None,
        typer.Option(
            help="With --suite: a file of seeds (JSON list or whitespace-separated) replacing the public ones."
        ),
    ] = None,
    backend: Annotated[str, typer.Option(help="With --suite: serial, processes or ray.")] = "processes",
    workers: WorkersOption = None,
    address: AddressOption = None,
    log: Annotated[
        Path | None,
        typer.Option(
            help="With --suite: a JSONL file of per-episode results, appended as they finish; a rerun resumes."
        ),
    ] = None,
    time_limit: Annotated[
        float, typer.Option(min=1.0, help="With --suite: per-episode time limit in seconds.")
    ] = 300.0,
    output: Annotated[str, typer.Option(help="table, json (summary), csv (per episode) or md (summary).")] = "table",
    online: Annotated[
        bool,
        typer.Option(
            "--online",
            help="A DQN or hybrid model .zip keeps learning from the episodes it controls, in order, in this "
            "process (bounded replay buffer and update budget); never on the leaderboard.",
        ),
    ] = False,
) -> None:
    """Evaluate a controller over seeded episodes; print mean and 95% bootstrap CI per metric.

    With `--suite`, episodes run on the chosen backend; one that raises, gives an invalid action
    or runs past `--time-limit` is recorded as failed and the rest go on (exit code 1 if any failed).
    """
    if output not in OUTPUTS:
        raise _fail(f"unknown output {output!r}; one of {', '.join(OUTPUTS)}")
    if controller_name is not None and controller is not None and controller_name != controller:
        raise _fail(f"two controllers given: {controller_name!r} and --controller {controller!r}")
    controller = controller or controller_name
    if online:
        results = _evaluate_online(controller, env_id, list(range(first_seed, first_seed + seeds)), suite)
    elif suite is None:
        if env_id not in evcorridor.ALL_IDS:
            raise _fail(f"unknown env {env_id!r}; registered: {', '.join(evcorridor.ALL_IDS)}")
        results = _evaluate_seeds(controller, env_id, list(range(first_seed, first_seed + seeds)))
    else:
        results = _evaluate_suite(controller, suite, private_seeds, backend, workers, address, log, time_limit)
    _write_results(results, output)
    if any(r["status"] != "ok" for _, records in results for r in records):
        raise typer.Exit(1)


def _evaluate_online(
    controller: str | None, env_id: str, seeds: list[int], suite_name: str | None
) -> list[tuple[str, list[dict]]]:
    """Run a model learning online over ``seeds`` of ``env_id`` (or every scenario of ``suite_name`` in order,
    its seeds in order), one learner throughout, in this process; return [(title, records)]."""
    from evcorridor.evaluation.runner import evaluate as run
    from evcorridor.evaluation.suite import SuiteError, load_suite

    if controller is None or not controller.endswith(".zip"):
        raise _fail("--online needs a model .zip from 'evcorridor train' (dqn or hybrid)")
    try:
        from evcorridor.learning.online import online_entry

        entry = online_entry(controller)
    except ImportError as exc:
        raise _fail(f"online learning needs stable-baselines3: pip install 'evcorridor[rl]' ({exc})") from exc
    except ValueError as exc:
        raise _fail(str(exc)) from exc
    if suite_name is None:
        plan = [("", env_id, {}, seeds)]
    else:
        try:
            s = load_suite(suite_name)
        except SuiteError as exc:
            raise _fail(str(exc)) from exc
        plan = [(name, s.env_id, s.config(name), list(s.seeds)) for name in s.scenarios]
    results = []
    with _plain_progress(sum(len(p[3]) for p in plan)) as (progress, task):
        for scenario, env, config, scenario_seeds in plan:
            try:
                episodes = run(
                    env, entry.make, scenario_seeds, config=config, on_episode=lambda _: progress.advance(task)
                )
            except (registry.ControllerSupportError, ValueError) as exc:
                raise _fail(str(exc)) from exc
            records = [{"seed": e.pop("seed"), "scenario": scenario, "status": "ok", "metrics": e} for e in episodes]
            results.append((f"{entry.name} on {env}" + (f", scenario {scenario}" if scenario else ""), records))
    return results


def _evaluate_seeds(controller: str | None, env_id: str, seeds: list[int]) -> list[tuple[str, list[dict]]]:
    """Run ``controller`` on ``env_id`` over ``seeds`` in this process; return [(title, records)]."""
    from evcorridor.evaluation.runner import evaluate as run

    entry = _resolve_controller(controller, env_id)
    try:  # the controller's own action mode (the traffic is the same in every mode); a mismatch is refused here
        config = registry.config_for(entry, env_id)
    except registry.ControllerSupportError as exc:
        raise _fail(str(exc)) from exc
    with _plain_progress(len(seeds)) as (progress, task):
        try:
            episodes = run(env_id, entry.make, seeds, config=config, on_episode=lambda _: progress.advance(task))
        except registry.ControllerSupportError as exc:  # a factory that declares no support refused the env
            raise _fail(str(exc)) from exc
    records = [{"seed": e.pop("seed"), "scenario": "", "status": "ok", "metrics": e} for e in episodes]
    return [(f"{entry.name} on {env_id}", records)]


def _evaluate_suite(
    controller: str | None,
    suite_name: str,
    private_seeds: Path | None,
    backend: str,
    workers: int | None,
    address: str | None,
    log: Path | None,
    time_limit: float,
) -> list[tuple[str, list[dict]]]:
    """Run ``controller`` on every scenario of a suite on ``backend``; return [(title, records)] per scenario."""
    import gymnasium as gym

    from evcorridor.evaluation.backends import BACKENDS
    from evcorridor.evaluation.campaign import plan_tasks, run_plan
    from evcorridor.evaluation.store import ResultsLogError
    from evcorridor.evaluation.suite import SuiteError, load_suite

    if backend not in BACKENDS:
        raise _fail(f"unknown backend {backend!r}; one of {', '.join(BACKENDS)}")
    try:
        s = load_suite(suite_name)
        if private_seeds is not None:
            s = s.with_seeds(_read_seeds(private_seeds))
    except SuiteError as exc:
        raise _fail(str(exc)) from exc
    entry = _resolve_controller(controller, s.env_id)
    try:
        tasks = plan_tasks(entry.name, s, entry)
        # a factory that refuses the env does so here, as one line, not once per episode
        probe = gym.make(s.env_id, config=tasks[0].config)
        entry.make(probe)
        probe.close()
    except registry.ControllerSupportError as exc:
        raise _fail(str(exc)) from exc
    progress, on_record = _episode_progress(len(tasks), reused_label="from the log")
    with progress, _resumable(log):
        try:
            records = run_plan(
                tasks, log=log, backend=backend, workers=workers, time_limit_s=time_limit, on_record=on_record,
                address=address,
            )  # fmt: skip
        except (ResultsLogError, RuntimeError) as exc:
            raise _fail(str(exc)) from exc
    return [
        (f"{entry.name} on {s.env_id} ({name})", [r for r in records if r["scenario"] == name]) for name in s.scenarios
    ]


def _read_seeds(path: Path) -> list[int]:
    """Return the seeds in ``path``: a JSON list or whitespace/comma-separated integers; exit on a bad file."""
    import json

    try:
        text = path.read_text()
    except OSError as exc:
        raise _fail(f"cannot read seeds file {path}: {exc.strerror}") from exc
    try:
        data = json.loads(text) if text.lstrip().startswith("[") else [int(t) for t in text.replace(",", " ").split()]
    except ValueError as exc:
        raise _fail(f"seeds file {path}: not a JSON list or whitespace-separated integers ({exc})") from exc
    if not isinstance(data, list) or not all(isinstance(x, int) and not isinstance(x, bool) for x in data):
        raise _fail(f"seeds file {path}: expected a list of integers")
    return data


@contextmanager
def _resumable(log: Path | None) -> Iterator[None]:
    """Turn Ctrl-C into one line saying what was kept (exit 130) instead of a traceback."""
    try:
        yield
    except KeyboardInterrupt:
        kept = f"finished episodes are in {log}; run the same command again to resume" if log else "nothing was logged"
        err_console.print(f"[yellow]interrupted:[/yellow] {escape(kept)}", soft_wrap=True)
        raise typer.Exit(130) from None


@contextmanager
def _plain_progress(total: int) -> Iterator[tuple[Progress, Any]]:
    """Yield (progress, task): a bar over ``total`` episodes run in this process."""
    with Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=console, transient=True,
    ) as progress:  # fmt: skip
        yield progress, progress.add_task("episodes", total=total)


def _write_results(results: list[tuple[str, list[dict]]], output: str) -> None:
    """Print ``results`` ([(title, records)]) as rich tables, or as JSON/Markdown summaries or per-episode CSV."""
    import csv
    import io
    import json

    from evcorridor.evaluation.statistics import METRIC_DEFINITIONS, summarize_episodes

    if output == "table":
        for title, records in results:
            failed = [r for r in records if r["status"] != "ok"]
            for r in failed:
                err_console.print(f"[red]failed:[/red] {escape(title)}, seed {r['seed']}: {escape(str(r['error']))}")
            if failed:
                err_console.print(
                    f"[red]{escape(title)}: incomplete, {len(failed)} of {len(records)} episodes failed; not averaged[/red]"
                )
            else:
                _print_summary(title, [{"seed": r["seed"], **r["metrics"]} for r in records])
        return
    if output == "csv":
        buf = io.StringIO()
        keys = list(METRIC_DEFINITIONS) + ["ev_completed", "los"]
        writer = csv.writer(buf)
        writer.writerow(["scenario", "seed", "status", "error", *keys])
        for _, records in results:
            for r in records:
                m = r["metrics"] or {}
                writer.writerow(
                    [r["scenario"], r["seed"], r["status"], r.get("error") or "", *(m.get(k, "") for k in keys)]
                )
        sys.stdout.write(buf.getvalue())
        return
    summary = []
    for title, records in results:
        ok = [r for r in records if r["status"] == "ok"]
        entry: dict[str, Any] = {"title": title, "episodes": len(records), "failed": len(records) - len(ok)}
        if len(ok) == len(records):
            entry["metrics"] = {
                k: {"mean": v.mean, "low": v.low if v.has_ci else None, "high": v.high if v.has_ci else None, "n": v.n}
                for k, v in summarize_episodes([r["metrics"] for r in ok]).items()
            }
        summary.append(entry)
    if output == "json":
        sys.stdout.write(json.dumps({"definitions": METRIC_DEFINITIONS, "results": summary}, indent=2) + "\n")
        return
    lines = []
    for entry in summary:
        lines += [f"### {entry['title']}", ""]
        if "metrics" not in entry:
            lines += [f"incomplete: {entry['failed']} of {entry['episodes']} episodes failed", ""]
            continue
        lines += ["| metric | definition | mean | 95% CI |", "| --- | --- | --- | --- |"]
        for k, v in entry["metrics"].items():
            ci = f"[{v['low']:.2f}, {v['high']:.2f}]" if v["low"] is not None else "n/a"
            lines.append(f"| {k} | {METRIC_DEFINITIONS[k]} | {v['mean']:.2f} | {ci} |")
        lines.append("")
    sys.stdout.write("\n".join(lines) + "\n")


def _load_config_file(path: Path) -> dict:
    """Return the config overrides in ``path`` (TOML or JSON, a table of config fields); exit on a bad file."""
    import json

    try:
        text = path.read_text()
    except OSError as exc:
        raise _fail(f"cannot read config file {path}: {exc.strerror}") from exc
    try:
        if path.suffix == ".json":
            data = json.loads(text)
        else:
            if sys.version_info >= (3, 11):
                import tomllib
            else:  # pragma: no cover
                import tomli as tomllib
            data = tomllib.loads(text)
    except ValueError as exc:
        raise _fail(f"config file {path} is not valid {'JSON' if path.suffix == '.json' else 'TOML'}: {exc}") from exc
    if not isinstance(data, dict):
        raise _fail(f"config file {path} must hold a table of config fields")
    return data


@app.command()
def recommend(
    env_id: Annotated[str, typer.Option("--env", help="Registered env id.")] = "EVCorridor/Intersection-v2",
    config: Annotated[
        Path | None, typer.Option(help="A TOML or JSON file of config fields for the scenario.", show_default=False)
    ] = None,
    seeds: Annotated[int, typer.Option(min=1, help="Number of seeds (first_seed .. first_seed + N - 1).")] = 5,
    first_seed: Annotated[int, typer.Option(min=0, help="First seed.")] = 0,
    as_json: Annotated[bool, typer.Option("--json", help="Print the report as JSON.")] = False,
) -> None:
    """Print a scenario's traffic-sense recommendations and their measured effect.

    Operational (every env with signals; the networks in the raw action mode): per seed fixed-time
    and the follower of the recommendations run from the same seed; how often each rule fired with an example reason, and
    the paired difference per metric with its 95% bootstrap CI. Planning (Corridor-v2, Grid-v2,
    Arterial-v2, Intersection-v2): each design what-if that applies, run with and without on the
    same seeds, each side under its env's baseline (a roundabout in place of the signals: give-way);
    recommended only when its interval supports it.
    """
    import json

    from evcorridor.recommend.planning import planning_report
    from evcorridor.recommend.report import has_operational, recommendation_report

    if env_id not in evcorridor.ENV_IDS:
        raise _fail(f"unknown env {env_id!r}; registered: {', '.join(evcorridor.ENV_IDS)}")
    cfg = _load_config_file(config) if config is not None else {}
    operational = has_operational(env_id)
    seed_list = list(range(first_seed, first_seed + seeds))
    with Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=err_console if as_json else console, transient=True,
    ) as progress:  # fmt: skip
        task = progress.add_task("episodes", total=None)
        tick = lambda: progress.advance(task)  # noqa: E731
        try:
            report = {
                "env": env_id,
                "seeds": seed_list,
                "config": cfg,
                "operational": recommendation_report(env_id, seed_list, config=cfg, on_episode=tick)
                if operational
                else None,
                "planning": planning_report(env_id, seed_list, config=cfg, on_episode=tick),
            }
        except ValueError as exc:  # a ConfigError too
            raise _fail(str(exc)) from exc
    if as_json:
        console.print_json(json.dumps(report))
        return
    if report["operational"] is None:
        console.print(f"operational recommendations: none on {env_id}: drivers give way, there is nothing to command")
    else:
        _print_operational(report["operational"])
    if not report["planning"]:
        console.print("planning recommendations: no design what-if applies to this scenario")
    else:
        _print_planning(env_id, seed_list, report["planning"])


def _print_operational(report: dict) -> None:
    rules = Table(title=escape(f"Recommendations on {report['env']}, seeds {_seed_label(report['seeds'])}"))
    for col in ("rule", "steps fired", "example reason", "expected effect"):
        rules.add_column(col)
    for name, r in report["rules"].items():
        rules.add_row(name, str(r["steps"]), escape(r["example"]), escape(r["effect"]))
    console.print(rules)
    effects = Table(
        title="Measured effect of following them: follower - fixed-time on the same seeds, 95% bootstrap CI"
    )
    for col, justify in (("metric", "left"), ("definition", "left"), ("fixed-time", "right"), ("follower", "right"),
                         ("difference", "right"), ("95% CI", "right")):  # fmt: skip
        effects.add_column(col, justify=justify)
    for key, e in report["effects"].items():
        ci = f"[{e['ci_low']:+.2f}, {e['ci_high']:+.2f}]" if e["ci_low"] is not None else "n/a (1 seed)"
        effects.add_row(key, escape(e["definition"]), f"{e['baseline']:.2f}", f"{e['follower']:.2f}",
                        f"{e['paired_difference']:+.2f}", escape(ci))  # fmt: skip
    console.print(effects)


def _print_planning(env_id: str, seeds: list[int], entries: list[dict]) -> None:
    table = Table(
        title=escape(f"Design what-ifs on {env_id}, seeds {_seed_label(seeds)}: with - without (paired), 95% CI")
    )
    for col in ("what-if", "source", "ambulance response (s)", "mean delay (s/veh)", "mean queue (veh)", "verdict"):
        table.add_column(col)

    def cell(e: dict) -> str:
        ci = f" [{e['ci_low']:+.2f}, {e['ci_high']:+.2f}]" if e["ci_low"] is not None else ""
        return f"{e['paired_difference']:+.2f}{ci}"

    for w in entries:
        eff = w["effects"]
        verdict = ("recommended: " if w["recommended"] else "not recommended: ") + w["verdict"]
        table.add_row(f"{w['name']}: {w['description']}", w["rule"], cell(eff["ev_response_time_s"]),
                      cell(eff["mean_delay_s"]), cell(eff["mean_queue_veh"]), escape(verdict))  # fmt: skip
    console.print(table)


@app.command()
def train(
    algo: Annotated[
        str,
        typer.Argument(
            help="dqn (stable-baselines3 DQN), hybrid (DQN with the traffic-sense recommendations), qlearning "
            "(tabular Q-learning) or ppo (the on-policy reference)."
        ),
    ],
    env_id: Annotated[str, typer.Option("--env", help="Registered env id.")] = "EVCorridor/Intersection-v2",
    config: Annotated[
        Path | None, typer.Option(help="A TOML or JSON file of env config fields.", show_default=False)
    ] = None,
    timesteps: Annotated[
        int, typer.Option(min=1, help="Agent steps to train: decisions, each held decision_s simulated seconds.")
    ] = 100_000,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the env's episodes and the agent.")] = 0,
    out: Annotated[Path, typer.Option(help="Output directory: logs, checkpoints, models, model card.")] = Path(
        "runs/train"
    ),
    eval_every: Annotated[int, typer.Option(min=1, help="Agent steps between held-out evaluations.")] = 10_000,
    checkpoint_every: Annotated[int, typer.Option(min=1, help="Agent steps between checkpoints.")] = 10_000,
    resume: Annotated[bool, typer.Option(help="Continue the run in --out from its last checkpoint.")] = False,
) -> None:
    """Train a learned controller with the package's hyperparameters for the env; evaluate it on held-out
    seeds as it learns; keep checkpoints, CSV logs, the best model and a model card in --out.

    The best model has the lowest mean ambulance response time among the held-out evaluations whose mean
    delay is at most 1.1 times the leaderboard reference's (fixed-time). Needs the rl extra
    (stable-baselines3, torch).
    """
    try:
        from evcorridor.learning.train import RunSpec, command_line
        from evcorridor.learning.train import train as run_training
    except ImportError as exc:
        raise _fail(f"training needs stable-baselines3: pip install 'evcorridor[rl]' ({exc})") from exc
    cfg = _load_config_file(config) if config is not None else {}
    try:
        spec = RunSpec(
            algo, env_id, timesteps, seed, cfg, eval_every=eval_every, checkpoint_every=checkpoint_every,
            command=command_line(),
        )  # fmt: skip
        if not resume:
            import gymnasium as gym

            gym.make(env_id, config=cfg).close()  # a bad config is refused before anything is written
    except ValueError as exc:  # a ConfigError too
        raise _fail(str(exc)) from exc
    total = spec.timesteps if not resume else None
    with Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=console, transient=True,
    ) as progress:  # fmt: skip
        task = progress.add_task(f"training {algo} on {env_id}", total=total)
        try:
            card = run_training(spec, out, resume=resume, on_progress=lambda n: progress.update(task, completed=n))
        except (FileExistsError, FileNotFoundError, ValueError) as exc:
            raise _fail(str(exc)) from exc
    best, base = card["evaluation"]["best"], card["evaluation"]["baseline"]
    console.print(
        f"best model at {int(best['timesteps']):,} steps: ev_response_time_s {best['ev_response_time_s']:.1f} "
        f"(baseline {base['controller']}: {base['ev_response_time_s']:.1f}), mean_delay_s {best['mean_delay_s']:.1f} "
        f"({base['mean_delay_s']:.1f}); {card['steps_per_s']} steps/s; model card {out / 'MODEL_CARD.md'}",
        soft_wrap=True,
    )


@app.command()
def tune(
    algo: Annotated[str, typer.Argument(help="dqn or hybrid (the same search space for both).")],
    env_id: Annotated[str, typer.Option("--env", help="Registered env id.")] = "EVCorridor/Intersection-v2",
    trials: Annotated[
        int, typer.Option(min=1, help="Trials the study runs to (completed or pruned), resumed included.")
    ] = 20,
    storage: Annotated[
        str, typer.Option(help="Optuna storage URL; the study resumes from it (sqlite:///FILE).")
    ] = "sqlite:///runs/tune.db",
    study: Annotated[str | None, typer.Option(help="Study name. Default: ALGO-ENV.", show_default=False)] = None,
    timesteps: Annotated[int, typer.Option(min=1, help="Agent steps per trial.")] = 50_000,
    eval_every: Annotated[int, typer.Option(min=1, help="Agent steps between the evaluations pruning sees.")] = 10_000,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the sampler and of every trial's run.")] = 0,
    write: Annotated[
        bool, typer.Option(help="Write the best hyperparameters into the packaged hyperparameter file.")
    ] = False,
) -> None:
    """Search hyperparameters with Optuna: each trial trains on held-out tuning seeds, is scored like the
    leaderboard (normalized score against fixed-time) and pruned when it trails the median; the study
    lives in --storage and resumes. Needs the tune extra (optuna)."""
    try:
        import optuna

        from evcorridor.learning.tune import tune as run_tune
        from evcorridor.learning.tune import write_best
    except ImportError as exc:
        raise _fail(f"tuning needs optuna and stable-baselines3: pip install 'evcorridor[tune]' ({exc})") from exc
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if storage.startswith("sqlite:///"):
        Path(storage.removeprefix("sqlite:///")).parent.mkdir(parents=True, exist_ok=True)

    def tell(trial: Any) -> None:
        value = "pruned" if trial.value is None else f"score {trial.value:.3f}"
        console.print(f"trial {trial.number}: {trial.state.name.lower()}, {value}")

    try:
        result = run_tune(
            algo, env_id, trials=trials, storage=storage, study_name=study, timesteps=timesteps,
            eval_every=eval_every, seed=seed, on_trial=tell,
        )  # fmt: skip
    except ValueError as exc:
        raise _fail(str(exc)) from exc
    best = result.best_trial
    console.print(f"best: trial {best.number}, score {best.value:.3f}, {best.params}", soft_wrap=True)
    if write:
        console.print(f"written to {write_best(result)}")


def _episode_progress(total: int, reused_label: str = "reused") -> tuple[Progress, Any]:
    """Return a progress bar over ``total`` episodes (with ETA) and the ``on_record`` callback that advances
    it; until the first episode finishes it says the workers are starting (the first run compiles the core)."""
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[note]}"),
        TimeElapsedColumn(),
        TextColumn("eta"),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )
    task = progress.add_task("starting workers (a first run compiles the traffic core)", total=total, note="")
    counts = {"reused": 0, "failed": 0}

    def on_record(record: dict, reused: bool) -> None:
        counts["reused"] += reused
        counts["failed"] += record["status"] != "ok"
        note = f"{counts['reused']} {reused_label}" + (
            f", [red]{counts['failed']} failed[/red]" if counts["failed"] else ""
        )
        progress.update(task, advance=1, description="episodes", note=note)

    return progress, on_record


@app.command()
def leaderboard(
    quick: Annotated[bool, typer.Option(help="Medium and high demand, 5 seeds: a preview in under 2 minutes.")] = False,
    track: Annotated[
        list[str] | None, typer.Option(help="A track (suite name, repeatable); default: every shipped suite.")
    ] = None,
    controller: Annotated[
        list[str] | None, typer.Option(help="Only these controllers (repeatable; the reference always runs).")
    ] = None,
    out: Annotated[Path, typer.Option(help="Output folder for the tables (TRACK.md, TRACK.json) and figures/.")] = Path(
        "leaderboards"
    ),
    backend: Annotated[str, typer.Option(help="serial, processes or ray.")] = "processes",
    workers: WorkersOption = None,
    address: AddressOption = None,
    time_limit: Annotated[float, typer.Option(min=1.0, help="Per-episode time limit in seconds.")] = 300.0,
) -> None:
    """Score every available controller on every track and write the leaderboard.

    Writes `<out>/<track>.md` (ranked tables with 95% CIs), `<out>/<track>.json` and
    `<out>/figures/<track>-{bars,pareto,demand}.png`. Finished episodes are logged in
    `<out>/.runs/episodes.jsonl`: an interrupted run resumes, and an unchanged one reuses them.
    """
    from evcorridor.evaluation.backends import BACKENDS
    from evcorridor.evaluation.suite import SuiteError
    from evcorridor.leaderboard.run import (
        MODELS_DIR,
        RUNS_DIR,
        plan_leaderboard,
        run_leaderboard,
        verified_submissions,
    )

    if backend not in BACKENDS:
        raise _fail(f"unknown backend {backend!r}; one of {', '.join(BACKENDS)}")
    try:
        plans = plan_leaderboard(track, quick=quick, controllers=controller, models_dir=out / MODELS_DIR)
    except (SuiteError, registry.ControllerLookupError, registry.ControllerSupportError) as exc:
        raise _fail(str(exc)) from exc
    if any((out / MODELS_DIR).glob("*/model_card.json")) and not any(p.descriptions for p in plans):
        err_console.print(
            f"the learned models in {out / MODELS_DIR} need the rl extra (pip install -e '.[rl]'); "
            "ranking the rule baselines only",
            soft_wrap=True,
            markup=False,  # the extra's brackets are not markup
        )
    submissions = []
    if not quick and (out / "submissions").is_dir():
        taken = [n for p in plans for n in p.tasks]
        with console.status("verifying submissions (a sample of each one's episodes re-run)"):
            submissions, rejected = verified_submissions(out / "submissions", workers=workers, taken=taken)
        for name, error in rejected.items():
            err_console.print(f"[red]rejected submission {escape(name)}:[/red] {escape(error)}", soft_wrap=True)
    total = sum(len(ts) for p in plans for ts in p.tasks.values())
    progress, on_record = _episode_progress(total)
    with progress, _resumable(out / RUNS_DIR / "episodes.jsonl"):
        try:
            written = run_leaderboard(
                plans, out_dir=out, quick=quick, backend=backend, workers=workers, time_limit_s=time_limit,
                on_record=on_record, address=address, submissions=submissions,
            )  # fmt: skip
        except RuntimeError as exc:  # the ray backend without Ray
            raise _fail(str(exc)) from exc
    summary = Table(title=f"Leaderboard{' (quick)' if quick else ''}: {total} episodes")
    for col in ("track", "first", "score IQM [95% CI]", "written"):
        summary.add_column(col)
    for plan in plans:
        paths = written[plan.suite.name]
        import json

        table = json.loads(paths["json"].read_text())
        first = next((c for c in table["controllers"] if c.get("rank") == 1), None)
        score = first["score"] if first else None
        summary.add_row(
            plan.suite.name,
            first["name"] if first else "-",
            f"{score['value']:.3f} [{score['low']:.3f}, {score['high']:.3f}]" if score else "-",
            escape(str(paths["md"])),
        )
    console.print(summary)


@app.command()
def submit(
    controller: Annotated[str, typer.Option(help="Registered name, module:factory, or a model .zip.")],
    name: Annotated[str, typer.Option(help="The leaderboard row name (lowercase letters, digits, - _ .).")],
    authors: Annotated[str, typer.Option(help="Comma-separated author names.")],
    paper: Annotated[str | None, typer.Option(help="URL of the paper or code.", show_default=False)] = None,
    track: Annotated[
        list[str] | None, typer.Option(help="A track to submit on (repeatable); default: every one it can drive.")
    ] = None,
    out: Annotated[Path, typer.Option(help="Folder of the submission file.")] = Path("leaderboards/submissions"),
    workers: WorkersOption = None,
    log: Annotated[Path | None, typer.Option(help="A JSONL episode log; a rerun resumes.", show_default=False)] = None,
) -> None:
    """Evaluate a controller on the tracks' public seeds and write `<out>/<name>.json` for the leaderboard.

    The file holds every episode's metrics, the suites' versions and hashes, the package version,
    the env configs and the machine; `evcorridor verify` checks it and re-runs a sample of it.
    Open a pull request adding it (and a model file beside it) under `leaderboards/submissions/`.
    """
    from evcorridor.leaderboard.board import baselines_for
    from evcorridor.leaderboard.submission import SubmissionError, make_submission, write_submission

    if controller.endswith(".zip") and not Path(controller).is_file():
        raise _fail(f"no model file {controller}")
    try:
        entry = registry.resolve(controller)
    except registry.ControllerLookupError as exc:
        raise _fail(str(exc)) from exc
    from evcorridor.evaluation.suite import SuiteError, load_suite, suite_names

    chosen = track or [t for t in suite_names() if entry.supports(load_suite(t).env_id, None)]
    try:
        suites = [load_suite(t) for t in chosen]
    except SuiteError as exc:
        raise _fail(str(exc)) from exc
    taken = {n for s in suites for n in baselines_for(s.env_id)}
    if name in taken:
        raise _fail(f"name {name!r} is a built-in controller's; choose another")
    total = sum(len(s.scenarios) * len(s.seeds) for s in suites)
    progress, on_record = _episode_progress(total)
    with progress:
        try:
            data = make_submission(
                controller, name, [a.strip() for a in authors.split(",") if a.strip()], tracks=chosen, paper=paper,
                workers=workers, log=log, on_record=on_record,
            )  # fmt: skip
        except (SubmissionError, registry.ControllerSupportError) as exc:
            raise _fail(str(exc)) from exc
    path = write_submission(data, out)
    failed = sum(e["status"] != "ok" for t in data["tracks"] for e in t["episodes"])
    console.print(
        f"wrote {escape(str(path))}: {total} episodes on {', '.join(chosen)}"
        + (f", [red]{failed} failed[/red]" if failed else ""),
        soft_wrap=True,
    )


@app.command()
def verify(
    file: Annotated[Path, typer.Argument(help="A submission JSON file.")],
    full: Annotated[bool, typer.Option(help="Re-run every episode, not a sample.")] = False,
    sample: Annotated[int, typer.Option(min=1, help="Episodes re-run without --full.")] = 8,
    workers: WorkersOption = None,
) -> None:
    """Check a submission against the published schema and the shipped suites and re-run a sample of its
    episodes; exit 1 with the problem named if anything differs."""
    from evcorridor.leaderboard.submission import SubmissionError
    from evcorridor.leaderboard.submission import verify as check

    try:
        with console.status("verifying (re-running episodes)"):
            sub, notes = check(file, full=full, sample=sample, workers=workers)
    except SubmissionError as exc:
        err_console.print(f"[red]rejected:[/red] {escape(str(exc))}", soft_wrap=True)
        raise typer.Exit(1) from exc
    for note in notes:
        console.print(f"- {escape(note)}", soft_wrap=True)
    console.print(f"[green]verified[/green] {escape(str(file))}: {sub.name} by {escape(', '.join(sub.authors))}")


@app.command()
def controllers() -> None:
    """List the available controllers: built-ins and those installed packages register."""
    found, errors = registry.entries()
    table = Table(title="Controllers (evcorridor evaluate --controller NAME)")
    for col in ("name", "envs", "action modes"):
        table.add_column(col, no_wrap=True)
    table.add_column("description", overflow="fold")
    for e in found:
        params = ", ".join(f"{k}={v}" for k, v in e.parameters.items())
        table.add_row(
            escape(e.name),
            escape("\n".join(e.env_names())),
            escape(", ".join(e.action_modes) if e.action_modes is not None else "any"),
            escape(f"{e.description} ({params})" if params else e.description),
        )
    console.print(table)
    for message in errors:
        err_console.print(f"[red]error:[/red] {escape(message)}", soft_wrap=True)


@app.command()
def soak(
    episodes: Annotated[int, typer.Option(min=1, help="Random-action episodes per env.")] = 30,
    env_ids: Annotated[
        list[str] | None, typer.Option("--env", help="Registered env id (repeatable; default: every one).")
    ] = None,
    horizon: Annotated[float, typer.Option(min=10.0, help="Episode length in simulated seconds.")] = 300.0,
    first_seed: Annotated[
        int, typer.Option(min=0, help="First episode: its seed and its place in the cycle of variants.")
    ] = 0,
    frequency: Annotated[
        int | None, typer.Option(min=2, max=50, help="Substeps per simulated second (default: the env's).")
    ] = None,
) -> None:
    """Run random-action episodes at maximum demand with every substep checked; exit 1 on any finding.

    Episodes cycle through 2-4 lanes, both action modes and the whole action space or signal
    commands only; the independent checker and the kernel's counters must find nothing and no
    step may raise.
    """
    from evcorridor.errors import ConfigError
    from evcorridor.safety.checker import CHECKS, KERNEL_COUNTERS
    from evcorridor.safety.soak import VARIANTS
    from evcorridor.safety.soak import soak as run

    ids = list(env_ids or evcorridor.ENV_IDS)
    for env_id in ids:
        if env_id not in VARIANTS:
            raise _fail(f"no soak set-up for {env_id!r}; known: {', '.join(VARIANTS)}")
    overrides = {} if frequency is None else {"simulation_frequency_hz": frequency}
    results = []
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as progress:
        for env_id in ids:
            task = progress.add_task(f"{env_id} (compiling on first use)", total=episodes)
            try:
                results.append(
                    run(
                        env_id,
                        episodes,
                        first_seed=first_seed,
                        horizon_s=horizon,
                        overrides=overrides,
                        on_episode=lambda _r, task=task, env_id=env_id: progress.update(
                            task, advance=1, description=env_id
                        ),
                    )
                )
            except ConfigError as exc:  # (an episode its env cannot hold: a RESCO hour shorter than the horizon)
                raise _fail(f"{env_id}: {exc}") from None
    table = Table(title=f"Soak: {episodes} random-action episodes per env, {horizon:.0f} s each, maximum demand")
    table.add_column("")
    for r in results:
        table.add_column(r.env_id.split("/")[-1], justify="right")
    rows = {
        "episodes": [r.episodes for r in results],
        "steps": [r.steps for r in results],
        "substeps checked": [r.report.substeps for r in results],
        "junction box entries": [r.report.crossings + r.report.ev_crossings for r in results],
        "made way on red (allowed)": [r.report.make_way for r in results],
        "passed in the corridor (allowed)": [r.report.corridor_passes for r in results],
        **{f"finding: {c.replace('_', ' ')}": [r.report.counts[c] for r in results] for c in CHECKS},
        **{f"kernel: {k.replace('_', ' ')}": [r.report.kernel[k] for r in results] for k in KERNEL_COUNTERS},
        "exceptions in step()": [len(r.exceptions) for r in results],
    }
    for name, values in rows.items():
        bad_row = (name.startswith(("finding", "kernel", "exceptions"))) and any(values)
        table.add_row(f"[red]{name}[/red]" if bad_row else name, *(f"{v:,}" for v in values))
    console.print(table)
    bad = [r for r in results if r.findings]
    for r in bad:
        console.print(f"[red]{escape(r.env_id)}[/red]\n" + escape(r.report.summary()))
        for e in r.exceptions[:3]:
            console.print(escape(e))
        shown = ", ".join(str(i) for i in r.failed[:20]) + (" ..." if len(r.failed) > 20 else "")
        console.print(
            f"episodes with findings: {shown}; repeat one with "
            f"evcorridor soak --env {escape(r.env_id)} --episodes 1 --first-seed N"
            + (f" --horizon {horizon:g}" if horizon != 300.0 else "")
            + (f" --frequency {frequency}" if frequency is not None else "")
        )
    if bad:
        raise typer.Exit(1)


@app.command()
def bench(
    seconds: Annotated[float, typer.Option(min=0.2, help="Measured wall time per figure, in seconds.")] = 2.0,
    skip_highway_env: Annotated[bool, typer.Option(help="Skip stock highway-env's intersection-v0.")] = False,
) -> None:
    """Print core vehicle updates/s, env steps/s per registered id, and stock highway-env for the ratio."""
    from evcorridor import bench as B

    with console.status("compiling the core (cached after the first run)"):
        B.bench_core(50, seconds=0.05)
    core = Table(title="Traffic core: vehicle updates per second (one update = one vehicle, one substep)")
    for col in ("target vehicles", "mean vehicles", "vehicle updates/s"):
        core.add_column(col, justify="right")
    with Progress(console=console, transient=True) as progress:
        task = progress.add_task("core", total=len(B.CORE_SIZES))
        for n in B.CORE_SIZES:
            r = B.bench_core(n, seconds=seconds)
            core.add_row(str(n), f"{r.mean_vehicles:.0f}", f"{r.vehicle_updates_per_s:,.0f}")
            progress.advance(task)
    console.print(core)
    envs = Table(title="Env steps per second (one step = one simulated second, controller acting every step)")
    for col in ("env", "mean vehicles", "steps/s", "x highway-env"):
        envs.add_column(col, justify="right")
    results = [B.bench_env(env_id, seconds=seconds) for env_id in evcorridor.ENV_IDS]
    ref = None if skip_highway_env else B.bench_highway_env_intersection(seconds=max(seconds, 3.0))
    for r in results:
        ratio = f"{r.steps_per_s / ref.steps_per_s:,.0f}x" if ref else "-"
        envs.add_row(r.env_id, f"{r.mean_vehicles:.1f}", f"{r.steps_per_s:,.0f}", ratio)
    if ref:
        envs.add_row(ref.env_id, f"{ref.mean_vehicles:.1f}", f"{ref.steps_per_s:,.1f}", "1x")
    console.print(envs)


if __name__ == "__main__":
    app()
