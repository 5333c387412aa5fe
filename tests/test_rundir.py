"""evohum.rundir: the run directory's format, read, checked and written in one module."""

import json

import numpy as np
import pytest

from evohum import fileio, rundir
from evohum.rundir import (
    BEST,
    CONFIG,
    HISTORY,
    HISTORY_FIELDS,
    RunDir,
    read_best,
    read_config,
    read_history,
    read_history_rows,
    write_config,
    write_history,
)


def test_history_round_trips_to_the_same_bits_and_text(tmp_path):
    rows = [["ga", 0, 10, 0.1 + 0.2, 1 / 3, -2.5e-17, 0.25], ["hillclimb", 0, 10, 1.0, 1.0, 0.5, 0.0]]
    path = write_history(tmp_path / HISTORY, HISTORY_FIELDS, rows)
    assert path.read_text().splitlines()[0] == ",".join(HISTORY_FIELDS)
    history = read_history(path)
    assert history["ga"]["best_fitness"][0] == 0.1 + 0.2 and history["ga"]["best_so_far"][0] == 1 / 3
    assert read_history_rows(path)[0]["best_fitness"] == repr(0.1 + 0.2)
    assert RunDir(tmp_path).read_history().keys() == {"ga", "hillclimb"}


def test_config_is_written_and_read_back_and_its_faults_name_the_file_and_key(tmp_path):
    config = {"task": "handstand-v2", "task_file": None, "config": {"run": {"seed": 3}}, "episode": {}}
    write_config(tmp_path, config)
    assert read_config(tmp_path) == config == RunDir(tmp_path).read_config()
    assert (tmp_path / CONFIG).read_text() == json.dumps(config, indent=2) + "\n"
    with pytest.raises(FileNotFoundError, match="no config.json, so no run there"):
        read_config(tmp_path / "nowhere")
    for bad, key in (({"config": {}}, "task"), ({"task": "x", "config": []}, "config"),
                     ({"task": "x", "config": {"run": 1}}, "config.run"),
                     ({"task": "x", "config": {}, "start": "f"}, "start")):
        (tmp_path / CONFIG).write_text(json.dumps(bad))
        with pytest.raises(ValueError, match=rf"{CONFIG}: {key} should be"):
            read_config(tmp_path)
    (tmp_path / CONFIG).write_text("[1]")
    with pytest.raises(ValueError, match="JSON object"):
        read_config(tmp_path)


def test_best_json_faults_name_the_file_and_key(tmp_path):
    path = tmp_path / BEST
    path.write_text(json.dumps({"task": "handstand-v2", "algorithms": {"ga": {"genome": []}}, "episode": {"groups": []}}))
    with pytest.raises(ValueError, match=r"best.json: algorithms.ga.genome should be a table"):
        read_best(path)
    with pytest.raises(FileNotFoundError):
        RunDir(tmp_path / "nowhere").read_best()


def test_genome_from_best_orders_the_chromosomes_by_the_episode_groups():
    entry = {"genome": {"legs": [[1, 1]], "arms": [[2, -1]]}}
    genome = rundir.genome_from_best(entry, [{"name": "arms"}, {"name": "legs"}])
    assert genome.dtype == np.int64 and genome.tolist() == [[[2, -1]], [[1, 1]]]
    with pytest.raises(ValueError, match="no chromosome for joint group 'trunk'"):
        rundir.genome_from_best(entry, [{"name": "trunk"}])


def test_the_old_homes_keep_their_names_or_say_where_they_went():
    from evohum.run import results
    from evohum.search import record
    from evohum.viz import plots

    assert results.BEST_FORMAT == rundir.BEST_FORMAT and results.write_best_json is rundir.write_best
    assert results.genome_from_best is rundir.genome_from_best and record.HISTORY_FIELDS is HISTORY_FIELDS
    assert plots.read_history is read_history
    with pytest.raises(AttributeError, match=r"evohum.fileio.load_best is now evohum.rundir.read_best"):
        fileio.load_best  # noqa: B018
