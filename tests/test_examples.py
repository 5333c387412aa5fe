"""Every shipped genome in examples/ replays to the fitness stored with it."""

import json
from pathlib import Path

import pytest

from evohum.replay import replay

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.json"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_replays_to_its_stored_fitness(path, tmp_path):
    stored = json.loads(path.read_text())["algorithms"]
    report = replay(path, tmp_path, progress=False)
    assert set(report) == set(stored)
    for name, r in report.items():
        assert r["fitness"] == stored[name]["fitness"], name
        assert r["fell"] == stored[name]["fell"], name
    assert (tmp_path / "trajectory.csv").exists() and (tmp_path / "replay.html").exists()


def test_the_reference_headstand_rests_on_head_and_forearms(tmp_path):
    report = replay(EXAMPLES[0].parent / "handstand-tripod-reference.json", tmp_path, progress=False)
    metrics = report["reference"]["metrics"]
    assert metrics["handstand"] and metrics["ankle_alt_cm"] > metrics["waist_alt_cm"]
    assert {c.split("/")[0] for c in metrics["floor_contacts"]} == {"torso", "left_forearm", "right_forearm"}
