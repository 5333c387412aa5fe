"""Ship a run's best genome as an examples/ file, with where it came from.

    evohum export RUN/best.json examples/NAME.json --algorithm ga \
        --how "evolved by the GA: study C, seed 4, the median of seeds 0-9" \
        --command "python -m evohum.study studies/confirm-handstand-v2.toml --out runs/confirm-handstand-v2" \
        --budget "population 100, 50 generations (5,100 evaluations), the paper's"

BEST may also be a run directory still under way: its best so far, from checkpoint.json
(an algorithm that has finished its budget has its final best there). The file is the
run's best.json with only the chosen algorithms and a ``provenance``
block (how, command, budget). ``--task-option KEY=JSON`` writes a task option the run
left at a default that has changed since (a best.json from before ``reward`` was
recorded, say). The file is replayed before it is written: a genome that does not
replay to its stored fitness is refused.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from evohum.fileio import atomic_write_text
from evohum.run.replay import replay
from evohum.rundir import RunDir, read_best


def best_of(path: Path) -> dict:
    """best.json's document, from the file or from a run directory's checkpoint."""
    if path.is_dir() and RunDir(path).best.exists():
        path = RunDir(path).best
    if path.is_file():
        return read_best(path)
    from evohum.run.experiment import best_so_far

    return best_so_far(path)[0]


def export_example(best_path: Path, out: Path, algorithms: list[str], provenance: dict[str, str],
                   task_options: dict | None = None) -> tuple[dict, dict]:
    """Write ``out``: the best.json (or run directory) at ``best_path`` with only
    ``algorithms``, ``task_options`` set and a ``provenance`` block (how, command,
    budget), after replaying it to its stored fitness (ReplayMismatch otherwise).
    Returns (the document written, the replay's report per algorithm)."""
    best = best_of(Path(best_path))
    missing = [a for a in algorithms if a not in best["algorithms"]]
    if missing:
        raise ValueError(f"{best_path} has no {', '.join(missing)} (it has {', '.join(best['algorithms'])})")
    best["algorithms"] = {a: best["algorithms"][a] for a in algorithms}
    for key, value in (task_options or {}).items():
        best.setdefault("task_options", {})[key] = value
    best["provenance"] = dict(provenance)
    text = json.dumps(best, indent=2) + "\n"
    out = Path(out)
    with tempfile.TemporaryDirectory() as tmp:
        candidate = Path(tmp) / out.name
        candidate.write_text(text)
        report = replay(candidate, Path(tmp) / "replay", progress=False)  # raises ReplayMismatch
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, text)
    return best, report
