"""The robot-ready run: a search in stages that ends with a behaviour judged for the robot
(docs/guide/robot-ready.md).

A robot-ready run is a short chain of runs in one directory, each stage a whole
ordinary run (``OUT/stages/<k>-<name>/``: config.json, checkpoint, best.json, ...) that
starts from the previous stage's best, or a named earlier one's (``Stage.start``, a
branch), by the GA's warm start (``run.start_from``; the first stage may run another
algorithm, such as CMA-ES), and
then the robustness report of the last stage's best, in worlds the search never scored
in. The stages change what the search is asked, never how a behaviour is judged:

- a **strength curriculum**: a stage may scale every effort (physics ``effort_scale``),
  so that the handstand is found on stronger motors first and then carried down to
  the HOAP-1's own (x1);
- a **robust refinement**: the last stage scores every genome in the nominal world and
  ``robust = K`` perturbed ones, with the task's search margins (a trunk clearance, a
  bar margin), v2's recipe that made study C's bests sendable (docs/research/robustness.md).

The last stage runs on the robot's own motors (``effort_scale`` 1) in every built-in
plan, so its best is what the report judges and what ``trajectory.csv`` sends; a plan
for stronger motors (:attr:`Plan.effort_scale`) ends on those and says so. The report uses its own
worlds (seed 0, ``[0, k]``), which the search's worlds (drawn from the stage seed and
each genome's hash, :func:`evohum.physics.perturb.robust_worlds`) never equal.

Layout of ``OUT``::

    robot-ready.json       the plan (stages, report settings), the seed, versions
    stages/1-strong/ ...   one run directory per stage
    best.json, trajectory.csv, motion.csv, torques.csv, filmstrip.png, torques.png,
    replay.html            the last stage's (or the stage the validation chose), copied
    history.csv            every stage's rows (its algorithm's), generations and evaluations continued
    stages.csv             each stage: name, effort scale, robust worlds, generations,
                           evaluations, episodes, best fitness, seconds
    fitness.png, fall_rate.png   the whole course
    robustness.json, robustness.png   the report of the best
    summary.json           what the last lines say: the verdicts and whether it is sendable
    selection.json         with ``select_worlds``: the candidates' validation shares, the one chosen

Every stage checkpoints, so ``resume`` continues where a run stopped, to the same bytes.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path
from typing import Callable, Sequence

from evohum._version import __version__
from evohum.analysis.duty import CHATTER_SHARE, RATED_TORQUE, SMOOTHING_SECONDS, above_rated, motor_duty, rated_torque
from evohum.analysis.robot_plan import (
    PLANS,
    RESTART_SEED_STRIDE,
    RETRY_SEED_STRIDE,
    STAGE_SEED_STRIDE,
    Plan,
    Stage,
    load_plan,
    plan_for,
)
from evohum.analysis.robustness import ROBUST_SURVIVAL, format_report, plot_report, primary_verdict, robustness
from evohum.analysis.validation import SELECTION, passes, select_best
from evohum.fileio import atomic_write_json, atomic_write_text, csv_text, directory_lock, read_json_file
from evohum.run.experiment import Experiment
from evohum.run.results import versions_json
from evohum.rundir import (
    BEST,
    CONFIG,
    HISTORY,
    HISTORY_FIELDS,
    TRAJECTORY,
    RunDir,
    read_config,
    read_history,
    read_history_rows,
    write_history,
)
from evohum.search.registry import GA
from evohum.tasks import Task, get_task

__all__ = ["Stage", "Plan", "PLANS", "plan_for", "RobotReadyRun", "stage_row", "candidate_name", "FORMAT", "is_robot_ready_dir", "sendable_lines",
           "load_plan", "motor_duty", "rated_torque", "held_behaviour", "RATED_TORQUE"]

FORMAT = "evohum-robot-ready-1"
PLAN_FILE = "robot-ready.json"


def is_robot_ready_dir(path: str | Path) -> bool:
    """Whether ``path`` holds a robot-ready run (its plan file)."""
    return (Path(path) / PLAN_FILE).exists()


# The files of the last stage's run directory that the robot-ready run's directory holds too.
_COPIED = (BEST, TRAJECTORY, "motion.csv", "torques.csv", "filmstrip.png", "torques.png", "replay.html")


def stage_row(k: int, stage: Stage, ga: dict, stage_seconds: float, chain: int = 0) -> dict:
    """Stage ``k``'s row of stages.csv, as its stage.json holds it (the mark of a finished
    stage): ``ga`` is the stage's algorithm's summary (evaluations, best_fitness, verdicts,
    wall_seconds), ``stage_seconds`` its wall clock (s), ``chain`` its restart."""
    return {"stage": k + 1, "name": stage.name, "restart": chain, "effort_scale": stage.effort_scale,
            "robust_worlds": stage.robust_worlds, "population": stage.population,
            "generations": stage.generations, "evaluations": ga["evaluations"],
            "best_fitness": ga["best_fitness"], "verdicts": ga["verdicts"],
            "wall_seconds": round(ga["wall_seconds"], 1), "stage_seconds": round(stage_seconds, 1)}


def candidate_name(row: dict) -> str:
    """A stage row's name as selection.json names its candidate: the stage's name, then
    ``-rK`` for a restart and ``-aK`` for a retry (``robust2-a1``)."""
    return (row["name"] + (f"-r{row['restart']}" if row.get("restart") else "")
            + (f"-a{row['attempt']}" if row.get("attempt") else ""))


def run_seconds(rows: list[dict]) -> float:
    """A robot-ready run's wall clock (s): the sum of its stages' clocks. A stage row
    written before stage clocks counted a resume's earlier seconds (evohum 0.4.0 and the
    records of 2026-12-25 and before) may hold less than its search's own clock, which
    checkpoints carry across resumes; the larger of the two is taken."""
    return round(sum(max(r["stage_seconds"], r["wall_seconds"]) for r in rows), 1)


def _check_finished_stage(where: Path, row: dict, stage: Stage, seed: int) -> None:
    """Refuse a finished stage (its stage.json) that this plan would not have run: one
    copied from another plan's run (``REUSE``) or left by an edit, whose sizes, motors,
    algorithm, stream or task options differ from ``stage``'s at ``seed``. Named by the
    first thing that differs."""
    config = read_config(where)["config"] if (where / CONFIG).exists() else None
    wanted = {"population": stage.population, "generations": stage.generations, "effort_scale": stage.effort_scale}
    found = [(key, row.get(key), value) for key, value in wanted.items() if row.get(key) != value]
    if config is not None:
        run = config.get("run", {})
        found += [(f"run.{key}", run.get(key), value) for key, value in (("seed", seed), ("algorithm", stage.algorithm))
                  if run.get(key) != value]
        task = json.loads(json.dumps(stage.task))  # as the configuration records them (lists, not tuples)
        found += [(f"task.{key}", config.get("task", {}).get(key), value) for key, value in task.items()
                  if config.get("task", {}).get(key) != value]
    if found:
        key, there, here = found[0]
        raise ValueError(f"{where}: a finished stage this plan would not have run ({key} = {there!r} there, "
                         f"{here!r} in the plan's stage {stage.name!r}); remove it to run the stage, or choose "
                         f"another --out")


class RobotReadyRun:
    """A robot-ready run of ``plan`` with ``seed`` into ``out``.

    >>> run = RobotReadyRun(plan_for("handstand"), seed=0, out="runs/handstand-robot")  # doctest: +SKIP
    >>> summary = run.run()                                                                # doctest: +SKIP
    >>> summary["sendable"]                                                                # doctest: +SKIP

    ``workers``, ``executor``, ``ray_address``: where the episodes run (no result
    depends on them).
    """

    def __init__(self, plan: Plan, *, seed: int, out: str | Path, workers: int | None = None,
                 executor: str = "local", ray_address: str | None = None):
        self.plan, self.seed, self.out = plan, int(seed), Path(out)
        self.task_cls: type[Task] = get_task(plan.task)
        self.placement = {"workers": workers, "executor": executor, "ray_address": ray_address}

    @classmethod
    def from_dir(cls, out: str | Path, **placement) -> "RobotReadyRun":
        """The robot-ready run recorded in ``out`` (to resume it)."""
        data = read_json_file(Path(out) / PLAN_FILE, "robot-ready plan")
        if data.get("format") != FORMAT:
            raise ValueError(f"{Path(out) / PLAN_FILE}: format {data.get('format')!r}, this evohum reads {FORMAT}")
        return cls(Plan.from_dict(data["plan"]), seed=data["seed"], out=out, **placement)

    def stage_dir(self, k: int, chain: int = 0, attempt: int = 0) -> Path:
        """Stage ``k``'s run directory (``chain``: its restart, ``attempt``: its retry; 0 for the first)."""
        return self.out / "stages" / (f"{k + 1}-{self.plan.stages[k].name}" + (f"-r{chain}" if chain else "")
                                      + (f"-a{attempt}" if attempt else ""))

    def _plan_json(self) -> dict:
        return {"format": FORMAT, "plan": self.plan.to_dict(), "seed": self.seed,
                "episodes_at_most": self.plan.episodes, "versions": versions_json()}

    # -- the run -------------------------------------------------------------------------
    def run(self, *, resume: bool = False, progress: bool = True,
            say: Callable[[str], None] = print) -> dict:
        """Run (or, ``resume``, continue) every stage, then the report. Returns the
        summary (also written to ``summary.json``)."""
        plan_path = self.out / PLAN_FILE
        if resume:
            recorded = read_json_file(plan_path, "robot-ready plan")
            if recorded.get("plan") != self.plan.to_dict() or recorded.get("seed") != self.seed:
                raise ValueError(f"cannot resume {self.out}: its plan or seed differs from this run's")
        elif plan_path.exists():
            raise FileExistsError(f"{self.out} already holds a robot-ready run; resume it with --resume {self.out} "
                                  "or choose another --out")
        self.out.mkdir(parents=True, exist_ok=True)
        with directory_lock(self.out, "robot-ready run"):
            if not resume:
                atomic_write_json(plan_path, self._plan_json())
            paths, every, best, skipped = [], [], None, []
            for attempt in range(1 + self.plan.retries):
                path_rows, rows = self._attempt(attempt, progress, say)
                paths.append(path_rows)
                every += rows
                if not self.plan.select_worlds:
                    best = path_rows[-1]
                    break
                if self.skips_refinements(attempt, path_rows[0]):  # no refinement ran: nothing new to choose between
                    skipped.append(attempt)
                    continue
                # the candidates of every attempt so far but the skipped ones (a skipped search is never sent)
                best, passed = self._select([r for a, p in enumerate(paths) if a not in skipped for r in p], say)
                if passed:
                    break
            # the stages that led to the best: its lineage, not its attempt's every stage (a
            # validation may send a refinement before the last, or a branch)
            lineage = set(self.plan.lineage(best["stage"] - 1))
            chosen_path = [r for r in paths[best.get("attempt", 0)] if r["stage"] - 1 in lineage]
            for r in every:
                r["chosen"] = any(r is p for p in chosen_path)
            self._write_course(chosen_path, every, best)
            return self._report(chosen_path, say, every, best, skipped)

    def _attempt(self, attempt: int, progress: bool, say) -> tuple[list[dict], list[dict]]:
        """Every stage once (attempt 0) or again with new streams (a retry): the rows of
        the stages that lead to its last stage's best, and of every stage it ran."""
        stages, last = self.plan.stages, len(self.plan.stages) - 1
        rows = [self._stage(0, stages[0], None, progress, say, attempt=attempt)]
        if self.skips_refinements(attempt, rows[0]):
            said = ", ".join(f"{k.replace('_', ' ')} {'yes' if v else 'no'}" for k, v in self.plan.retry_when.items())
            say(f"attempt {attempt + 1}: the {stages[0].name} stage's best (F = {rows[0]['best_fitness']:.3f}) has "
                f"{said}: its refinements are skipped and the stages run again (retry_when)")
            return rows, rows
        if self.plan.restarts == 1:  # one chain: every stage from its start's best (the previous one's, or a branch's)
            for k in range(1, last + 1):
                start = str(self.stage_dir(self.plan.start_of(k), attempt=attempt) / BEST)
                rows.append(self._stage(k, stages[k], start, progress, say, attempt=attempt))
            return rows, rows
        # restarts > 1 (the plan has a curriculum, and no branch): the curriculum's chains
        chains = []  # per restart: (its rows, the best.json its last stage ends with)
        for chain in range(self.plan.restarts):
            start, chain_rows = str(self.stage_dir(0, attempt=attempt) / BEST), []
            for k in self.plan.curriculum:
                chain_rows.append(self._stage(k, stages[k], start, progress, say, chain, attempt))
                start = str(self.stage_dir(k, chain, attempt) / BEST)
            chains.append((chain_rows, start))
        chosen = self._choose([c[0] for c in chains])
        path_rows = rows + chains[chosen][0]
        path_rows.append(self._stage(last, stages[last], chains[chosen][1], progress, say, attempt=attempt))
        return path_rows, rows + [r for c in chains for r in c[0]] + path_rows[len(rows) + len(chains[chosen][0]):]

    def skips_refinements(self, attempt: int, first: dict) -> bool:
        """Whether attempt ``attempt`` stops after its first stage (``first``: its row):
        when that stage's best has every verdict :attr:`Plan.retry_when` names at its value
        and a retry is left."""
        return (bool(self.plan.retry_when) and attempt < self.plan.retries
                and all(first["verdicts"].get(k) == v for k, v in self.plan.retry_when.items()))

    def _select(self, rows: list[dict], say) -> tuple[dict, bool]:
        """The row of the candidate stage whose best the validation worlds choose
        (:func:`~evohum.analysis.validation.select_best`, recorded in selection.json),
        and whether it passes the validation's bar (:func:`~evohum.analysis.validation.passes`)."""
        rows = [r for r in rows if r["stage"] - 1 in self.plan.candidates]
        names = [candidate_name(r) for r in rows]
        selection = select_best({n: (self.stage_dir(r["stage"] - 1, r.get("restart", 0), r.get("attempt", 0)) / BEST,
                                     self.plan.stages[r["stage"] - 1].algorithm) for n, r in zip(names, rows)},
                                worlds=self.plan.select_worlds, seed=self.seed, record=self.out / SELECTION,
                                workers=self.placement["workers"], say=say,
                                duty=({"hold_seconds": self.duty_hold_seconds, "effort_scale": self.plan.effort_scale}
                                      if self.plan.select_duty else None))
        i = names.index(selection["chosen"])
        return rows[i], passes(selection["candidates"][i], self.plan.select_bar)

    def _choose(self, chains: list[list[dict]]) -> int:
        """The restart the last stage continues: the one whose curriculum ends with the
        task's first verdict held, then with the highest fitness (ties: the first)."""
        primary = primary_verdict({"task": self.plan.task})
        keys = [(bool(c[-1]["verdicts"].get(primary, False)), c[-1]["best_fitness"], -i) for i, c in enumerate(chains)]
        return max(range(len(chains)), key=lambda i: keys[i])

    def _stage(self, k: int, stage: Stage, start: str | None, progress: bool, say, chain: int = 0,
               attempt: int = 0) -> dict:
        """Run stage ``k`` of restart ``chain`` of retry ``attempt`` (or take its finished
        result); its row of stages.csv."""
        where = self.stage_dir(k, chain, attempt)
        done = where / "stage.json"
        seed = self.seed + STAGE_SEED_STRIDE * k + RESTART_SEED_STRIDE * chain + RETRY_SEED_STRIDE * attempt
        if done.exists():
            row = read_json_file(done, "stage summary")
            _check_finished_stage(where, row, stage, seed)
            return row
        say(f"stage {k + 1}/{len(self.plan.stages)} {stage.name}" + (f" (restart {chain + 1})" if chain else "")
            + (f" (retry {attempt})" if attempt else "")
            + f": efforts x{stage.effort_scale:g}, "
            f"{stage.population} x {stage.generations + 1} genomes"
            + (f", each in {1 + stage.robust_worlds} worlds" if stage.robust_worlds else "")
            + ("" if start is None else ", from the previous stage's best" if not stage.start
               else f", from stage {stage.start}'s best"))
        if start is not None and (where / "checkpoint.json").exists():
            # a stage under way keeps the start path it began with (its configuration's hash is
            # checked on resume), so the run resumes from another spelling or place of its folder;
            # the start genome itself is recorded in the stage's config.json
            start = read_config(where)["config"]["run"].get("start_from", start)
        # only the last stage's figures (or a candidate's, when the validation chooses) can be the run directory's
        figures = k == len(self.plan.stages) - 1 or (self.plan.select_worlds > 0 and k in self.plan.candidates)
        # a stage starts from the best of the algorithm of the stage it starts from (a branch's too)
        config = stage.config(seed, start, self.plan.stages[self.plan.start_of(k)].algorithm if k else GA)
        exp = Experiment(self.task_cls, config, out=where, figures=figures, **self.placement)
        t0 = time.perf_counter()
        summary = exp.run(resume=exp.checkpoint_path.exists(), progress=progress)
        # a resumed stage's clock counts the seconds it ran before the interruption too
        row = stage_row(k, stage, summary["algorithms"][stage.algorithm],
                        time.perf_counter() - t0 + exp.resumed_seconds, chain)
        if attempt:  # left out of the first attempt's rows, so runs without retries read as before
            row["attempt"] = attempt
        atomic_write_json(done, row)
        return row

    def _write_course(self, rows: list[dict], every: list[dict], best: dict) -> None:
        """history.csv (the stages that led to the best, continued), stages.csv (every
        stage, restarts too, marked whether it led to the best), fitness.png,
        fall_rate.png and the files of the best's stage (``best``: its row) copied into the run directory."""
        from evohum.viz import plots

        history, generation, evaluations = [], 0, 0
        for row in rows:
            stage = RunDir(self.stage_dir(row["stage"] - 1, row.get("restart", 0), row.get("attempt", 0)))
            algorithm = self.plan.stages[row["stage"] - 1].algorithm
            stage_rows = [r for r in read_history_rows(stage.history) if r["algorithm"] == algorithm]
            for r in stage_rows:
                history.append([algorithm, generation + int(r["generation"]), evaluations + int(r["evaluations"]),
                                *(r[c] for c in HISTORY_FIELDS[3:])])
            if stage_rows:
                generation += int(stage_rows[-1]["generation"]) + 1
                evaluations += int(stage_rows[-1]["evaluations"])
        write_history(self.out / HISTORY, HISTORY_FIELDS, history)
        columns = ["stage", "name", "effort_scale", "robust_worlds", "population", "generations", "evaluations",
                   "best_fitness", "wall_seconds"] + (["restart", "chosen"] if self.plan.restarts > 1 else [])
        if self.plan.retries:
            columns += [c for c in ("attempt", "chosen") if c not in columns]
            every = [{"attempt": 0, **r} for r in every]
        atomic_write_text(self.out / "stages.csv", csv_text(columns, every, ignore_extra=True))
        last = self.stage_dir(best["stage"] - 1, best.get("restart", 0), best.get("attempt", 0))
        if not (last / TRAJECTORY).exists() or not (last / "torques.csv").exists():
            self._replay_stage(last, self.plan.stages[best["stage"] - 1].algorithm)
        for name in _COPIED:
            if (last / name).exists():
                shutil.copyfile(last / name, self.out / name)
        course = read_history(self.out / HISTORY)
        title = f"{self.plan.task}, robot-ready ({' -> '.join(s.name for s in self.plan.stages)})"
        plots.plot_fitness(course, self.out / "fitness.png", title)
        plots.plot_fall_rate(course, self.out / "fall_rate.png", title)

    @staticmethod
    def _replay_stage(stage: Path, algorithm: str) -> None:
        """Write a finished stage's motion files and figures from its best.json: a stage
        taken from a study's records (``REUSE``) keeps its best and not its trajectory or
        torques, which the run directory and the motors' duty need. The replay must give
        the stored fitness bit for bit (:func:`evohum.run.replay.replay` checks)."""
        from evohum.run.replay import replay

        motion_hz = read_config(stage)["config"]["run"].get("motion_hz", 100.0)
        replay(stage / BEST, stage, algorithms=[algorithm], html=stage / "replay.html", motion_hz=motion_hz,
               progress=False)

    def motors_over_rated(self) -> dict[str, dict]:
        """The joints whose RMS torque over the final hold is above their probable rated
        torque (:func:`motor_duty`), from the best's torques.csv (empty without one)."""
        from evohum.physics.model import load_model
        from evohum.physics.torques import read_torques_csv

        path = self.out / "torques.csv"
        if not path.exists():
            return {}
        return above_rated(motor_duty(read_torques_csv(path, load_model().effort), self.duty_hold_seconds,
                                      self.plan.effort_scale))

    @property
    def duty_hold_seconds(self) -> float:
        """The seconds at an episode's end the motors' duty is measured over: the task's
        final hold (a task without a hold: its last second)."""
        options = self.task_cls.Options.from_dict(self.plan.stages[-1].task)
        return float(getattr(options, "hold_seconds", 0.0)) or 1.0

    def _report(self, rows: list[dict], say, every: list[dict] | None = None, best: dict | None = None,
                skipped: Sequence[int] = ()) -> dict:
        """The robustness report of the best (robustness.json, robustness.png) and the
        summary the run ends with."""
        best = best or rows[-1]
        algorithm = self.plan.stages[best["stage"] - 1].algorithm
        report_path = self.out / "robustness.json"
        settings = {"worlds": self.plan.report_worlds, "seed": self.plan.report_seed}
        report = read_json_file(report_path, "robustness report") if report_path.exists() else None
        if report is None or any(report.get(k) != v for k, v in settings.items()):
            say(f"robustness report: the best in {self.plan.report_worlds} perturbed worlds "
                f"(seed {self.plan.report_seed}, never scored by the search) and in the other engine")
            report = robustness(self.out / BEST, worlds=self.plan.report_worlds, seed=self.plan.report_seed,
                                algorithms=[algorithm],
                                workers=self.placement["workers"])
            atomic_write_json(report_path, report)
        plot_report(report, self.out / "robustness.png")
        entry = report["algorithms"][algorithm]
        summary = {
            "task": self.plan.task, "out": str(self.out), "seed": self.seed, "evohum": __version__,
            "stages": every or rows, "best_fitness": best["best_fitness"], "verdicts": best["verdicts"],
            "report": {"worlds": report["worlds"], "seed": report["seed"],
                       "success_rates": entry["success_rates"], "survival_rate": entry["survival_rate"],
                       "other_engine": _other_summary(entry.get("other_engine")),
                       "torque_feasible": entry["nominal"].get("torque_feasible"),
                       **({"other_engine_worlds": entry["other_engine_worlds"]} if "other_engine_worlds" in entry
                          else {})},
            # the search scored in the other engine: sendable is counted on its held-out worlds too
            "sendable": bool(entry["sendable_held_out"] if report.get("other_engine_seen_by_search")
                             else entry["sendable"]),
            "when_missing": self.plan.when_missing,
            "effort_scale": self.plan.effort_scale,
            "motors_over_rated": self.motors_over_rated(),
            "wall_seconds": run_seconds(every or rows),
        }
        if self.plan.select_worlds:
            summary["selection"] = read_json_file(self.out / SELECTION, "selection")
            if self.plan.select_duty:
                summary["select_duty"] = True
        if self.plan.retries:
            summary["attempts"] = 1 + max(r.get("attempt", 0) for r in (every or rows))
            summary["select_bar"] = self.plan.select_bar
        if self.plan.retry_when:  # the attempts whose refinements were skipped (0: the first)
            summary["skipped_attempts"] = list(skipped)
        atomic_write_json(self.out / "summary.json", summary)
        say(format_report(report))
        return summary


def _other_summary(other: dict | None) -> dict | None:
    if other is None:
        return None
    return {k: v for k, v in other.items() if not isinstance(v, (list, dict))}


def held_behaviour(summary: dict) -> tuple[str, float, bool | None]:
    """A robot-ready summary's behaviour (the task's first verdict), the share of the
    report's worlds it held in, and whether it held in the other engine (None: not
    replayed), as :func:`evohum.analysis.robustness.sendable` reads them."""
    primary, report = primary_verdict(summary), summary["report"]
    other = report.get("other_engine") or {}
    return (primary, report["success_rates"].get(primary, report["survival_rate"]),
            other.get(primary, other.get("survived")))


def sendable_lines(summary: dict) -> list[str]:
    """The last lines of a robot-ready run: what it found and whether it can be sent."""
    report = summary["report"]
    primary, rate, in_other = held_behaviour(summary)
    other = report["other_engine"] or {}
    lines = [f"{summary['task']} robot-ready run finished: {summary['out']} ({summary['wall_seconds']:.0f} s)",
             f"  best fitness {summary['best_fitness']:.3f}; "
             + "; ".join(f"{k.replace('_', ' ')}: {'yes' if v else 'no'}" for k, v in summary["verdicts"].items()),
             f"  {primary} in {100 * rate:.0f} % of {report['worlds']} perturbed worlds the search never saw; "
             f"in {other.get('engine', 'the other engine')}: "
             + ("not replayed" if in_other is None else "yes" if in_other else "no")
             + f"; within the motors' efforts: {'yes' if report['torque_feasible'] else 'no'}"]
    held_out = report.get("other_engine_worlds")
    if held_out is not None:  # the search saw the other engine's nominal world
        lines.append(f"  the search scored in {other.get('engine')}'s nominal world: there, {primary} in "
                     f"{100 * held_out['success_rate']:.0f} % of the same perturbed worlds")
    selection = summary.get("selection")
    if selection:
        shares = next(c["shares"] for c in selection["candidates"] if c["stage"] == selection["chosen"])
        lines.append(f"  the best is stage {selection['chosen']}'s, chosen among "
                     f"{', '.join(c['stage'] for c in selection['candidates'])} in {selection['worlds']} validation "
                     "worlds: " + ", ".join(f"{e} {100 * v:.0f} %" for e, v in shares.items())
                     + (f" (after {summary['attempts']} attempts: the stages ran again while the choice held in "
                        f"under {100 * summary.get('select_bar', ROBUST_SURVIVAL):.0f} % of them"
                        + (" or held a motor above its rated torque" if summary.get("select_duty") else "")
                        + (f"; {len(summary['skipped_attempts'])} of the attempts skipped their refinements, "
                           "their searches' bests having the verdicts of the plan's retry_when"
                           if summary.get("skipped_attempts") else "")
                        + ")" if summary.get("attempts", 1) > 1 else ""))
    held = bool(summary["verdicts"].get(primary, True))
    for joint, d in (summary.get("motors_over_rated") or {}).items() if held else ():  # a pose worth holding
        lines.append(f"  motor duty: {joint.replace('_', ' ')} holds at {d['rms_hold_nm']:.2f} N·m RMS over the final "
                     f"hold, above its probable rated torque {d['rated_nm']:.2f} N·m: check the servo's continuous "
                     "rating before sending")
        if d.get("sign_flips_hold", 0.0) > CHATTER_SHARE:  # the RMS is mostly the one-step servo's chatter
            lines.append(f"    its torque changes sign in {100 * d['sign_flips_hold']:.0f} % of the hold's steps (the "
                         f"one-step servo's chatter): its steady load is nearer {d['rms_hold_smoothed_nm']:.2f} N·m RMS "
                         f"({1000 * SMOOTHING_SECONDS:g} ms means), and a pose that needs the switching may not hold on a "
                         "geared servo")
    scale = float(summary.get("effort_scale", 1.0))
    if scale != 1.0:
        lines.append(f"  motors: every effort x{scale:g} the HOAP-1's (shoulders {3 * scale:g} N·m): the verdicts "
                     "below are for a robot with motors that strong, not for the HOAP-1")
    if summary["sendable"]:
        lines.append(f"  SENDABLE{'' if scale == 1.0 else f' on motors x{scale:g}'}: {summary['out']}/trajectory.csv "
                     "is the joint trajectory to send (docs/guide/robot.md)")
    else:
        why = []
        if not summary["verdicts"].get(primary, True):
            why.append(f"the best is no {primary}")
        if rate < 0.9:
            why.append(f"it holds in {100 * rate:.0f} % of the worlds (needs 90 %)")
        if in_other is False:
            why.append(f"it fails in {other.get('engine')}")
        elif held_out is not None and held_out["success_rate"] < 0.9:
            why.append(f"it holds in {100 * held_out['success_rate']:.0f} % of the worlds in {other.get('engine')} "
                       "(needs 90 %)")
        if not report["torque_feasible"]:
            why.append("it asks a joint for more than its effort")
        lines.append("  NOT SENDABLE: " + ("; ".join(why) or "see robustness.json"))
        if summary.get("when_missing") and not summary["verdicts"].get(primary, True):
            lines.append("  " + summary["when_missing"])
    return lines
