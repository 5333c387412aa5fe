"""H-RR13 (docs/research/robot-ready.md): a chain's bests chosen seed by seed in validation
worlds, then judged by the robustness reports already made of each.

    python studies/scripts/validation_select.py                      # from the repository's root
    python studies/scripts/validation_select.py --studies A B --out docs/studies/NAME

``--studies``: two or more studies of one chain, in stage order (their bests are the
candidates; default H-RR2x1.5's and H-RR9's x1.5 refinements). For every seed each
candidate (``studies/records/STUDY/*/TASK-seedS/best.json``) is replayed nominally and in
``--worlds`` validation worlds of the seed in ODE and in MuJoCo
(:func:`evohum.analysis.validation.validate`); :func:`~evohum.analysis.validation.choose`
picks one, and the chosen one's ``sendable`` is read from its study's report
(``docs/studies/STUDY/robustness.csv``, 20 worlds of seed 0 and MuJoCo's nominal world,
none of which the selection saw). ``--other-worlds``: also the chosen best's report with
its 20 worlds run in MuJoCo too (``sendable_held_out``, a stricter count stated beside;
about a minute a seed). Writes ``selection.csv`` and ``selection.md`` into
``--out`` (default ``docs/studies/rr-select-x1.5-handstand``) and prints the count.
"""

import argparse
import csv
import glob
import sys
from pathlib import Path

from evohum.analysis.robustness import robustness
from evohum.analysis.stats import sign_test, wilson_interval
from evohum.analysis.validation import choose, selection_key, validate
from evohum.fileio import atomic_write_text, csv_text
from evohum.physics.model import load_model

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = ("rr-robust-x1.5-handstand", "rr-robust12-x1.5-handstand")


def report_rows(study: str) -> dict[int, dict]:
    with open(ROOT / "docs" / "studies" / study / "robustness.csv", newline="") as f:
        return {int(r["seed"]): r for r in csv.DictReader(f)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--studies", nargs="+", default=list(DEFAULT), help="studies of one chain, in stage order")
    p.add_argument("--seeds", default="0-9", help="seeds, as a range A-B (default 0-9)")
    p.add_argument("--worlds", type=int, default=10, help="validation worlds per engine (default 10)")
    p.add_argument("--out", default="docs/studies/rr-select-x1.5-handstand", help="where selection.csv/.md go")
    p.add_argument("--other-worlds", action="store_true",
                   help="also count the chosen bests sendable in the report's worlds run in MuJoCo")
    args = p.parse_args(argv)
    if len(args.studies) < 2:
        p.error("--studies needs at least two studies to choose between")
    lo, hi = (int(x) for x in args.seeds.split("-"))
    model = load_model()
    reports = {s: report_rows(s) for s in args.studies}
    rows = []
    for seed in range(lo, hi + 1):
        entries, paths_of = [], []
        for study in args.studies:
            paths = glob.glob(str(ROOT / "studies" / "records" / study / "*" / f"*-seed{seed}" / "best.json"))
            if len(paths) != 1:
                sys.exit(f"{study}: expected one best.json for seed {seed}, found {len(paths)}")
            entries.append(validate(paths[0], "ga", worlds=args.worlds, seed=seed, model=model))
            paths_of.append(paths[0])
        chosen = choose(entries)
        for k, (study, e) in enumerate(zip(args.studies, entries)):
            eligible, low, mean = selection_key(e)
            rows.append({"seed": seed, "study": study, "nominal": int(e["nominal"]),
                         "torque_feasible": int(e["torque_feasible"]),
                         **{f"share_{eng}": round(v, 4) for eng, v in e["shares"].items()},
                         "chosen": int(k == chosen), "report_sendable": int(reports[study][seed]["sendable"])})
            if args.other_worlds:
                held = (robustness(paths_of[k], algorithms=["ga"], other_worlds=True, workers=1)["algorithms"]["ga"]
                        ["sendable_held_out"]) if k == chosen else ""
                rows[-1]["report_sendable_held_out"] = "" if held == "" else int(held)
        print(f"seed {seed}: " + ", ".join(f"{r['study']} {r.get('share_ode', '-')}/{r.get('share_mujoco', '-')}"
                                           f"{' *' if r['chosen'] else ''} (sendable {r['report_sendable']})"
                                           for r in rows[-len(args.studies):]), flush=True)
    chosen = [r for r in rows if r["chosen"]]
    k, n = sum(r["report_sendable"] for r in chosen), len(chosen)
    first = {r["seed"]: r["report_sendable"] for r in rows if r["study"] == args.studies[0]}
    gained = sum(1 for r in chosen if r["report_sendable"] and not first[r["seed"]])
    lost = sum(1 for r in chosen if first[r["seed"]] and not r["report_sendable"])
    p_value = sign_test([r["report_sendable"] for r in chosen], [first[r["seed"]] for r in chosen])
    lo_ci, hi_ci = wilson_interval(k, n)
    held_out = [r["report_sendable_held_out"] for r in chosen] if args.other_worlds else []
    best_possible = sum(1 for s in first if any(r["report_sendable"] for r in rows if r["seed"] == s))
    out = ROOT / args.out
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "selection.csv", csv_text(list(rows[0]), rows))
    lines = [f"Chosen in {args.worlds} validation worlds per engine (ODE, MuJoCo) among {', '.join(args.studies)}"
             f" (`python studies/scripts/validation_select.py`). Each cell: the share of the validation worlds in "
             "which the behaviour holds per engine, then the robustness report's verdict of that best.", "",
             f"- sendable by the report: **{k} of {n}** (Wilson 95 % [{lo_ci * 100:.0f}, {hi_ci * 100:.0f}] %);"
             f" a perfect chooser {best_possible} of {n}",
             f"- against {args.studies[0]} alone: {gained} gained, {lost} lost, exact sign test "
             f"p = {p_value:.3g}"]
    if held_out:
        lines.append(f"- sendable also in the report's 20 worlds run in MuJoCo (`--other-worlds`, a stricter check "
                     f"beside the count): {sum(held_out)} of {n}")
    lines += ["",
             "| seed | " + " | ".join(args.studies) + " |", "|---|" + "---|" * len(args.studies)]
    for seed in range(lo, hi + 1):
        cells = [f"{'**chosen** ' if r['chosen'] else ''}ODE {r.get('share_ode', '-')}, MuJoCo "
                 f"{r.get('share_mujoco', '-')}{'' if r['nominal'] else ', lost nominally'}"
                 f"{'' if r['torque_feasible'] else ', over an effort'}; report: sendable {r['report_sendable']}"
                 + ("" if r.get("report_sendable_held_out", "") == "" else
                    f", also in MuJoCo's report worlds {r['report_sendable_held_out']}")
                 for r in rows if r["seed"] == seed]
        lines.append(f"| {seed} | " + " | ".join(cells) + " |")
    atomic_write_text(out / "selection.md", "\n".join(lines) + "\n")
    print("\n".join(line for line in lines if line.startswith("- ")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
