"""Multi-seed studies: ``python -m evohum.study SPEC --out DIR``.

A study runs a grid of task x seed x named configuration variant, each cell an
ordinary run directory (GA and hill climbing together when both are asked), on all
cores, and summarises it with intervals (docs/study.md):

    DIR/study.json                     the spec the study was started with (for --resume)
    DIR/runs/<variant>/<task id>-seed<s>/  one run directory per cell (docs/guide/run-directory.md)
    DIR/study.csv                      one row per run and algorithm
    DIR/fig5-<variant>-<task id>.png   best-so-far and fall rate per generation: mean over
                                       seeds with a 95 % bootstrap band, GA and hill climbing
    DIR/summary.md, DIR/summary.json   median [IQR] best fitness, success rates with Wilson
                                       intervals, paired GA-vs-hill-climbing comparisons

``--copy-records DIR RECORDS`` and ``--restore-records RECORDS DIR``
(:mod:`evohum.analysis.study.records`): the finished runs' results (config, best,
history) kept apart from the bulky run directories, and a study directory made of them.

A killed or interrupted study continues with ``--resume DIR``: finished runs are kept,
interrupted ones resume from their last checkpointed generation, the rest start. The
outputs depend only on the runs' results, so a resumed study writes the same study.csv
(but for the wall_seconds column), summary.json and summary.md as an uninterrupted one.

The spec (TOML or JSON)::

    tasks = ["handstand"]          # names, or paths of .py task files
    algorithms = "both"            # "ga", "hillclimb" or "both"
    seeds = "0-4"                  # or [0, 1, 2, 3, 4]
    population = 20                # the budget, for both algorithms
    generations = 10
    [base.task]                    # config sections merged under every variant
    duration = 20.0
    [variants.default]             # a variant: config sections merged over the base
    [variants.iter10.physics]
    iterations = 10

The executor is a seam: :func:`execute` takes any :class:`concurrent.futures.Executor`
whose workers can import evohum; by default a local process pool of ``--jobs`` processes.
``--executor ray`` (``executor="ray"``) runs each run as a Ray task of one CPU on the
cluster at ``--ray-address``, so a grid fills a cluster (docs/guide/ray.md); the results are
the same bits as with local processes.
"""


from evohum.analysis.study.execute import (
           Interrupted,
           execute,
           run_job,
           run_job_resuming,
)
from evohum.analysis.study.plan import PlannedRun, RunJob, cell_config, plan_study
from evohum.analysis.study.report import RunResult, collect, summarise, write_outputs
from evohum.analysis.study.runner import load_study, print_plan, run_study
from evohum.analysis.study.spec import StudySpec, load_spec, parse_seeds

__all__ = ["StudySpec", "RunJob", "PlannedRun", "RunResult", "Interrupted", "load_spec", "load_study", "parse_seeds",
           "plan_study", "cell_config", "execute", "run_job", "run_job_resuming", "collect", "summarise",
           "write_outputs", "run_study", "print_plan"]
