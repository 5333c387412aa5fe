"""Ray as the distributed engine: episodes on Ray actors, study runs as Ray tasks.

The optional extra ``evohum[ray]`` (``pip install 'evohum[ray]'``); docs/guide/ray.md says how
to run on a cluster. Two pieces, both chosen with ``--executor ray``:

* :class:`RayActorPool`, behind ``Simulator(executor="ray")``: a pool of Ray actors,
  each holding one object built by the caller's initializer (the physics' engine, built
  from the pickled model and its hash checked, as a local worker does). The caller cuts
  a batch into the same chunks as a local pool's; each chunk goes to an idle actor and
  the results come back in chunk order, so a result is the same bits as a local one
  whatever the number of actors and the order results arrive in. An actor that dies
  mid-chunk (its process killed, its node lost) is replaced and its chunk rerun
  elsewhere: a chunk depends only on its inputs, so the rerun gives the same bits. A
  cluster that goes away raises :class:`~evohum.parallel.ClusterError`.
* :class:`RayRuns`, behind ``python -m evohum.study --executor ray``: a
  :class:`concurrent.futures.Executor` running each call as a Ray task of one CPU, so
  the runs of a study's grid fill a cluster.

Ray's workers must import the same evohum (and ODE build) as the driver and, for a
study, reach its directory (a shared file system).
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import socket
import threading
import time
from collections import deque
from typing import Any, Callable, Sequence

from evohum.parallel.errors import ClusterError, ExecutorUnavailable
from evohum.parallel.local import worker_setup

__all__ = ["import_ray", "connect", "RayActorPool", "RayRuns", "INSTALL_HINT"]

INSTALL_HINT = "pip install 'evohum[ray]'"
#: Seconds without a result after which the driver checks that the cluster's head still answers.
PROBE_SECONDS = 1.0
#: How often one chunk may lose its actor before the batch is given up.
MAX_CHUNK_ATTEMPTS = 4
#: Seconds to wait for actors to start (a cluster may have to place or start them).
START_TIMEOUT = 120.0


def import_ray():
    """The ``ray`` module, or :class:`~evohum.parallel.ExecutorUnavailable` saying how to install it."""
    try:
        import ray
    except ImportError as e:
        raise ExecutorUnavailable(f"the ray executor needs Ray, which is not installed here: {INSTALL_HINT}") from e
    return ray


def connect(address: str | None = None) -> bool:
    """Connect this process to Ray, once: ``address`` ``"auto"`` (the cluster ``ray start``
    made on this machine), ``"ip:port"`` (a cluster's head), or None (the
    ``RAY_ADDRESS`` environment variable, else a new Ray instance on this machine,
    stopped at :func:`ray.shutdown`). Already connected: keeps that connection.
    Returns True when this call connected (the caller then disconnects with
    ``ray.shutdown()``). A cluster that cannot be reached raises
    :class:`~evohum.parallel.ClusterError`."""
    ray = import_ray()
    if ray.is_initialized():
        return False
    if address is None:  # not Ray's None, which may pick a stale cluster file and wait on it
        address = os.environ.get("RAY_ADDRESS") or "local"
    if address not in ("auto", "local") and "://" not in address:
        host, _, port = address.rpartition(":")
        try:  # at once, where ray.init would wait minutes for a head that is not there
            socket.create_connection((host or "127.0.0.1", int(port)), timeout=5).close()
        except (OSError, ValueError) as e:
            raise ClusterError(f"no Ray cluster answers at {address} ({e}): start one with `ray start --head`, "
                               "or check --ray-address (ip:port of its head, or auto)") from e
    try:
        ray.init(address=address)
    except (ConnectionError, TimeoutError, ray.exceptions.RaySystemError) as e:
        raise ClusterError(f"cannot connect to the Ray cluster at {address}: {e} Start one with `ray start --head`, "
                           "or check --ray-address") from e
    return True


def _gcs_address() -> tuple[str, int] | None:
    import ray

    if not ray.is_initialized():  # not connected: nothing to probe (and asking would start a Ray)
        return None
    try:
        host, port = ray.get_runtime_context().gcs_address.rsplit(":", 1)
        return host, int(port)
    except Exception:  # noqa: BLE001 - no address known: nothing to probe
        return None


def cluster_answers(timeout: float = 2.0) -> bool:
    """Whether the head of the connected cluster (its GCS port) still accepts a
    connection. Asked directly over TCP: Ray's own client would wait a minute, then end
    the process."""
    address = _gcs_address()
    if address is None:
        return True
    try:
        socket.create_connection(address, timeout=timeout).close()
    except OSError:
        return False
    return True


def ask_head(call: Callable[[], Any], what: str) -> Any:
    """``call()``: a Ray call that waits on the cluster's head (its GCS), such as
    ``ray.cluster_resources`` or the first ``.remote()`` of a class, which registers it
    there. Ray's client retries a head that went away for a minute and then ends the
    process with its own message; here the call runs in a thread of its own while this
    one checks every :data:`PROBE_SECONDS` that the head answers, and a head that stops
    answering raises :class:`~evohum.parallel.ClusterError` (``what`` says what was not
    done). The call's thread is left blocked inside Ray then (a daemon thread: it does
    not keep the process alive); the connection is lost either way."""
    outcome: dict[str, Any] = {}

    def attempt() -> None:
        try:
            outcome["value"] = call()
        except BaseException as e:  # noqa: BLE001 - raised again in the caller's thread
            outcome["error"] = e

    thread = threading.Thread(target=attempt, name="evohum-ray-call", daemon=True)
    thread.start()
    while True:
        thread.join(PROBE_SECONDS)
        if not thread.is_alive():
            break
        if not cluster_answers():
            raise _cluster_gone(what)
    if "error" in outcome:
        import ray

        if isinstance(outcome["error"], ray.exceptions.RaySystemError) and not cluster_answers():
            raise _cluster_gone(f"{what} ({outcome['error']})") from outcome["error"]  # Ray's own: its head is gone
        raise outcome["error"]
    return outcome["value"]


def _cluster_gone(what: str) -> ClusterError:
    address = _gcs_address()
    where = f" at {address[0]}:{address[1]}" if address else ""
    return ClusterError(f"the Ray cluster{where} went away (its head does not answer): {what}. "
                        "A run resumes from its last checkpointed generation with --resume DIR")


# ---------------------------------------------------------------------------------------
# Episodes on actors


class _PoolActor:
    """One object in a Ray worker process (made a Ray actor class by :func:`_actor_class`):
    ``init(*init_args)`` after checking that ``software()`` here is the driver's
    ``expected`` (another build would give other bits, silently)."""

    def __init__(self, init: Callable, init_args: tuple, software: Callable[[], dict], expected: dict):
        worker_setup(ignore_sigint=False)
        self.error: BaseException | None = None
        try:  # an error here is raised by the first chunk, as a local worker does
            here = software()
            if here != expected:
                raise ValueError(f"a Ray worker on {socket.gethostname()} runs {here}, the driver {expected}: "
                                 "install the same on every node")
            self.obj = init(*init_args)
        except Exception as e:  # noqa: BLE001 - reported to the driver
            self.error = e

    def pid(self) -> int:
        return os.getpid()

    def call(self, method: str, args: tuple) -> Any:
        if self.error is not None:
            raise self.error
        return getattr(self.obj, method)(*args)


_ACTOR = None


def _actor_class():
    global _ACTOR
    if _ACTOR is None:
        ray = import_ray()
        # Restarts and retries are the driver's (it reruns a lost chunk on any live actor).
        _ACTOR = ray.remote(num_cpus=1, max_restarts=0, max_task_retries=0)(_PoolActor)
    return _ACTOR


class _Slot:
    """One actor of the pool and what it is doing: ``"starting"`` (``ref`` is its
    readiness call), ``"idle"`` or ``"busy"`` (``ref`` is its chunk's result)."""

    def __init__(self, actor, ready_ref):
        self.actor, self.ref, self.state = actor, ready_ref, "starting"
        self.pid: int | None = None


class RayActorPool:
    """A pool of ``workers`` Ray actors (default: the cluster's CPUs), each holding
    ``init(*init_args)``, that runs chunks of a batch as calls of that object's
    ``method`` (:meth:`run_chunks`). ``software`` is a function giving what must be the
    same on every node (evohum and the ODE build), checked on each actor.

    ``reruns`` counts chunks rerun after their actor died (0 on a healthy cluster)."""

    def __init__(self, init: Callable, init_args: tuple, *, method: str, software: Callable[[], dict],
                 workers: int | None = None, address: str | None = None):
        ray = import_ray()
        self.owns_ray = connect(address)
        self.lost = False
        cpus = int(self._ask_head(ray.cluster_resources).get("CPU", 0))
        if workers is None:
            workers = max(1, cpus)
        elif workers > cpus:  # one CPU per actor: the rest would wait for ever
            raise ClusterError(f"{workers} simulation workers need {workers} CPUs (one each), the Ray cluster has "
                               f"{cpus}; ask for fewer with --workers, or add nodes")
        self.workers = int(workers)
        self.reruns = 0
        self._start_failures = 0
        # Put once in the object store, the initializer's arguments reach every actor (and
        # every replacement) from there.
        self._init, self._method, self._software = init, method, software
        self._expected = software()
        self._slots: list[_Slot] = []
        try:
            self._args = ray.put(tuple(init_args))
            self._slots = self._ask_head(lambda: [self._new_slot() for _ in range(self.workers)])
            self._wait_started()
        except BaseException:
            self.close()
            raise

    def _ask_head(self, call: Callable[[], Any]) -> Any:
        """:func:`ask_head` while the workers start; a head gone marks the pool lost."""
        try:
            return ask_head(call, "the simulation workers were not started")
        except ClusterError:
            self.lost = True
            raise

    def _new_slot(self) -> _Slot:
        actor = _actor_class().remote(self._init, self._args, self._software, self._expected)
        return _Slot(actor, actor.pid.remote())

    def _wait_started(self) -> None:
        ray = import_ray()
        refs = {s.ref: s for s in self._slots}
        deadline = time.monotonic() + START_TIMEOUT
        while refs:
            done, _ = ray.wait(list(refs), num_returns=len(refs), timeout=PROBE_SECONDS)
            for ref in done:
                slot = refs.pop(ref)
                try:
                    slot.pid = ray.get(ref)
                except ray.exceptions.RayActorError as e:  # died at once: try another
                    self._start_failed(e)
                    slot = self._replace(slot)
                    refs[slot.ref] = slot
                    continue
                slot.state, slot.ref = "idle", None
            if refs and not cluster_answers():
                self.lost = True
                raise _cluster_gone("the simulation workers could not be started")
            if refs and time.monotonic() > deadline:
                cpus = self._ask_head(ray.cluster_resources).get("CPU", 0)
                raise ClusterError(f"the Ray cluster started {self.workers - len(refs)} of {self.workers} simulation "
                                   f"workers in {START_TIMEOUT:.0f} s (one CPU each, and it has "
                                   f"{cpus:g}); ask for fewer with --workers")

    def _start_failed(self, error: BaseException) -> None:
        """Count an actor that died before its first call; too many means none can start."""
        self._start_failures += 1
        if self._start_failures > 2 * self.workers:
            raise ClusterError(f"{self._start_failures} Ray workers died starting an engine (is the same evohum "
                               f"installed on every node?): {error}") from error

    def _replace(self, slot: _Slot) -> _Slot:
        ray = import_ray()
        try:
            ray.kill(slot.actor, no_restart=True)
        except Exception:  # noqa: BLE001 - it is dead already
            pass
        new = self._new_slot()
        self._slots[self._slots.index(slot)] = new
        return new

    @property
    def pids(self) -> list[int | None]:
        """The actors' process ids (None: starting), for tests and diagnostics."""
        return [s.pid for s in self._slots]

    def run_chunks(self, chunks: Sequence[tuple], labels: Sequence[str] | None = None) -> list:
        """``[obj.method(*c) for c in chunks]`` on the actors, in chunk order; ``labels``
        name the chunks in errors ("episodes 0-9")."""
        ray = import_ray()
        todo = deque(range(len(chunks)))
        attempts = [0] * len(todo)
        parts: list = [None] * len(todo)
        running: dict[Any, tuple[_Slot, int | None]] = {}  # ref -> (slot, chunk; None: a readiness call)
        for slot in self._slots:
            if slot.state == "starting":
                running[slot.ref] = (slot, None)
        quiet_since = time.monotonic()
        while todo or any(chunk is not None for _, chunk in running.values()):
            for slot in self._slots:  # the next chunks to the idle actors, in episode order
                if slot.state == "idle" and todo:
                    chunk = todo.popleft()
                    slot.state = "busy"
                    slot.ref = slot.actor.call.remote(self._method, chunks[chunk])
                    running[slot.ref] = (slot, chunk)
            if not running:  # every actor lost and none starting: cannot happen, but never spin
                raise ClusterError("no simulation worker is left on the Ray cluster")
            try:
                done, _ = ray.wait(list(running), num_returns=1, timeout=PROBE_SECONDS)
            except ray.exceptions.RaySystemError as e:
                self.lost = True
                raise _cluster_gone(f"the batch was not completed ({e})") from e
            if not done:
                if not cluster_answers():
                    self.lost = True
                    raise _cluster_gone("the batch was not completed")
                starting = [s for s in self._slots if s.state == "starting"]
                if starting and len(starting) == len(self._slots) and time.monotonic() - quiet_since > START_TIMEOUT:
                    raise ClusterError(f"no simulation worker could be restarted on the Ray cluster in "
                                       f"{START_TIMEOUT:.0f} s; the batch was not completed")
                continue
            quiet_since = time.monotonic()
            for ref in done:
                slot, chunk = running.pop(ref)
                try:
                    value = ray.get(ref)
                except ray.exceptions.RayTaskError as e:  # the episode code raised: as a local run would
                    raise (e.cause if isinstance(e.cause, Exception) else e) from None
                except (ray.exceptions.RayActorError, ray.exceptions.WorkerCrashedError,
                        ray.exceptions.ObjectLostError) as e:
                    if not cluster_answers():
                        self.lost = True
                        raise _cluster_gone("the batch was not completed") from e
                    if chunk is None:
                        self._start_failed(e)
                    new = self._replace(slot)
                    running[new.ref] = (new, None)
                    if chunk is not None:  # rerun it (first, to keep the order) on the next free actor
                        attempts[chunk] += 1
                        if attempts[chunk] >= MAX_CHUNK_ATTEMPTS:
                            label = labels[chunk] if labels else f"chunk {chunk}"
                            raise ClusterError(f"{label} of the batch lost their Ray worker "
                                               f"{attempts[chunk]} times (does one of them crash the engine? "
                                               "run it with --executor local --workers 1 to see)") from e
                        self.reruns += 1
                        todo.appendleft(chunk)
                    continue
                if chunk is None:
                    slot.pid = value
                else:
                    parts[chunk] = value
                slot.state, slot.ref = "idle", None
        return parts

    def close(self) -> None:
        """Stop the actors (and disconnect from Ray, if this pool connected)."""
        slots, self._slots = self._slots, []
        if self.lost:
            return  # nothing left to stop, and Ray's calls would wait for the lost head
        ray = import_ray()
        for slot in slots:
            try:
                ray.kill(slot.actor, no_restart=True)
            except Exception:  # noqa: BLE001 - dead already
                pass
        if self.owns_ray and ray.is_initialized():
            ray.shutdown()


# ---------------------------------------------------------------------------------------
# Runs as tasks


def _call(fn: Callable, args: tuple, kwargs: dict) -> Any:
    return fn(*args, **kwargs)


class _RayFuture(cf.Future):
    """A :class:`concurrent.futures.Future` for a Ray task: a task's own exception is
    raised as itself (not wrapped in Ray's), and ``cancel`` cancels the task (a running
    one gets a KeyboardInterrupt, as at Ctrl-C: a run keeps its last checkpoint)."""

    def __init__(self, ref):
        super().__init__()
        self._ref = ref

    def cancel(self) -> bool:
        import ray

        if not self.done():
            try:
                ray.cancel(self._ref)
            except Exception:  # noqa: BLE001 - finished or the cluster is gone
                pass
        return super().cancel()


class RayRuns(cf.Executor):
    """A :class:`concurrent.futures.Executor` that runs each submitted call as a Ray task
    of one CPU on the cluster at ``address`` (as :func:`connect`), so a study's grid
    fills the cluster. A task whose worker dies is retried by Ray (``max_retries``
    times); the study's runs resume from their checkpoint then. While tasks are
    pending, a watchdog thread checks every :data:`PROBE_SECONDS` that the cluster's
    head answers; when it does not, every pending future fails with
    :class:`~evohum.parallel.ClusterError`."""

    def __init__(self, address: str | None = None, *, max_retries: int = 3):
        ray = import_ray()
        self.owns_ray = connect(address)
        self.lost = False
        self._task = ray.remote(num_cpus=1, max_retries=max_retries)(_call)
        self._futures: set[_RayFuture] = set()
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._watchdog = threading.Thread(target=self._watch, name="evohum-ray-watchdog", daemon=True)
        self._watchdog.start()

    def _watch(self) -> None:
        while not self._closed.wait(PROBE_SECONDS):
            with self._lock:
                pending = list(self._futures)
            if pending and not cluster_answers():
                self.lost = True
                error = _cluster_gone(f"{len(pending)} run(s) were under way or waiting")
                for future in pending:
                    try:
                        future.set_exception(error)
                    except cf.InvalidStateError:  # settled meanwhile
                        pass
                return

    def submit(self, fn: Callable, /, *args, **kwargs) -> cf.Future:
        try:  # the first submission registers the task with the head
            ref = ask_head(lambda: self._task.remote(fn, args, kwargs), "the run was not submitted")
        except ClusterError:
            self.lost = True
            raise
        future = _RayFuture(ref)
        with self._lock:
            self._futures.add(future)

        def settle(inner: cf.Future) -> None:
            import ray

            with self._lock:
                self._futures.discard(future)
            if future.cancelled():
                return
            try:
                exc = inner.exception()
            except cf.CancelledError:
                future.cancel()
                return
            if isinstance(exc, ray.exceptions.TaskCancelledError):
                future.cancel()
                return
            if isinstance(exc, ray.exceptions.RayTaskError) and isinstance(exc.cause, BaseException):
                exc = exc.cause
            try:
                if exc is None:
                    future.set_result(inner.result())
                else:
                    future.set_exception(exc)
            except cf.InvalidStateError:  # cancelled meanwhile
                pass

        ref.future().add_done_callback(settle)
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._closed.set()
        if self.lost:
            return  # Ray's calls would wait for the lost head
        with self._lock:
            pending = list(self._futures)
        if cancel_futures:
            for future in pending:
                future.cancel()
        if wait:
            cf.wait(pending)
        import ray

        if self.owns_ray and ray.is_initialized():
            ray.shutdown()
