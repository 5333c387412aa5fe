"""The search interface and its registry; CMA-ES (pycma) and MAP-Elites (pyribs) behind
it: determinism for a seed, no global random state touched, states that resume to the
same bytes, strict options, and whole runs (resumed, 1 or 2 workers) to the same bytes.
The GA's and the hill climber's own tests are test_ga.py and test_hillclimb.py."""

import ast
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from evohum.cli.run import main
from evohum.run.options import RunOptions, resolve_config
from evohum.search import CMAES, Descriptor, MapElites, get_algorithm
from evohum.search.cmaes import decode, encode
from evohum.search.genome import random_genome, validate_genome
from evohum.search.options import CMAESOptions, MapElitesOptions
from evohum.search.registry import (
    PAIR_NAME,
    PAPER_PAIR,
    algorithm_choices,
    algorithm_names,
    default_algorithm,
    register,
    run_algorithms,
)
from evohum.tasks import get_task

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "evohum"
TINY = {"task": {"duration": 2.0}, "ga": {"chromosome_length": 6}}
DESCRIPTORS = (Descriptor("a", 0.0, 60.0), Descriptor("b", 0.0, 6.0))


# -- the registry ---------------------------------------------------------------------------

def test_the_registry_names_the_algorithms_and_the_papers_pair():
    assert algorithm_names()[:4] == ["ga", "hillclimb", "cmaes", "mapelites"]
    assert algorithm_choices()[-1] == PAIR_NAME == "both"
    assert run_algorithms("both") == PAPER_PAIR == ("ga", "hillclimb")
    assert run_algorithms("cmaes") == ("cmaes",)
    assert default_algorithm() == "ga" and default_algorithm(["mapelites", "hillclimb"]) == "hillclimb"
    for name in algorithm_names():
        cls = get_algorithm(name)
        assert cls.name == name and cls.Options.section == name and cls.label


@pytest.mark.parametrize("word, close", [("cmaess", "cmaes"), ("map-elites", "mapelites"), ("hilclimb", "hillclimb")])
def test_an_unknown_algorithm_suggests_the_close_one(word, close):
    with pytest.raises(ValueError, match=f"unknown search algorithm '{word}'; did you mean '{close}'"):
        get_algorithm(word)
    with pytest.raises(ValueError, match=f"did you mean '{close}'"):
        RunOptions.from_dict({"algorithm": word})


def test_register_refuses_a_clash_and_a_nameless_algorithm():
    with pytest.raises(ValueError, match="already registered"):
        register(type("Other", (CMAES,), {"name": "ga"}))
    with pytest.raises(ValueError, match="a name other than 'both'"):
        register(type("Both", (CMAES,), {"name": "both"}))


def _name_literals(tree, names):
    """(line, text) of every string constant in ``tree`` that is an algorithm's name."""
    return [(n.lineno, n.value) for n in ast.walk(tree) if isinstance(n, ast.Constant) and n.value in names]


#: Modules allowed to say a name (none: the robot-ready plans read the GA's as registry.GA).
ALLOWED: set[Path] = set()


def test_only_the_search_layer_knows_the_algorithms_names():
    """No module outside evohum/search/ says an algorithm's name (or the pair's) as a string:
    what differs between algorithms is a property of the algorithm, read through the registry."""
    names = {*algorithm_names(), PAIR_NAME}
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] == "search" or rel in ALLOWED:
            continue
        found += [f"{rel}:{line}: {text!r}" for line, text in _name_literals(ast.parse(path.read_text()), names)]
    assert not found, "algorithm names outside search/:\n" + "\n".join(found)


# -- the encoding ---------------------------------------------------------------------------

@pytest.mark.parametrize("speed_levels", [0, 3])
def test_cmaes_decodes_every_vector_to_a_valid_genome_and_a_genome_back_to_itself(speed_levels):
    rng = np.random.default_rng(1)
    for _ in range(200):
        x = rng.normal(0.0, 2.0, size=2 * (2 * 7 + (1 if speed_levels else 0)))
        validate_genome(decode(x, 2, 7, 9, speed_levels), 9, speed_levels=speed_levels)
    g = random_genome(rng, 2, 7, 9, speed_levels)
    back = decode(encode(g, 9, speed_levels, 0.1), 2, 7, 9, speed_levels)
    assert back.tolist() == g.tolist()


# -- the algorithms on a toy fitness ----------------------------------------------------------

def _toy(genomes):
    """A fitness (times and types summed, with a wobble) and its metrics."""
    f = [float(g[..., 0].sum() + 0.5 * g[..., 1].sum() + 0.01 * g[0, 0, 0]) for g in genomes]
    metrics = [{"a": float(g[..., 0].sum()), "b": float(g[..., 1].sum()), "ok": bool(g[0, 0, 1])} for g in genomes]
    return np.array(f), np.array([g[0, 0, 1] == 0 for g in genomes]), metrics


def _make(name, seed, **options):
    o = {"population": 6, "generations": 4, "chromosome_length": 4, **options}
    if name == "mapelites":
        return MapElites({**o, "bins": [5, 4]}, 2, 12, np.random.default_rng(seed), descriptors=DESCRIPTORS,
                         verdicts=("ok",))
    return CMAES(o, 2, 12, np.random.default_rng(seed))


def _drive(search, stop_after=None):
    asked = []
    while not search.done and (stop_after is None or search.generation < stop_after):
        genomes = search.ask()
        asked.append([g.tolist() for g in genomes])
        search.tell(*_toy(genomes))
    return asked


@pytest.mark.parametrize("name", ["cmaes", "mapelites"])
def test_a_seed_fixes_the_run_and_no_global_random_state_is_touched(name):
    np.random.seed(12345)
    before = np.random.get_state()[1].copy()
    a, b, c = _make(name, 7), _make(name, 7), _make(name, 8)
    ask_a, ask_b, ask_c = _drive(a), _drive(b), _drive(c)
    assert ask_a == ask_b and ask_a != ask_c
    assert a.best[1] == b.best[1] and a.history == b.history
    assert a.evaluations == 6 * 5 and len(a.history) == 5
    assert (np.random.get_state()[1] == before).all(), "pycma or ribs drew from numpy's global generator"


@pytest.mark.parametrize("name", ["cmaes", "mapelites"])
@pytest.mark.parametrize("cut", [1, 3])
def test_a_state_resumes_to_the_same_run(name, cut):
    whole = _make(name, 3)
    asked_whole = _drive(whole)
    part = _make(name, 3)
    asked = _drive(part, stop_after=cut)
    state = json.loads(json.dumps(part.state_dict()))  # through JSON, as a checkpoint
    resumed = _make(name, 99)  # another generator: the state's replaces it
    resumed.load_state_dict(state)
    assert json.dumps(resumed.state_dict()) == json.dumps(state)
    asked += _drive(resumed)
    assert asked == asked_whole
    assert json.dumps(resumed.state_dict()) == json.dumps(whole.state_dict())


def test_cmaes_restarts_when_pycma_stops_and_resumes_across_a_restart():
    flat = _make("cmaes", 5, generations=30)
    while not flat.done:
        genomes = flat.ask()
        flat.tell(np.zeros(len(genomes)), np.zeros(len(genomes), bool))  # a flat fitness: pycma stops
    assert flat.restarts >= 1
    state = json.loads(json.dumps(flat.state_dict()))
    again = _make("cmaes", 0, generations=30)
    again.load_state_dict(state)
    assert json.dumps(again.state_dict()) == json.dumps(state)


def test_map_elites_keeps_the_first_best_of_each_cell_and_marks_the_verdicts():
    me = _make("mapelites", 2)
    _drive(me)
    archive = me.archive()
    cells = [e.cell for e in archive.elites]
    assert cells == sorted(set(cells)) and len(cells) >= 2
    assert max(e.fitness for e in archive.elites) == me.best[1]
    for e in archive.elites:
        assert e.marked == bool(e.genome[0, 0, 1]) and 1 <= e.found_at <= me.evaluations
    assert archive.grid().shape == (5, 4)


def test_a_map_elites_checkpoint_without_the_course_resumes_with_the_course_from_there():
    me = _make("mapelites", 2)
    _drive(me)
    assert [c["generation"] for c in me.archive().course] == list(range(len(me.history)))
    state = json.loads(json.dumps(me.state_dict()))
    del state["course"]  # a checkpoint written before the course was kept
    again = _make("mapelites", 2)
    again.load_state_dict(state)
    assert again.archive().course == ()
    assert [e.to_json() for e in again.archive().elites] == [e.to_json() for e in me.archive().elites]


def test_map_elites_needs_two_descriptors_and_the_metrics():
    with pytest.raises(ValueError, match="two behaviour descriptors"):
        MapElites(None, 1, 40, np.random.default_rng(0))
    me = _make("mapelites", 0)
    genomes = me.ask()
    with pytest.raises(ValueError, match="task metrics"):
        me.tell(np.ones(len(genomes)), np.zeros(len(genomes), bool))
    with pytest.raises(ValueError, match="descriptor 'a' should be a finite number"):
        me.tell(np.ones(len(genomes)), np.zeros(len(genomes), bool), [{"a": None, "b": 1.0}] * len(genomes))


@pytest.mark.parametrize("table, data, message", [
    (CMAESOptions, {"sigma": 0.2}, "unknown key 'sigma' in cmaes options; did you mean 'sigma0'?"),
    (CMAESOptions, {"sigma0": 0.0}, "cmaes option 'sigma0' should be in (0, 1]"),
    (CMAESOptions, {"population": 1}, "cmaes option 'population' should be >= 2"),
    (MapElitesOptions, {"bin": [3, 3]}, "did you mean 'bins'?"),
    (MapElitesOptions, {"bins": [3, 0]}, "mapelites option 'bins' should be two whole numbers >= 1"),
    (MapElitesOptions, {"bins": [3, 3, 3]}, "should have 2 values"),
])
def test_bad_options_are_rejected_with_a_suggestion(table, data, message):
    with pytest.raises(ValueError) as e:
        table.from_dict(data)
    assert message in str(e.value)


# -- configurations ----------------------------------------------------------------------------

def test_the_papers_configurations_hold_the_same_sections_as_before():
    """A GA or hill-climbing run's configuration (so its config.json and checkpoint hash)
    holds only the sections it always had; another algorithm's section only when it runs."""
    handstand = get_task("handstand")
    for algorithm in ("ga", "hillclimb", "both"):
        assert list(resolve_config(handstand, {}, algorithm=algorithm)) == ["task", "ga", "hillclimb", "physics", "run"]
    config = resolve_config(get_task("kick"), {}, algorithm="cmaes", population=8)
    assert list(config) == ["task", "ga", "hillclimb", "cmaes", "physics", "run"]
    assert config["cmaes"].chromosome_length == 8 and config["cmaes"].initial_change_prob == 0.1  # kick's GA genes
    assert config["cmaes"].population == 8
    config = resolve_config(get_task("limbo"), {"mapelites": {"bins": [4, 6]}}, algorithm="ga")
    assert config["mapelites"].bins == (4, 6) and config["mapelites"].initial_change_prob == 0.02


def test_every_task_has_two_descriptors_its_metrics_hold():
    from evohum.tasks import task_ids

    for task_id in task_ids():
        if not task_id.startswith(("handstand-", "limbo-", "kick-")):  # tasks other tests register
            continue
        task = get_task(task_id)
        assert len(task.descriptors) == 2, task_id


# -- whole runs ----------------------------------------------------------------------------------

def _run(tmp_path, name, *args):
    cfg = tmp_path / f"{name}.config.json"
    cfg.write_text(json.dumps(TINY))
    out = tmp_path / name
    return main([*args, "--config", str(cfg), "--out", str(out), "--no-progress"]), out


def _interrupted(monkeypatch, after):
    import evohum.run.experiment as experiment

    calls = {"n": 0}
    evaluate = experiment.Evaluator.__call__

    def interrupted(self, genomes, **kwargs):
        calls["n"] += 1
        if calls["n"] > after:
            raise KeyboardInterrupt
        return evaluate(self, genomes, **kwargs)

    monkeypatch.setattr(experiment.Evaluator, "__call__", interrupted)
    return lambda: monkeypatch.setattr(experiment.Evaluator, "__call__", evaluate)


@pytest.mark.parametrize("algorithm, files", [
    ("cmaes", ("history.csv", "best.json")),
    ("mapelites", ("history.csv", "best.json", "archive.csv", "archive-course.csv")),
])
def test_a_run_is_the_same_bytes_for_two_workers_and_after_an_interruption(tmp_path, monkeypatch, algorithm, files):
    args = ["handstand", "--algorithm", algorithm, "--population", "5", "--generations", "3", "--seed", "4"]
    code, whole = _run(tmp_path, "whole", *args, "--workers", "1")
    assert code == 0
    code, two = _run(tmp_path, "two", *args, "--workers", "2")
    assert code == 0
    restore = _interrupted(monkeypatch, 2)
    code, cut = _run(tmp_path, "cut", *args, "--workers", "1")
    assert code == 130 and len((cut / "history.csv").read_text().splitlines()) == 3
    restore()
    assert main(["--resume", str(cut), "--no-progress"]) == 0
    for name in files:
        assert (two / name).read_bytes() == (whole / name).read_bytes(), name
        assert (cut / name).read_bytes() == (whole / name).read_bytes(), name
    history = list(csv.DictReader(io_text(whole / "history.csv")))
    assert [r["algorithm"] for r in history] == [algorithm] * 4 and history[-1]["evaluations"] == "20"
    best = json.loads((whole / "best.json").read_text())
    assert list(best["algorithms"]) == [algorithm]
    assert "cmaes" not in json.loads((whole / "config.json").read_text())["config"] or algorithm == "cmaes"


def test_a_map_elites_run_writes_its_archive_and_its_best_is_the_archives(tmp_path):
    code, out = _run(tmp_path, "me", "handstand", "--algorithm", "mapelites", "--population", "6",
                     "--generations", "2", "--seed", "1", "--workers", "1")
    assert code == 0 and (out / "archive.png").stat().st_size > 0
    rows = list(csv.DictReader(io_text(out / "archive.csv")))
    assert rows and list(rows[0])[:4] == ["cell_0", "cell_1", "waist_alt_cm", "ankle_alt_cm"]
    best = json.loads((out / "best.json").read_text())["algorithms"]["mapelites"]
    assert best["fitness"] == max(float(r["fitness"]) for r in rows)
    # the course: a row per generation, its last the archive as written
    course = list(csv.DictReader(io_text(out / "archive-course.csv")))
    assert [int(c["evaluations"]) for c in course] == [6, 12, 18] and (out / "archive-course.png").exists()
    assert int(course[-1]["elites"]) == len(rows) and float(course[-1]["coverage"]) == len(rows) / 100
    assert int(course[-1]["behaviours"]) == sum(r["marked"] == "true" for r in rows)
    assert float(course[-1]["qd_score"]) == pytest.approx(sum(float(r["fitness"]) for r in rows))
    assert all(int(a["elites"]) <= int(b["elites"]) for a, b in zip(course, course[1:]))  # a cell stays filled
    assert sum(r["marked"] == "true" for r in rows) == 0 or best["metrics"]["handstand"]
    # any elite replays by its cell, to its archived fitness; an empty cell names filled ones near it
    from evohum.cli.replay import main as replay_main

    other = min(rows, key=lambda r: float(r["fitness"]))
    cell = f"{other['cell_0']},{other['cell_1']}"
    assert replay_main([str(out / "best.json"), "--cell", cell, "--out", str(tmp_path / "cell")]) == 0
    chosen = json.loads((tmp_path / "cell" / f"best-cell-{other['cell_0']}-{other['cell_1']}.json").read_text())
    assert chosen["algorithms"]["mapelites"]["fitness"] == float(other["fitness"])
    assert (tmp_path / "cell" / "filmstrip.png").exists()
    filled = {(int(r["cell_0"]), int(r["cell_1"])) for r in rows}
    empty = next((i, j) for i in range(10) for j in range(10) if (i, j) not in filled)
    assert replay_main([str(out / "best.json"), "--cell", "{},{}".format(*empty), "--out", str(tmp_path / "e")]) == 2
    assert replay_main([str(out / "best.json"), "--cell", "x", "--out", str(tmp_path / "e")]) == 2


def io_text(path):
    import io

    return io.StringIO(path.read_text())
