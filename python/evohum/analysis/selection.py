"""One candidate per seed from several studies' bests, chosen on validation worlds and
judged on test worlds (docs/guide/robustness.md, H22). No simulation: it reads the studies'
robustness reports (``python -m evohum.robustness --study DIR --seed S``).

    evohum select --validation-seed 2 --test-seed 3 --test-seed 0 \\
        runs/refine-h14-strat12-limbo-v2 runs/refine-h14-crn12-limbo-v2 runs/refine-crn12-limbo-v2

For each seed, the candidates are the studies' bests of that seed (one per study and
variant). The one chosen holds the task's verdict in the nominal world and has the
highest success rate in the validation seed's perturbed worlds (ODE only: the other
engine takes no part in the choice); ties go to the higher survival rate, then to the
study named first (and within a study, to the variant first in its robustness CSV).
Every study's validation report must have the same number of worlds. Then, for each test seed, the chosen candidate's report in that
seed's worlds: sendable or not (the verdict nominally, in >= 90 % of the worlds and in
the other engine), with the count over the seeds and its 95 % Wilson interval.

Prints a markdown table; ``--out FILE`` also writes one CSV row per seed with the chosen
best.json, so the behaviour can be replayed or sent (``python -m evohum.replay``).
Run it with evohum installed.
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path

from evohum.analysis.robustness import study_report_name
from evohum.analysis.stats import format_success, success_rate
from evohum.rundir import BEST


def _flag(text: str) -> bool | None:
    return None if text == "" else bool(int(text))


def report_worlds(study: Path, seed: int) -> int | None:
    """The number of perturbed worlds of a study's report for worlds of ``seed``, from
    the first line of its markdown table (None when that file is missing)."""
    path = study / f"{study_report_name(seed)}.md"
    match = re.search(r"in (\d+) perturbed worlds", path.read_text()) if path.exists() else None
    return int(match.group(1)) if match else None


def report_rows(study: Path, seed: int, algorithm: str) -> dict[int, dict[str, dict]]:
    """{seed: {variant: row}} of a study's robustness CSV for worlds of ``seed``, each
    row with the run's best.json path added (``best``)."""
    path = study / f"{study_report_name(seed)}.csv"
    if not path.exists():
        raise SystemExit(f"{path} does not exist: run python -m evohum.robustness --study {study} --seed {seed}")
    with (study / "study.csv").open(newline="") as f:
        run_dirs = {(r["variant"], int(r["seed"])): r["run_dir"] for r in csv.DictReader(f)}
    out: dict[int, dict[str, dict]] = {}
    with path.open(newline="") as f:
        for r in csv.DictReader(f):
            if r["algorithm"] != algorithm:
                continue
            s = int(r["seed"])
            run_dir = run_dirs.get((r["variant"], s))
            if run_dir is None:
                raise SystemExit(f"{path} reports variant {r['variant']!r} seed {s}, which {study / 'study.csv'} "
                                 "does not list: is the report from another study?")
            row = {"success_rate": float(r["success_rate"]), "survival_rate": float(r["survival_rate"]),
                   "nominal_verdict": bool(_flag(r["nominal_verdict"])), "other_verdict": _flag(r["other_verdict"]),
                   "sendable": bool(_flag(r["sendable"])), "best": str(study / run_dir / BEST)}
            out.setdefault(s, {})[r["variant"]] = row
    return out


def choose(candidates: list[dict]) -> int | None:
    """The index of the chosen candidate among validation rows, given in the order of
    preference for ties; None when none holds the verdict nominally."""
    held = [i for i, row in enumerate(candidates) if row["nominal_verdict"]]
    if not held:
        return None
    return max(held, key=lambda i: (candidates[i]["success_rate"], candidates[i]["survival_rate"], -i))


def select(studies: list[Path], validation_seed: int, test_seeds: list[int], algorithm: str) -> list[dict]:
    """One row per seed: the candidates' validation rows by name (``study/variant``, as
    the study was named), the chosen one's name and best.json, and its test rows
    (``test[seed]``, None when no candidate holds the verdict)."""
    worlds = {st: report_worlds(st, validation_seed) for st in studies}
    if len({w for w in worlds.values() if w is not None}) > 1:
        raise SystemExit("the validation reports differ in their number of worlds, so their rates do not compare: "
                         + ", ".join(f"{st}: {w}" for st, w in worlds.items()))
    validation = {st: report_rows(st, validation_seed, algorithm) for st in studies}
    tests = {t: {st: report_rows(st, t, algorithm) for st in studies} for t in test_seeds}
    seeds = sorted({s for rows in validation.values() for s in rows})
    out = []
    for s in seeds:
        candidates = [(f"{st}/{v}", row, st, v) for st in studies for v, row in validation[st].get(s, {}).items()]
        i = choose([row for _, row, _, _ in candidates])
        pick = candidates[i] if i is not None else None
        test = {}
        for t in test_seeds:
            row = tests[t][pick[2]].get(s, {}).get(pick[3]) if pick else None
            if pick and row is None:
                raise SystemExit(f"{pick[2]}: no report of seed {s} in the worlds of seed {t}")
            test[t] = row
        out.append({"seed": s, "candidates": {name: row for name, row, _, _ in candidates},
                    "chosen": pick[0] if pick else None, "best": pick[1]["best"] if pick else "", "test": test})
    return out


def markdown(rows: list[dict], validation_seed: int, test_seeds: list[int]) -> str:
    names = list(dict.fromkeys(n for r in rows for n in r["candidates"]))
    lines = ["| seed | " + " | ".join(f"{n}: seed {validation_seed}'s worlds" for n in names) + " | chosen | "
             + " | ".join(f"sendable, seed {t}'s worlds" for t in test_seeds) + " |",
             "|---|" + "---|" * (len(names) + 1 + len(test_seeds))]
    for r in rows:
        cells = []
        for n in names:
            c = r["candidates"].get(n)
            cells.append("–" if c is None else (f"{100 * c['success_rate']:.0f} %" if c["nominal_verdict"] else "not held"))
        tests = []
        for t in test_seeds:
            row = r["test"][t]
            tests.append("no (none held)" if row is None else
                         f"{'**yes**' if row['sendable'] else 'no'} ({100 * row['success_rate']:.0f} %, other engine "
                         + {True: "held", False: "lost", None: "not replayed"}[row["other_verdict"]] + ")")
        lines.append(f"| {r['seed']} | " + " | ".join(cells) + f" | {r['chosen'] or '–'} | " + " | ".join(tests) + " |")
    lines.append("| **sendable** | " + " | ".join("" for _ in names) + " | | "
                 + " | ".join(format_success(success_rate([bool(r["test"][t] and r["test"][t]["sendable"]) for r in rows]))
                              for t in test_seeds) + " |")
    return "\n".join(lines)


def selection_csv(rows: list[dict], test_seeds: list[int]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["seed", "chosen", "best"] + [f"sendable_seed{t}" for t in test_seeds])
    for r in rows:
        w.writerow([r["seed"], r["chosen"] or "", r["best"]]
                   + [int(bool(r["test"][t] and r["test"][t]["sendable"])) for t in test_seeds])
    return buf.getvalue()
