"""``evohum run`` (``python -m evohum.experiment``): evolve a behaviour with the GA, next-ascent
hill climbing, CMA-ES or MAP-Elites (any registered search algorithm, or the paper's pair) into
a run directory (docs/guide/run-directory.md, docs/guide/search.md)."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from evohum.analysis.robot import PLANS, RobotReadyRun, is_robot_ready_dir, load_plan, plan_for, sendable_lines
from evohum.cli.common import add_executor_arguments, read_json_file, write_failure_line
from evohum.fileio import DirectoryBusy
from evohum.parallel import ExecutorUnavailable, WorkerError, limit_blas_threads
from evohum.physics.engines import EngineUnavailable
from evohum.run.experiment import Experiment, saved_run
from evohum.search.registry import (DEFAULT_RUN, GA, PAIR_NAME, PAPER_PAIR, algorithm_choices, get_algorithm,
                                    run_algorithms)
from evohum.tasks import get_task, load_task_file, parse_task_id, task_ids, task_names


def _paper_budget() -> int:
    """Evaluations of the paper's run at its default sizes: each algorithm of the pair's budget."""
    return sum(get_algorithm(name).budget(get_algorithm(name).Options()) for name in PAPER_PAIR)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m evohum.experiment",
        description="Evolve a HOAP-1 behaviour. handstand, limbo and kick by name run the robot-ready run "
                    "(--preset robot): stages that end on the HOAP-1's own motors with a behaviour that survives "
                    "perturbed worlds and the other engine, and say whether it is sendable. --preset paper, a task "
                    "version, --algorithm or --config run one search: the paper's GA and/or next-ascent hill "
                    "climbing, or CMA-ES or MAP-Elites at the same budget, whose "
                    "defaults are the paper's Table 3 (population 100, 50 generations, 30 genes, "
                    "roulette wheel, p_mut 0.1, p_c 0.9, 0.27 rad/s).",
        epilog="Examples:\n"
               "  python -m evohum.experiment handstand                 # the robot-ready run, HOAP-1's motors\n"
               "  python -m evohum.experiment handstand --preset paper --out runs/handstand   # the paper's GA and HC\n"
               "  python -m evohum.experiment limbo --algorithm ga --generations 10 --seed 3\n"
               "  python -m evohum.experiment handstand --algorithm cmaes --seed 100\n"
               "  python -m evohum.experiment --resume runs/handstand\n"
               "  python -m evohum.experiment handstand-v1 --seed 0      # the paper's literal reading\n"
               "  python -m evohum.experiment examples/tasks/reach_up.py --population 20\n"
               "  python -m evohum.experiment handstand --executor ray --ray-address auto   # on a Ray cluster\n"
               "What a robot-ready run costs (a fallen episode ends early; a genome seen before costs nothing):\n"
               + "".join(f"  {name}: at most {plan.episodes:,} episodes ({len(plan.stages)} stages)\n"
                         for name, plan in PLANS.items())
               + f"  --preset paper: at most {_paper_budget():,} episodes "
                 f"({' and '.join(PAPER_PAIR)} at Table 3's sizes)\n"
               "Config files are JSON with the sections task, ga, hillclimb, cmaes, mapelites, physics and run; "
               "see docs/guide/configuration.md.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("task", nargs="?", help=f"task to evolve: {', '.join(task_names())} (the newest version), "
                                           f"or one of {', '.join(task_ids())}, or a .py file defining TASK")
    p.add_argument("--preset", choices=("paper", "robot"), default=None,
                   help="robot: the robot-ready run of handstand, limbo or kick (stages: a search, a strength "
                        "curriculum, a robust refinement on the HOAP-1's own motors, or on the motors a --plan names, "
                        "then the robustness report of the best and whether it is sendable; "
                        "docs/guide/robot-ready.md); "
                        "paper: one run of the paper's search on the nominal world. Default: robot for handstand, "
                        "limbo and kick by name; paper for a task version (handstand-v1), a task file, or a run "
                        "given --algorithm or --config")
    p.add_argument("--plan", metavar="FILE", help="a robot-ready run with the stages of a TOML or JSON plan file "
                                                 "instead of the task's built-in plan (docs/guide/robot-ready.md)")
    p.add_argument("--algorithm", choices=algorithm_choices(),
                   help=f"search algorithm ({PAIR_NAME}: {' and '.join(PAPER_PAIR)}, the paper's pair; "
                        f"default: {DEFAULT_RUN}; docs/guide/search.md)")
    p.add_argument("--population", type=int, help="population size; hill climbing: evaluations per block (default 100)")
    p.add_argument("--generations", type=int, help="generations after the initial one (default 50)")
    p.add_argument("--seed", type=int, help="random seed of the run (default 0)")
    p.add_argument("--workers", type=int, default=None,
                   help="simulation processes (default: all cores; with --executor ray: Ray workers, default the "
                        "cluster's CPUs); results do not depend on it")
    add_executor_arguments(p, "episodes")
    p.add_argument("--out", help="run directory (default: runs/<task>-robot-seed<seed> for the robot-ready run, "
                                  "runs/<task>-<algorithm>-seed<seed> otherwise)")
    p.add_argument("--config", metavar="FILE", help="JSON configuration file")
    p.add_argument("--resume", metavar="DIR", help="continue the interrupted run in DIR")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def print_summary(summary: dict) -> None:
    print(f"\n{summary['task']} finished: {summary['out']}")
    for name, s in summary["algorithms"].items():
        state = ["fell" if s["fell"] else "stable"]
        verdicts = dict(s.get("verdicts", {}))
        jumped = verdicts.pop("jumped", None)
        state += [f"{v.replace('_', ' ')}: {'yes' if ok else 'no'}" for v, ok in verdicts.items()]
        if jumped is not None:  # the high-gain servos' unbounded torques threw it into the air
            state.append(f"jumped: {jumped:.2f} s in the air, so no success")
        print(f"  {name:<10} best fitness {s['best_fitness']:.3f} ({'; '.join(state)}), {s['evaluations']} evaluations, "
              f"{s['wall_seconds']} s")
    print("  wrote: " + ", ".join(summary["files"]))


def _robot_ready(args, out: Path, placement: dict) -> int:
    """``--preset robot`` (or ``--resume`` of such a run): the robot-ready run. Returns the
    exit code: 0 when its best is sendable, 3 when it finished with a best that is not, 4
    when it is sendable on motors stronger than the HOAP-1's (a plan's ``effort_scale``)."""
    if args.resume:
        if args.population or args.generations or args.seed is not None:
            raise ValueError(f"cannot resume {args.resume} with other sizes or seed: a resumed run keeps its plan")
        run = RobotReadyRun.from_dir(args.resume, **placement)
    else:
        if not args.task:
            raise ValueError("a task is required (or --resume DIR)")
        if args.algorithm not in (None, GA) or args.config:
            raise ValueError("--preset robot runs the stages of its plan, each with its own algorithm: leave out "
                             "--algorithm and --config "
                             "(docs/guide/robot-ready.md; --preset paper for the paper's runs)")
        plan = (load_plan(args.plan) if args.plan else plan_for(args.task)).scaled(args.population, args.generations)
        if args.plan and args.task not in (plan.task, parse_task_id(plan.task)[0]):
            raise ValueError(f"the plan {args.plan} is for {plan.task}, not {args.task!r}")
        seed = 0 if args.seed is None else args.seed
        run = RobotReadyRun(plan, seed=seed, out=out, **placement)
        print(f"{plan.task} robot-ready run into {out}: {len(plan.stages)} stages, at most {plan.episodes:,} episodes "
              f"(--preset paper for the paper's search; docs/guide/robot-ready.md)")
    summary = run.run(resume=bool(args.resume), progress=not args.no_progress)
    print()
    for line in sendable_lines(summary):
        print(line)
    if not summary["sendable"]:
        return 3
    return 0 if float(summary.get("effort_scale", 1.0)) == 1.0 else 4


def resolved_preset(args) -> str:
    """The preset a command line asks for: ``--preset`` when given; otherwise the robot-ready
    run for a task that has a built-in plan, named as such (``handstand``, not
    ``handstand-v3``), with neither ``--algorithm`` nor ``--config``, or any run given a
    ``--plan``; else the paper's run."""
    if args.preset:
        return args.preset
    if args.plan:
        return "robot"
    if args.task in PLANS and args.algorithm is None and not args.config:
        return "robot"
    return "paper"


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if not args.resume:
        args.preset = resolved_preset(args)
    limit_blas_threads()
    placement = {"workers": args.workers, "executor": args.executor, "ray_address": args.ray_address}
    overrides = {"population": args.population, "generations": args.generations, "seed": args.seed,
                 "algorithm": args.algorithm}

    def on_term(signum, frame):  # a killed run checkpoints like an interrupted one
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    try:
        if args.plan and args.preset != "robot":
            raise ValueError("--plan gives the stages of a robot-ready run: use it with --preset robot")
        if (args.resume and is_robot_ready_dir(args.resume)) or (not args.resume and args.preset == "robot"):
            out = Path(args.resume or args.out or f"runs/{args.task}-robot-seed{args.seed or 0}")
            return _robot_ready(args, out, placement)
        if args.resume:
            out = Path(args.resume)
            try:
                saved, task_cls = saved_run(out)
            except FileNotFoundError as e:
                raise FileNotFoundError(f"cannot resume: {e}") from e
            except ValueError as e:
                raise ValueError(f"cannot resume: {e}") from e
            if args.task and args.task not in (saved["task"], parse_task_id(saved["task"])[0], saved.get("task_file")):
                raise ValueError(f"cannot resume {out} as {args.task!r}: it is a {saved['task']} run")
            first = run_algorithms(saved["config"]["run"].get("algorithm", DEFAULT_RUN))[0]
            for name, value in overrides.items():
                section = "run" if name in ("seed", "algorithm") else first
                if value is not None and saved["config"][section][name] != value:
                    raise ValueError(f"cannot resume {out} with --{name} {value}: the run was made with "
                                     f"{saved['config'][section][name]!r} (a resumed run keeps its configuration)")
            exp = Experiment(task_cls, saved["config"], out=out, task_file=saved.get("task_file"), **placement)
            summary = exp.run(resume=True, progress=not args.no_progress)
        else:
            if not args.task:
                _parser().error("a task is required (or --resume DIR)")
            task_file = args.task if args.task.endswith(".py") else None
            task_cls = load_task_file(task_file) if task_file else get_task(args.task)
            config = read_json_file(args.config) if args.config else {}
            algorithm = args.algorithm or config.get("run", {}).get("algorithm", DEFAULT_RUN)
            seed = args.seed if args.seed is not None else config.get("run", {}).get("seed", 0)
            out = Path(args.out or f"runs/{task_cls.name}-{algorithm}-seed{seed}")
            exp = Experiment(task_cls, config, out=out, task_file=task_file, **placement, **overrides)
            summary = exp.run(progress=not args.no_progress)
    except KeyboardInterrupt:
        where = args.resume or (str(out) if "out" in locals() else "the run directory")
        print(f"\ninterrupted: the last completed generation is checkpointed; continue with\n"
              f"  python -m evohum.experiment --resume {where}", file=sys.stderr)
        return 130
    except WorkerError as e:  # workers kept dying or the cluster went away: the checkpoint holds the last generation
        where = args.resume or (str(out) if "out" in locals() else None)
        hint = ""
        if where is not None and (Path(where) / "checkpoint.json").exists():
            hint = f"\n  continue with: python -m evohum.experiment --resume {where}"
        print(f"error: {e}{hint}", file=sys.stderr)
        return 1
    except DirectoryBusy as e:
        where = args.resume or (str(out) if "out" in locals() else "DIR")
        print(f"error: {e}; then continue with: python -m evohum.experiment --resume {where}", file=sys.stderr)
        return 2
    except (ValueError, FileNotFoundError, FileExistsError, TypeError, EngineUnavailable, ExecutorUnavailable) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # a full disk or a read-only directory: the checkpoint holds the last generation
        line = write_failure_line(e, args.resume or (str(out) if "out" in locals() else None))
        if line is None:
            raise
        print(line, file=sys.stderr)
        return 1
    print_summary(summary)
    return 0
