"""Submissions: a genuine file passes verification; a malformed or tampered one is rejected with a
message naming the problem; the published schema is current; the leaderboard keeps only verified
files and every other entry intact."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from evcorridor.evaluation.suite import load_suite
from evcorridor.leaderboard.submission import (
    SubmissionError,
    json_schema,
    make_submission,
    verify,
    write_submission,
)

ROOT = Path(__file__).resolve().parents[2]


TINY = """
name = "tiny"
version = "1.0"
env_id = "EVCorridor/Intersection-v2"
seeds = [10000, 10001, 10002]
[protocol]
horizon_s = 60.0
warmup_s = 30.0
ev_entry_time_s = [5.0, 10.0]
[scenarios.light]
demand_level = 0.5
config = { demand_vph = [450, 300, 450, 300] }
[scenarios.medium]
demand_level = 1.0
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> dict:
    path = tmp_path_factory.mktemp("suite") / "tiny.toml"
    path.write_text(TINY)
    return {"tiny": load_suite(path)}


@pytest.fixture(scope="module")
def genuine(tmp_path_factory, tiny) -> Path:
    out = tmp_path_factory.mktemp("subs")
    data = make_submission("preemption", "my-preemption", ["A. Author"], tracks=[tiny["tiny"]], workers=2)
    return write_submission(data, out)


def tampered(genuine: Path, tmp_path: Path, change) -> Path:
    data = json.loads(genuine.read_text())
    change(data)
    path = tmp_path / genuine.name
    path.write_text(json.dumps(data))
    return path


def test_the_published_schema_is_current() -> None:
    published = json.loads((ROOT / "leaderboards" / "submission.schema.json").read_text())
    assert published == json_schema(), (
        "stale: python -m evcorridor.leaderboard.submission > leaderboards/submission.schema.json"
    )


def test_a_genuine_submission_passes_in_full(genuine: Path, tiny) -> None:
    sub, notes = verify(genuine, full=True, workers=2, suites=tiny)
    assert sub.name == "my-preemption" and sub.tracks[0].suite == "tiny"
    assert "6 of 6 episodes re-run, identical" in notes[-1]
    assert sub.tracks[0].episodes[0].decisions is not None


def test_a_suite_nobody_ships_is_refused(genuine: Path) -> None:
    with pytest.raises(SubmissionError, match="unknown suite 'tiny'"):
        verify(genuine)


def _alter_number(data: dict) -> None:
    m = data["tracks"][0]["episodes"][1]["metrics"]
    m["ev_response_time_s"] = m["ev_response_time_s"] - 0.5


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (_alter_number, r"scenario 'light' seed 10001: re-run gives ev_response_time_s = .*, the file says"),
        (lambda d: d.pop("authors"), r"field 'authors': Field required"),
        (lambda d: d["tracks"][0]["episodes"][0].update(seed="ten"), r"field 'tracks.0.episodes.0.seed'.*integer"),
        (lambda d: d["tracks"][0].update(suite_hash="0" * 64), r"suite_hash 0000000000000000... .* is not the shipped"),
        (lambda d: d["tracks"][0]["episodes"].pop(2), r"episodes missing \[\('light', 10002\)\]"),
        (lambda d: d["tracks"][0]["episodes"].append(d["tracks"][0]["episodes"][0]), "appears twice"),
        (lambda d: d.update(evcorridor_version="0.0.1"), "made with evcorridor 0.0.1"),
        (lambda d: d.update(colour="red"), r"field 'colour': Extra inputs are not permitted"),
    ],
)
def test_a_malformed_or_tampered_file_is_rejected_naming_the_problem(genuine, tiny, tmp_path, change, match) -> None:
    with pytest.raises(SubmissionError, match=match):
        verify(tampered(genuine, tmp_path, change), full=True, workers=2, suites=tiny)


def test_truncated_json_is_rejected(genuine, tmp_path) -> None:
    path = tmp_path / "cut.json"
    path.write_text(genuine.read_text()[:500])
    with pytest.raises(SubmissionError, match=r"not valid JSON"):
        verify(path)


@pytest.mark.slow  # about 9 s; the default suite keeps the genuine and tampered submission cases
def test_the_leaderboard_takes_verified_files_only(genuine, tiny, tmp_path) -> None:
    from evcorridor.leaderboard.run import verified_submissions

    folder = tmp_path / "submissions"
    folder.mkdir()
    (folder / genuine.name).write_text(genuine.read_text())
    bad = tampered(genuine, tmp_path, lambda d: d.update(name="other", authors=[]))
    (folder / "other.json").write_text(bad.read_text())
    (folder / "taken.json").write_text(tampered(genuine, tmp_path, lambda d: d.update(name="fixed-time")).read_text())
    accepted, rejected = verified_submissions(folder, workers=2, taken=["fixed-time"], suites=tiny)
    assert [s.name for s in accepted] == ["my-preemption"]
    assert set(rejected) == {"other.json", "taken.json"}
    assert "authors" in rejected["other.json"] and "already on the leaderboard" in rejected["taken.json"]
