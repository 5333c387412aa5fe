"""What a plan's ``retry_when`` would have changed in finished robot-ready runs
(docs/research/robot-ready.md, H-RR27), recomputed from their records alone: per
attempt, whether its search's best had the named verdicts, and so whether the gate
would have skipped its refinements; then the gated run replayed on the recorded
validation entries (each candidate's entry is its own, so the gate's choice among the
candidates left is exact), and the episodes and stage seconds the skips save.

    python studies/scripts/retry_when.py --when limbo_posture=false --when clears_bar=true \
        studies/records/rr-limbo-retry4/*/ > gate.csv

Writes CSV to stdout: run, seed, attempt, search_matches (the verdicts named), skipped, passing (the attempt's
candidates that pass the validation's bar), saved_episodes, saved_seconds; then one line
per run to stderr: the sent candidate ungated and gated, and the totals saved.
"""

import argparse
import csv
import sys
from pathlib import Path

from evohum.analysis.robot import candidate_name, run_seconds
from evohum.analysis.robot_plan import Plan
from evohum.analysis.validation import choose, passes
from evohum.fileio import read_json_file


def attempts_of(run: Path) -> dict[int, list[dict]]:
    """The run's stage rows (stage.json) by attempt, each in stage order."""
    by_attempt: dict[int, list[dict]] = {}
    for done in sorted((run / "stages").glob("*/stage.json")):
        row = read_json_file(done, "stage summary")
        by_attempt.setdefault(row.get("attempt", 0), []).append(row)
    return {a: sorted(rows, key=lambda r: (r["stage"], r.get("restart", 0))) for a, rows in sorted(by_attempt.items())}


def replay_choice(plan: Plan, attempts: dict[int, list[dict]], entries: dict[str, dict],
                  skipped: set[int]) -> tuple[str, int]:
    """The candidate a run sends and the attempt it stops at, when the attempts in
    ``skipped`` contribute no candidate (the run's own rule: choose among every attempt's
    candidates so far, stop at the first choice that passes the bar). A gated run that
    would go on past the recorded attempts (they end before a choice passes, while retries
    are left) cannot be replayed: ("beyond the records", -1)."""
    pool: list[str] = []
    chosen, last = "", -1
    for a, rows in attempts.items():
        last = a
        if a in skipped:
            continue
        pool += [candidate_name(r) for r in rows if r["stage"] - 1 in plan.candidates]
        chosen = pool[choose([entries[n] for n in pool])]
        if passes(entries[chosen], plan.select_bar):
            return chosen, a
    if last < plan.retries or not chosen:  # the run went on, or every recorded attempt was skipped
        return "beyond the records", -1
    return chosen, last


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", type=Path, help="finished robot-ready run directories (records)")
    p.add_argument("--when", action="append", required=True, metavar="VERDICT=true|false",
                   help="a verdict of the search's best and its value at which the gate skips (repeat for more)")
    args = p.parse_args(argv)
    when = {}
    for item in args.when:
        name, _, value = item.partition("=")
        if value not in ("true", "false"):
            p.error(f"--when {item!r}: give VERDICT=true or VERDICT=false")
        when[name] = value == "true"
    out = csv.writer(sys.stdout, lineterminator="\n")
    out.writerow(("run", "seed", "attempt", "search_matches", "skipped", "passing", "saved_episodes", "saved_seconds"))
    for run in args.runs:
        recorded = read_json_file(run / "robot-ready.json", "robot-ready plan")
        plan = Plan.from_dict({**recorded["plan"], "retry_when": when})  # the run's plan, gated
        if plan.restarts != 1:  # a curriculum's chains: the run chooses among the chosen chain's stages only
            raise SystemExit(f"{run}: a plan with restarts is not replayed by this script")
        summary = read_json_file(run / "summary.json", "robot-ready summary")
        selection = read_json_file(run / "selection.json", "selection")
        entries = {e["stage"]: e for e in selection["candidates"]}
        # a run may hold finished stages of attempts it never reached (taken from another run, REUSE)
        attempts = {a: rows for a, rows in attempts_of(run).items() if a < summary.get("attempts", 1)}
        per_candidate = 1 + 2 * plan.select_worlds + (1 if plan.select_duty else 0)
        skipped, saved_episodes, saved_seconds = set(), 0, 0.0
        for a, rows in attempts.items():
            matches = all(rows[0]["verdicts"].get(k) == v for k, v in when.items())
            skip = matches and a < plan.retries
            names = [candidate_name(r) for r in rows if r["stage"] - 1 in plan.candidates]
            passing = [n for n in names if passes(entries[n], plan.select_bar)]
            episodes = seconds = 0
            if skip:
                skipped.add(a)
                episodes = (sum(plan.stages[r["stage"] - 1].episodes for r in rows[1:])
                            + per_candidate * len(names))
                seconds = run_seconds(rows[1:])
                saved_episodes, saved_seconds = saved_episodes + episodes, saved_seconds + seconds
            out.writerow((run.name, recorded["seed"], a, matches, skip, " ".join(passing), episodes, seconds))
        ungated = replay_choice(plan, attempts, entries, set())
        gated = replay_choice(plan, attempts, entries, skipped)
        if ungated != (selection["chosen"], summary.get("attempts", 1) - 1):
            raise SystemExit(f"{run}: the replayed choice {ungated[0]!r} at attempt {ungated[1] + 1} is not the "
                             f"recorded {selection['chosen']!r} at attempt {summary.get('attempts', 1)}")
        total = run_seconds([r for rows in attempts.values() for r in rows])
        print(f"{run.name}: sent {ungated[0]} (attempt {ungated[1] + 1}); gated: {gated[0]} (attempt "
              f"{gated[1] + 1}){'' if gated == ungated else ' CHANGED'}; skipped {len(skipped)} attempt(s), "
              f"{saved_episodes} episodes and {saved_seconds:.0f} s of {total:.0f} s saved; "
              f"sendable {summary['sendable']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
