"""The command line: evaluate prints the metrics table and refuses mismatches in one line;
controllers lists the registry; bench prints its tables; every --help shows its text intact."""

from __future__ import annotations

import re
import sys

import pytest
import typer
from rich.text import Text
from typer.testing import CliRunner

from evcorridor.cli import app
from evcorridor.evaluation.statistics import NUMERIC_METRICS

runner = CliRunner()
WIDE = {"COLUMNS": "250"}  # no wrapping: help texts and error lines can be matched whole


def short_suite(tmp_path, env_id: str, extra: str = "", seeds: str = "[0]") -> str:
    """Return the path of a one-scenario suite with a 60 s horizon."""
    path = tmp_path / "s.toml"
    path.write_text(
        f'name = "short"\nversion = "1.0"\nenv_id = "{env_id}"\nseeds = {seeds}\n[scenarios.short]\n'
        f"demand_level = 1.0\n[scenarios.short.config]\nhorizon_s = 60\nwarmup_s = 30\n"
        f"ev_entry_time_s = [5.0, 10.0]\n{extra}"
    )
    return str(path)


def assert_refused(result, *fragments: str) -> None:
    """Assert exit code 2 and one error line on stderr containing every fragment, no traceback."""
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.output
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def test_evaluate_prints_the_metrics_with_confidence_intervals() -> None:
    result = runner.invoke(app, ["evaluate", "--controller", "fixed-time", "--seeds", "2"], env=WIDE)
    assert result.exit_code == 0, result.output
    assert "ev_response_time_s" in result.output and "95% CI" in result.output and "2 seeds" in result.output
    assert "total queue, all approaches" in result.output and "longest single-approach queue" in result.output
    assert re.search(r"los by seed 0, 1 .* [A-F] [A-F] ", result.output)


def test_one_seed_shows_no_interval() -> None:
    result = runner.invoke(app, ["evaluate", "--seeds", "1", "--first-seed", "3"], env=WIDE)
    assert result.exit_code == 0, result.output
    assert "fixed-time on EVCorridor/Intersection-v2: 1 seed," in result.output  # the env's baseline by default
    assert result.output.count("n/a (1 seed)") == len(NUMERIC_METRICS) and "los by seed 3 " in result.output


def test_default_controller_is_the_envs_baseline(tmp_path) -> None:
    result = runner.invoke(app, ["evaluate", "--suite", short_suite(tmp_path, "EVCorridor/Grid-v2")], env=WIDE)
    assert result.exit_code == 0, result.output
    assert "actuated on EVCorridor/Grid-v2 (short)" in result.output


@pytest.mark.slow  # about 6 s; the other evaluate tests stay in the default suite
def test_evaluate_suite_runs_every_scenario(tmp_path) -> None:
    suite = short_suite(tmp_path, "EVCorridor/Corridor-v2", seeds="[2, 0, 1]")
    result = runner.invoke(app, ["evaluate", "--controller", "green-wave", "--suite", suite], env=WIDE)
    assert result.exit_code == 0, result.output
    assert "(short)" in result.output and "los by seed 0..2" in result.output


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--env", "EVCorridor/Roundabout-v3", "--controller", "fixed-time"], ["'fixed-time'", "Intersection-v2"]),
        (["--env", "EVCorridor/Grid-v2", "--controller", "give-way"], ["'give-way'", "Roundabout-v3"]),
        (["--controller", "green-wave"], ["'green-wave'", "Intersection-v2", "Corridor-v2, EVCorridor/Grid-v2"]),
        (["--controller", "nope"], ["unknown controller 'nope'", "fixed-time, actuated, green-wave"]),
        (["--env", "Nope-v0"], ["unknown env 'Nope-v0'"]),
    ],
)
def test_mismatches_are_refused_in_one_line(args, fragments) -> None:
    assert_refused(runner.invoke(app, ["evaluate", *args], env=WIDE), *fragments)


@pytest.mark.parametrize("suite", [True, False])
def test_each_controller_runs_in_its_own_action_mode(tmp_path, suite: bool) -> None:
    # preemption drives the networks' raw actions; neither the suite nor the env default says so
    where = (
        ["--suite", short_suite(tmp_path, "EVCorridor/Corridor-v2")] if suite else ["--env", "EVCorridor/Corridor-v2"]
    )
    result = runner.invoke(app, ["evaluate", "--controller", "preemption", "--seeds", "1", *where], env=WIDE)
    assert result.exit_code == 0, result.output
    assert "preemption on EVCorridor/Corridor-v2" in result.output


def test_the_controller_may_be_named_by_position(tmp_path) -> None:
    suite = short_suite(tmp_path, "EVCorridor/Grid-v2")
    result = runner.invoke(app, ["evaluate", "green-wave", "--suite", suite], env=WIDE)
    assert result.exit_code == 0, result.output
    assert "green-wave on EVCorridor/Grid-v2 (short)" in result.output
    both = runner.invoke(app, ["evaluate", "green-wave", "--controller", "actuated", "--suite", suite], env=WIDE)
    assert_refused(both, "two controllers given: 'green-wave' and --controller 'actuated'")


def test_suite_action_mode_and_duplicate_seeds_are_refused(tmp_path) -> None:
    raw = short_suite(tmp_path, "EVCorridor/Grid-v2", 'action_mode = "raw"\n')
    result = runner.invoke(app, ["evaluate", "--controller", "green-wave", "--suite", raw], env=WIDE)
    assert_refused(result, "'green-wave' does not support EVCorridor/Grid-v2 with action_mode 'raw'", "'operator'")
    dup = short_suite(tmp_path, "EVCorridor/Grid-v2", seeds="[0, 0, 1, 1, 2]")
    assert_refused(runner.invoke(app, ["evaluate", "--suite", dup], env=WIDE), "repeat [0, 1]")


def test_module_factory_from_the_current_directory(tmp_path, monkeypatch) -> None:
    (tmp_path / "evc_cli_rule.py").write_text(
        "from evcorridor.controllers.fixed_time import FixedTimeController\n\n\n"
        "def make(env):\n    return FixedTimeController.for_env(env)\n"
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", list(sys.path))  # the CLI puts the cwd on it
    suite = short_suite(tmp_path, "EVCorridor/Intersection-v2")
    result = runner.invoke(app, ["evaluate", "--controller", "evc_cli_rule:make", "--suite", suite], env=WIDE)
    assert result.exit_code == 0, result.output
    assert "evc_cli_rule:make on EVCorridor/Intersection-v2 (short)" in result.output
    # a factory declaring no support that refuses the env is still one line
    corridor = short_suite(tmp_path, "EVCorridor/Corridor-v2")
    result = runner.invoke(app, ["evaluate", "--controller", "evc_cli_rule:make", "--suite", corridor], env=WIDE)
    assert_refused(result, "'evc_cli_rule:make' cannot drive EVCorridor/Corridor-v2")
    sys.modules.pop("evc_cli_rule", None)


def test_controllers_lists_the_registry() -> None:
    result = runner.invoke(app, ["controllers"], env=WIDE)
    assert result.exit_code == 0, result.output
    for text in ("fixed-time", "actuated", "green-wave", "EVCorridor/Grid-v2", "operator", "Webster"):
        assert text in result.output


def _help_texts(command: typer.main.click.Command) -> list[str]:
    texts = [(command.help or "").split("\n")[0]]
    texts += [p.help for p in command.params if getattr(p, "help", None)]
    return [t for t in texts if t]


@pytest.mark.parametrize("name", ["evaluate", "bench", "controllers", "leaderboard", "train", "tune"])
def test_help_shows_every_text_intact(name: str) -> None:
    command = typer.main.get_command(app).commands[name]
    result = runner.invoke(app, [name, "--help"], env=WIDE)
    assert result.exit_code == 0, result.output
    shown = " ".join(result.output.split())
    for text in _help_texts(command):
        assert Text.from_markup(text).plain == text, f"rich markup eats part of {text!r}"
        assert " ".join(text.split()) in shown, text
    if name == "bench":
        assert "per figure, in seconds." in shown


@pytest.mark.slow
def test_bench_prints_core_env_and_reference_tables() -> None:
    result = runner.invoke(app, ["bench", "--seconds", "0.2", "--skip-highway-env"])
    assert result.exit_code == 0, result.output
    assert "vehicle updates/s" in result.output and "EVCorridor/Grid-v2" in result.output


def test_a_soak_longer_than_a_resco_hour_allows_is_refused_by_name() -> None:
    # the route file's hour, played 3 times faster at maximum demand, holds 1,200 s: warm-up and horizon must fit
    result = runner.invoke(
        app, ["soak", "--env", "EVCorridor/RESCO-cologne1-v0", "--episodes", "1", "--horizon", "1300"], env=WIDE
    )
    assert_refused(result, "EVCorridor/RESCO-cologne1-v0", "'horizon_s' = 1360", "1200 s")
