"""Running a study's planned runs: the executor seam (a local pool, Ray, or this
process), interrupts, failures."""


import concurrent.futures as cf
import dataclasses
import os
import signal
import time
from pathlib import Path
from typing import Callable

from evohum.analysis.study.plan import PlannedRun, RunJob
from evohum.parallel import ClusterError, WorkerPool, check_executor, worker_setup

# ---------------------------------------------------------------------------------------
# Running: the executor seam


_MODEL = None
_IN_POOL = False
_IN_RUN = False


def _worker_init() -> None:
    """A pool worker (after :func:`evohum.parallel.worker_setup`): Ctrl-C (SIGINT from the
    terminal) or SIGTERM from the study ends the current run as an interrupt (its last
    generation is checkpointed), then the worker."""
    global _IN_POOL
    _IN_POOL = True
    signal.signal(signal.SIGINT, _worker_stop)
    signal.signal(signal.SIGTERM, _worker_stop)


def _worker_stop(signum, frame) -> None:
    if not _IN_RUN:
        raise SystemExit(130)  # idle, waiting for work: leave the pool
    raise KeyboardInterrupt


def run_job(job: RunJob, lock_wait_seconds: float = 0.5) -> dict:
    """Make or continue one run directory (in this process, one simulation worker).
    ``lock_wait_seconds``: how long another process's lock on it is waited for."""
    global _MODEL, _IN_RUN
    from evohum.physics.model import load_model

    _IN_RUN = True
    try:
        if _MODEL is None:
            _MODEL = load_model()
        t0 = time.perf_counter()
        job.experiment(_MODEL).run(resume=job.resume, progress=False, lock_wait_seconds=lock_wait_seconds)
        return {"out": job.out, "seconds": time.perf_counter() - t0}
    except KeyboardInterrupt:
        if _IN_POOL:  # leave the pool: it must not go on to the next run
            os._exit(130)
        raise
    finally:
        _IN_RUN = False


_TASK_READY = False
#: s: how long a Ray task's rerun waits for the run directory's lock (see run_job_resuming).
RERUN_LOCK_WAIT_SECONDS = 180.0


def run_job_resuming(job: RunJob) -> dict:
    """:func:`run_job` in a Ray task. Ray reruns a task whose worker died; the run
    directory then holds the checkpoint that earlier attempt left (a run planned as new
    had none), so the rerun resumes from it instead of refusing the directory."""
    global _TASK_READY
    if not _TASK_READY:  # once per Ray worker process, as a local pool's set-up
        worker_setup(ignore_sigint=False)
        _TASK_READY = True
    if not job.resume and (Path(job.out) / "checkpoint.json").exists():
        job = dataclasses.replace(job, resume=True)
    # On a network file system the dead worker's lock lives until its lease expires
    # (about 90 s on NFSv4): wait for it rather than fail the rerun.
    return run_job(job, lock_wait_seconds=RERUN_LOCK_WAIT_SECONDS)


def local_executor(jobs: int) -> WorkerPool:
    """A local pool of ``jobs`` study workers (:class:`evohum.parallel.WorkerPool`)."""
    return WorkerPool(jobs, initializer=_worker_init, ignore_sigint=False)


class Interrupted(Exception):
    """The study was interrupted (Ctrl-C, SIGTERM); finished runs are kept."""


def execute(runs: list[PlannedRun], *, jobs: int, progress: bool = True, executor: cf.Executor | str | None = None,
            on_finished: Callable[[PlannedRun], None] | None = None, total: int | None = None,
            worker: Callable[[RunJob], dict] = run_job, ray_address: str | None = None) -> dict[str, str]:
    """Run (or resume) ``runs``, the longest-expected first, ``jobs`` at a time.

    ``executor``: any :class:`concurrent.futures.Executor` whose workers can import evohum
    and reach the study directory (a distributed engine's, for instance); by default
    (None or ``"local"``) a local process pool of ``jobs`` workers, or this process when
    ``jobs == 1``; ``"ray"``: every run a Ray task of one CPU on the cluster at
    ``ray_address`` (:class:`evohum.parallel.ray.RayRuns`; ``jobs`` is not used, the
    cluster's CPUs are), a task rerun after its worker died resuming its run. Returns
    {run directory (relative): error text} for runs that failed; raises
    :class:`Interrupted` at Ctrl-C or SIGTERM after stopping the workers.

    One function because its callbacks share one call's progress bar, failure table and pool."""
    from tqdm import tqdm

    own_ray = False
    if isinstance(executor, str):
        if check_executor(executor) == "ray":
            from evohum.parallel.ray import RayRuns

            executor, own_ray = RayRuns(ray_address), True
            if worker is run_job:
                worker = run_job_resuming
        else:
            executor = None
    if ray_address is not None and not own_ray:
        raise ValueError(f"a Ray address ({ray_address}) is for executor='ray'")

    todo = sorted((r for r in runs if r.status != "finished"), key=lambda r: -r.remaining_cost)
    total = len(runs) if total is None else total
    bar = tqdm(total=total, initial=total - len(todo), unit="run", desc="study", dynamic_ncols=True,
               disable=not progress)
    failures: dict[str, str] = {}

    def finished(run: PlannedRun, error: BaseException | None) -> None:
        if isinstance(error, ClusterError):  # the cluster went away: no run can go on
            raise error
        if error is None:
            run.status = "finished"
            if on_finished is not None:
                on_finished(run)
        else:
            failures[run.rel_dir] = f"{type(error).__name__}: {error}"
            bar.write(f"failed: {run.rel_dir}: {failures[run.rel_dir]}")
        bar.update(1)
        bar.set_postfix_str(f"last {run.rel_dir.removeprefix('runs/')}" + (f", {len(failures)} failed" if failures else ""))

    def job_of(run: PlannedRun) -> RunJob:
        return dataclasses.replace(run.job, resume=run.status == "interrupted")

    try:
        if not todo:
            return failures
        if executor is None and jobs == 1:
            for run in todo:
                try:
                    worker(job_of(run))
                except Exception as e:  # noqa: BLE001 - a failed run is reported, the others go on
                    finished(run, e)
                else:
                    finished(run, None)
            return failures
        own = executor is None
        pool = local_executor(max(1, min(jobs, len(todo)))) if own else executor
        futures: dict[cf.Future, PlannedRun] = {}
        try:
            for run in todo:
                futures[pool.submit(worker, job_of(run))] = run
            for fut in cf.as_completed(futures):
                finished(futures[fut], fut.exception())
        except BaseException as e:
            if own:
                pool.stop(grace=30.0)
            elif not isinstance(e, ClusterError):  # (nothing to cancel on a lost cluster)
                for fut in futures:
                    fut.cancel()
            raise
        if own or own_ray:
            pool.shutdown(wait=True)
        return failures
    except KeyboardInterrupt:
        raise Interrupted() from None
    finally:
        bar.close()
