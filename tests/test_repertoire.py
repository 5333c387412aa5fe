"""A study's MAP-Elites archives judged elite by elite (``python -m evohum.robustness
--study DIR --archive``, docs/research/search.md S3): every marked elite gets its own
report, replayed from its own genome; a second pass reuses the reports; a study without
an archive is refused."""

import csv
import io
import json

import pytest

import evohum.analysis.repertoire as repertoire
from evohum.cli.robustness import main as robustness_main
from evohum.cli.study import main as study_main

# its module-scoped fixture is built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_repertoire")

SPEC = """\
name = "tiny-me"
tasks = ["handstand-v1"]
algorithms = ["mapelites"]
seeds = "3"
population = 6
generations = 2

[base.task]
duration = 2.0

[base.mapelites]
chromosome_length = 6

[variants.me]
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A one-run MAP-Elites study whose archive has two elites marked by hand (a 2 s
    handstand-v1 holds none of its own), so that there is something to judge."""
    root = tmp_path_factory.mktemp("repertoire")
    (root / "tiny-me.toml").write_text(SPEC)
    out = root / "s"
    assert study_main([str(root / "tiny-me.toml"), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    archive = out / "runs" / "me" / "handstand-v1-seed3" / "archive.csv"
    rows = list(csv.DictReader(io.StringIO(archive.read_text())))
    assert len(rows) >= 3
    for r in rows[:2]:
        r["marked"] = "true"
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    archive.write_text(buf.getvalue())
    return out, rows


def test_every_marked_elite_is_judged_from_its_own_genome_and_counted_per_run(study, capsys):
    out, elites = study
    assert robustness_main(["--study", str(out), "--archive", "--worlds", "2", "--workers", "1"]) == 0
    assert "wrote" in capsys.readouterr().out
    rows = list(csv.DictReader(io.StringIO((out / "archive-robustness.csv").read_text())))
    assert [(r["cell_0"], r["cell_1"]) for r in rows] == [(e["cell_0"], e["cell_1"]) for e in elites[:2]]
    for row, elite in zip(rows, elites):
        # the nominal replay of the elite's own genome gives its archived fitness
        assert float(row["nominal_fitness"]) == pytest.approx(float(elite["fitness"]), rel=1e-5)
        assert float(row["measure_0"]) == pytest.approx(float(elite["waist_alt_cm"]), rel=1e-5)
        report = json.loads((out / "robustness" / "me" / "handstand-v1-seed3-archive" /
                             f"cell-{row['cell_0']}-{row['cell_1']}.json").read_text())
        assert report["worlds"] == 2 and list(report["algorithms"]) == ["mapelites"]
    md = (out / "archive-robustness.md").read_text()
    assert f"| me | handstand-v1 | 3 | {len(elites)} | 2 | " in md


def test_a_second_pass_reuses_the_reports(study, monkeypatch):
    out, _ = study
    repertoire.archive_robustness(out, worlds=2, workers=1, progress=False)

    def no_replay(*args, **kwargs):
        raise AssertionError("a report made alike should be reused")

    monkeypatch.setattr(repertoire, "robustness", no_replay)
    rows, runs = repertoire.archive_robustness(out, worlds=2, workers=1, progress=False)
    assert len(rows) == 2 and runs[0]["behaviours"] == 2 and runs[0]["report_episodes"] == 2 * (2 + 1 + 1)


def test_a_cell_whose_elite_changed_is_judged_again(study, monkeypatch):
    out, elites = study
    repertoire.archive_robustness(out, worlds=2, workers=1, progress=False)
    folder = out / "robustness" / "me" / "handstand-v1-seed3-archive"
    cell = f"{elites[0]['cell_0']}-{elites[0]['cell_1']}"
    stale = json.loads((folder / f"best-cell-{cell}.json").read_text())
    stale["algorithms"]["mapelites"]["fitness"] = -1.0  # as if an earlier pass had judged another elite there
    (folder / f"best-cell-{cell}.json").write_text(json.dumps(stale))
    judged = []
    real = repertoire.robustness
    monkeypatch.setattr(repertoire, "robustness", lambda path, **kw: judged.append(path) or real(path, **kw))
    repertoire.archive_robustness(out, worlds=2, workers=1, progress=False)
    assert [p.name for p in judged] == [f"best-cell-{cell}.json"]


def test_archive_needs_a_study_with_an_archive_and_the_other_engine(tmp_path, study, capsys):
    with pytest.raises(SystemExit):
        robustness_main(["examples/limbo.json", "--archive"])
    assert "--archive judges the archives of a study" in capsys.readouterr().err
    for extra in (["--no-other-engine"], ["--algorithm", "mapelites"]):
        with pytest.raises(SystemExit):
            robustness_main(["--study", str(study[0]), "--archive", *extra])
        assert "needs the other engine" in capsys.readouterr().err
    (tmp_path / "study.csv").write_text("variant,task,algorithm,seed,run_dir\nv,limbo,ga,0,runs/x\n")
    assert robustness_main(["--study", str(tmp_path), "--archive"]) == 2
    assert "no run of an algorithm that keeps an archive" in capsys.readouterr().err


def test_the_records_keep_the_archive_and_the_repertoire_is_judged_from_them(study, tmp_path):
    """A study's records keep a MAP-Elites run's archive and its course and the study's
    table, so the repertoire's count and the comparison recompute from them alone."""
    from evohum.analysis.compare import compare_rows
    from evohum.analysis.study.records import copy_records

    out, _ = study
    copy_records(out, tmp_path / "records")
    run = tmp_path / "records" / "me" / "handstand-v1-seed3"
    assert {p.name for p in run.iterdir()} >= {"archive.csv", "archive-course.csv", "best.json", "history.csv"}
    assert (tmp_path / "records" / "study.csv").exists()
    rows, runs = repertoire.archive_robustness(tmp_path / "records", worlds=2, workers=1, progress=False)
    again, _ = repertoire.archive_robustness(out, worlds=2, workers=1, progress=False)
    assert [r["sendable"] for r in rows] == [r["sendable"] for r in again] and runs[0]["behaviours"] == 2
    assert compare_rows([tmp_path / "records"], "handstand-v1")[0]["history"] == run / "history.csv"
