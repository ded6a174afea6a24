"""The ``evcorridor`` command line: evaluate controllers, benchmark speed."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

import evcorridor
from evcorridor.controllers import registry

app = typer.Typer(
    help="evcorridor: ambulances through signalized traffic. Evaluate controllers, benchmark speed.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode="markdown",  # docstring paragraphs reflow to the terminal width
)
console = Console()
err_console = Console(stderr=True)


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


def _resolve_controller(name: str | None, env_id: str, configs: list[dict]) -> registry.ControllerEntry:
    """Return the registry entry for ``name`` (default: the env's baseline; a ``.zip``: a model saved by
    ``evcorridor train``) after checking that it supports ``env_id`` under every config; a failure exits
    with one line."""
    if name is not None and name.endswith(".zip"):
        return _model_entry(Path(name))
    if name is not None and ":" in name and os.getcwd() not in sys.path:
        # as for any module:attr command-line target, a module in the current directory is importable
        sys.path.insert(0, os.getcwd())
    try:
        entry = registry.get(name or registry.baseline_name(env_id))
        for cfg in configs:
            entry.check(env_id, registry.action_mode(env_id, cfg))
    except (registry.ControllerLookupError, registry.ControllerSupportError) as exc:
        raise _fail(str(exc)) from exc
    return entry


def _model_entry(path: Path) -> registry.ControllerEntry:
    """Return a registry entry driving the SB3 model at ``path`` (needs the ``rl`` extra)."""
    if not path.is_file():
        raise _fail(f"no model file {path}")
    try:
        from evcorridor.learning.train import load_model
    except ImportError as exc:
        raise _fail(f"a model file needs stable-baselines3: pip install 'evcorridor[rl]' ({exc})") from exc
    try:
        model = load_model(path)
    except ValueError as exc:
        raise _fail(str(exc)) from exc

    def factory(env):
        if env.observation_space != model.observation_space or env.action_space != model.action_space:
            raise registry.ControllerSupportError(
                f"model {path} was trained on observation {model.observation_space} and action {model.action_space}; "
                f"this env has {env.observation_space} and {env.action_space}"
            )
        return model

    return registry.ControllerEntry(str(path), factory, f"SB3 model {path}")


@app.command()
def evaluate(
    controller: Annotated[
        str | None,
        typer.Option(
            help="Controller name from 'evcorridor controllers', or module:factory. "
            "Default: the env's baseline, fixed-time on Intersection-v1, actuated on Corridor-v1 and Grid-v1.",
            show_default=False,
        ),
    ] = None,
    env_id: Annotated[str, typer.Option("--env", help="Registered env id.")] = "EVCorridor/Intersection-v1",
    seeds: Annotated[int, typer.Option(min=1, help="Number of seeds (first_seed .. first_seed + N - 1).")] = 5,
    first_seed: Annotated[int, typer.Option(min=0, help="First seed.")] = 0,
    suite: Annotated[
        Path | None, typer.Option(help="A suite TOML (envs/*.toml): its env, scenarios and seeds replace the above.")
    ] = None,
) -> None:
    """Evaluate a controller over seeded episodes; print mean and 95% bootstrap CI per metric."""
    from evcorridor.evaluation.runner import evaluate as run
    from evcorridor.evaluation.suite import SuiteError, load_suite

    if suite is not None:
        try:
            s = load_suite(suite)
        except SuiteError as exc:
            raise _fail(str(exc)) from exc
        env_id = s.env_id
        scenarios = [(f" ({name})", cfg, list(s.seeds)) for name, cfg in s.scenarios.items()]
    else:
        if env_id not in evcorridor.ENV_IDS:
            raise _fail(f"unknown env {env_id!r}; registered: {', '.join(evcorridor.ENV_IDS)}")
        scenarios = [("", {}, list(range(first_seed, first_seed + seeds)))]
    # every mismatch is refused here, before an env is built
    entry = _resolve_controller(controller, env_id, [cfg for _, cfg, _ in scenarios])
    total = sum(len(seed_list) for _, _, seed_list in scenarios)
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as progress:
        task = progress.add_task("episodes", total=total)
        try:
            results = [
                (
                    f"{entry.name} on {env_id}{suffix}",
                    run(env_id, entry.make, seed_list, config=cfg, on_episode=lambda _: progress.advance(task)),
                )
                for suffix, cfg, seed_list in scenarios
            ]
        except registry.ControllerSupportError as exc:  # a factory that declares no support refused the env
            raise _fail(str(exc)) from exc
    for title, episodes in results:
        _print_summary(title, episodes)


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
    env_id: Annotated[str, typer.Option("--env", help="Registered env id.")] = "EVCorridor/Intersection-v1",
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
    the paired difference per metric with its 95% bootstrap CI. Planning (Corridor-v1, Grid-v1,
    Arterial-v1, Intersection-v1): each design what-if that applies, run with and without on the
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
    algo: Annotated[str, typer.Argument(help="dqn (stable-baselines3 DQN) or ppo (the on-policy reference).")],
    env_id: Annotated[str, typer.Option("--env", help="Registered env id.")] = "EVCorridor/Intersection-v1",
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
    delay is at most 1.1 times the env's rule baseline's. Needs the rl extra (stable-baselines3, torch).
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
