"""Worker processes on this machine: one pool, one start-method policy, one worker set-up.

Both of evohum's local parallel loops use :class:`WorkerPool`: the episodes of a batch
(:class:`evohum.physics.Simulator`) and the runs of a study
(:func:`evohum.analysis.study.execute`). Neither knows what the other runs: a pool is
handed an initializer and functions to call, as DEAP's ``toolbox.map`` seam is.
"""

from __future__ import annotations

import concurrent.futures as cf
import concurrent.futures.process as cf_process
import multiprocessing as mp
import signal
import threading
import time
from typing import Any, Callable

import numpy as np

__all__ = ["WorkerPool", "chunk_bounds", "limit_blas_threads", "worker_setup", "start_method"]


def limit_blas_threads() -> None:
    """Run numpy's BLAS on one thread in this process. evohum's arrays are small, and an
    idle OpenBLAS pool spins beside the simulation workers: 6 % of a core in a 1-worker
    episode loop, and 2 workers scaled x1.79 with it against x1.86 without
    (docs/research/benchmark-history.md)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")


def worker_setup(*, ignore_sigint: bool = True) -> None:
    """What every evohum worker process does first, whatever it runs: BLAS on one thread,
    a thread lock for tqdm (its default multiprocessing semaphore would be left to the
    resource tracker by a stopped worker), and Ctrl-C left to the parent, which
    checkpoints and stops the pool (``ignore_sigint``; a worker that handles SIGINT
    itself installs its own handler after this). SIGTERM gets its default action back: a
    forked worker inherits the parent's handler (``evohum run`` turns SIGTERM into a
    checkpointing stop), which would print a traceback when the stopping pool
    terminates it."""
    from tqdm import tqdm

    tqdm.set_lock(threading.RLock())
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if ignore_sigint:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    limit_blas_threads()


def start_method() -> str:
    """The start method of every local pool: ``fork`` while this process has a single
    thread (no re-import of the caller's ``__main__``, so scripts without an ``if
    __name__ == "__main__"`` guard work), else ``forkserver`` (a fork of a process with
    threads copies their locks in whatever state they are), else ``spawn``."""
    methods = mp.get_all_start_methods()
    if threading.active_count() == 1 and "fork" in methods:
        return "fork"
    return "forkserver" if "forkserver" in methods else "spawn"


def _init_worker(ignore_sigint: bool, initializer: Callable | None, initargs: tuple) -> None:
    worker_setup(ignore_sigint=ignore_sigint)
    if initializer is not None:
        initializer(*initargs)


class _LockedWakeup(cf_process._ThreadWakeup):
    """The executor's wake-up pipe with a lock around its use, as Python 3.12 gave it.
    On 3.11 the interpreter's exit hook (``concurrent.futures.process._python_exit``)
    calls ``wakeup()`` without the executor's lock while the manager thread may be in
    ``close()``: the write then meets a closed descriptor (``OSError: Bad file descriptor``
    printed at exit after a SIGTERM). Under one lock a wake-up after the close sees it
    closed and does nothing."""

    _lock: threading.Lock

    def close(self) -> None:
        with self._lock:
            super().close()

    def wakeup(self) -> None:
        with self._lock:
            super().wakeup()

    def clear(self) -> None:
        with self._lock:
            super().clear()


class WorkerPool(cf.ProcessPoolExecutor):
    """A :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes started
    by :func:`start_method`, each set up by :func:`worker_setup` and then
    ``initializer(*initargs)``, that can also be stopped at once (:meth:`stop`)."""

    def __init__(self, workers: int, *, initializer: Callable | None = None, initargs: tuple = (),
                 ignore_sigint: bool = True):
        super().__init__(max_workers=workers, mp_context=mp.get_context(start_method()),
                         initializer=_init_worker, initargs=(ignore_sigint, initializer, initargs))
        wakeup = getattr(self, "_executor_manager_thread_wakeup", None)
        if wakeup is not None and not hasattr(wakeup, "_lock"):  # Python 3.11: _LockedWakeup
            # the same object (the result queue holds it too), given the lock and its methods
            wakeup._lock = threading.Lock()
            wakeup.__class__ = _LockedWakeup

    def stop(self, grace: float = 30.0) -> None:
        """Stop now: cancel the calls not started, send SIGTERM to the workers (a worker
        that handles it ends its call as at Ctrl-C), wait up to ``grace`` seconds for
        them, then SIGKILL any still alive."""
        # The one place evohum reads the executor's worker table: ProcessPoolExecutor has
        # no public way to stop its workers before Python 3.14's terminate_workers().
        processes = list((getattr(self, "_processes", None) or {}).values())
        self.shutdown(wait=False, cancel_futures=True)
        for p in processes:
            if p.is_alive():
                p.terminate()
        deadline = time.monotonic() + grace
        for p in processes:
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join()
        # Wait for the executor's manager thread too: it closes its wake-up pipe as it ends,
        # and on Python 3.11 the interpreter's exit hook can write to that pipe while it is
        # being closed (OSError: Bad file descriptor at exit after a SIGTERM). Ended before
        # we return, the thread's pipe is closed and the exit hook leaves it alone.
        manager = getattr(self, "_executor_manager_thread", None)
        if manager is not None and manager.is_alive():
            manager.join(max(1.0, deadline - time.monotonic()))


def chunk_bounds(n_items: int, workers: int) -> np.ndarray:
    """Where a batch of ``n_items`` is cut for ``workers`` workers: chunk k is items
    ``bounds[k]:bounds[k + 1]``, int ``(n_chunks + 1,)``. Guided cuts: each chunk is the
    items left over ``2 * workers`` (at least one), so the first chunks are long and
    the last ones single episodes. Long chunks keep neighbouring genomes, which share
    the longest reference prefixes, in one worker's prefix cache; the short tail lets
    the workers finish together although episodes end early at a fall (1.98 of 2 cores
    busy on hill-climbing batches, against 1.90 (1.81-1.97) with four equal chunks per worker;
    BENCHMARKS.md). The cut depends only on the two counts, never on timing."""
    if n_items < 0 or workers < 1:
        raise ValueError(f"chunk_bounds needs n_items >= 0 and workers >= 1, got {n_items} and {workers}")
    bounds = [0]
    while bounds[-1] < n_items:
        left = n_items - bounds[-1]
        bounds.append(bounds[-1] + max(1, -(-left // (2 * workers))))
    return np.array(bounds, dtype=int)


def map_chunks(pool: cf.Executor, fn: Callable, chunks: list[tuple]) -> list[Any]:
    """``[fn(*c) for c in chunks]`` on ``pool``, in order."""
    futures = [pool.submit(fn, *c) for c in chunks]
    return [f.result() for f in futures]
