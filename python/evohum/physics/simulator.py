"""Batches of episodes on a physics engine, spread over worker processes.

The engine is the physics option ``engine``: ``"ode"`` (the C++ core, the default and
the reference) or ``"mujoco"`` (:mod:`evohum.physics.engines.mujoco`, the optional extra
``evohum[mujoco]``). Both are driven by the same references: a genome is decoded here,
by :class:`evohum.physics.decoding.GenomeDecoder` (the C++ decoder), and the engine only
simulates (docs/guide/engines.md).

ODE's QuickStep draws from one random seed per process, so evohum runs one episode at
a time per process and parallelises with processes. Every episode starts from the same
settled state in a fresh world with the seed reset, so a result depends only on its
own inputs: the same bits for 1, 2 or N workers and any order of episodes.

An episode may run in a *world* of its own (``worlds=``): an object that changes the
robot model (masses, friction, gains, standby pose: a :class:`~evohum.physics.model.Model`
built in memory) and the references it plays (:mod:`evohum.physics.perturb`). Its engine is
built from the changed model in whichever process runs it, and kept there for the next
episodes in the same world (:func:`world_engines`): a run's common worlds
(``robust_draw = "run"``) are met by every genome, and the kept engine's prefix cache
spares the steps a genome shares with one simulated before it in that world. Every
episode starts from the engine's settled state, so keeping it changes no result.

Workers receive the :class:`~evohum.physics.model.Model` itself, pickled as its URDF text and
companion dict (never a file path), rebuild it and check its hash: a model built or
changed in memory simulates the same in every worker as in the parent.

The workers are chosen by an *executor*: ``"local"`` (worker processes on this
machine, the default) or ``"ray"`` (Ray actors on a cluster, one engine each:
:mod:`evohum.parallel.ray`, the optional extra ``evohum[ray]``, docs/guide/ray.md). Both cut
a batch into the same chunks and put the results back in episode order, so the
executor changes no result.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import pickle
import time
from collections import OrderedDict
from typing import Sequence

import numpy as np

from evohum.parallel import (
    WorkerError,
    WorkerPool,
    check_executor,
    chunk_bounds,
    map_chunks,
)
from evohum.physics.config import PhysicsConfig, ode_info
from evohum.physics.decoding import GenomeDecoder
from evohum.physics.engines import make_engine
from evohum.physics.model import Model
from evohum.physics.scenario import Scenario
from evohum.physics.spec import BatchResult, EpisodeSpec
from evohum.options import env_count

__all__ = ["Simulator", "EpisodeRunner", "build_runner", "run_cut", "software", "WORKER_RETRIES", "world_engines"]

#: How many times a local batch whose worker died is rerun in a fresh pool before the
#: Simulator gives up with a WorkerError (a worker that crashes on an episode crashes
#: again, so one retry tells a killed worker from a crashing input).
WORKER_RETRIES = 1

#: Perturbed worlds whose engines one runner keeps by default (least recently used
#: dropped): a refinement's 12 common worlds, or the robustness report's 20, fit. A run
#: that meets more common worlds than this in turn gains nothing (each is dropped
#: before it comes round again), and loses nothing either.
WORLD_ENGINES = 24
#: The prefix cache of a kept world's ODE engine holds this share of the nominal
#: engine's entries (about 5.3 kB each, so about 5.4 MB a kept world once full; one
#: limbo-v3 episode stores about 255, a resumed one about 40).
WORLD_CACHE_SHARE = 1 / 8


def world_engines() -> int:
    """Perturbed worlds whose engines each runner keeps: ``EVOHUM_WORLD_ENGINES`` (0: an
    engine built for every episode in a world, as before), else :data:`WORLD_ENGINES`.
    No result depends on it. Worker processes read it when they start (set it before
    evohum starts them; a forkserver keeps the environment it started with)."""
    return env_count("EVOHUM_WORLD_ENGINES", WORLD_ENGINES, "worlds (0 = none kept)")


# ---------------------------------------------------------------------------------------
# The per-process runner: the engine of the nominal world, the shared decoder, and an
# engine built per episode for an episode with a world of its own.


class EpisodeRunner:
    """One process's engine for a scenario's episodes (a local worker's, a Ray actor's,
    or the Simulator's own for ``workers=1``)."""

    def __init__(self, scenario: Scenario, keep_worlds: int | None = None):
        """``keep_worlds``: perturbed worlds whose engines it keeps (None: :func:`world_engines`)."""
        self.scenario = scenario
        self.model, self.spec, self.physics = scenario.model, scenario.spec, scenario.physics
        self.point_names = list(scenario.point_names)
        self.engine = make_engine(scenario)  # validates everything
        self.decoder = GenomeDecoder(scenario)
        # the nominal world in another engine (World.in_engine), built once per process:
        # every episode starts from the engine's settled state, so reuse changes no result
        self._in_engine: dict[str, object] = {}
        # perturbed worlds' engines, kept the same way (most recently used last)
        self._in_world: OrderedDict = OrderedDict()
        self._keep_worlds = world_engines() if keep_worlds is None else int(keep_worlds)

    def run(self, kind: str, data: np.ndarray, record_every: int, worlds: Sequence | None = None) -> BatchResult:

        if kind == "references" and worlds is None:
            return self.engine.run_references(data, record_every)
        parts = []
        for e in range(len(data)):
            refs = self.decoder(data[e]) if kind == "genomes" else data[e]
            world = None if worlds is None else worlds[e]
            engine = self.engine
            if world is not None and world.only_engine:  # the nominal world, in its engine
                engine = self._engine_in(world)
            elif world is not None:  # a changed model (its own engine) and changed references
                engine = self._engine_of(world)
                refs = world.apply_references(refs, self.scenario)
            parts.append(engine.run_references(refs[None], record_every))
        return BatchResult.concatenate(parts)

    def _engine_of(self, world) -> object:
        """The engine of a perturbed world: the one kept from an earlier episode in an
        equal world, or one built now (and kept, the least recently used dropped beyond
        :func:`world_engines`)."""
        engine = self._in_world.pop(world, None)
        if engine is None:
            scenario = world.apply(self.scenario)
            if scenario is self.scenario:  # only the references change (timing): the nominal engine
                return self.engine
            engine = make_engine(scenario)
            core = getattr(engine, "core", None)  # ODE's: a smaller prefix cache than the nominal engine's
            if core is not None and self._keep_worlds:
                core.prefix_cache_capacity = int(core.prefix_cache_capacity * WORLD_CACHE_SHARE)
        if self._keep_worlds:
            self._in_world[world] = engine
            while len(self._in_world) > self._keep_worlds:
                self._in_world.popitem(last=False)
        return engine

    def world_cache_stats(self) -> dict[str, int]:
        """The prefix caches of the kept worlds' ODE engines, summed (episodes, resumed,
        steps_skipped, stored, entries), and ``worlds``: how many engines are kept."""
        total = {"worlds": len(self._in_world)}
        for engine in self._in_world.values():
            core = getattr(engine, "core", None)
            for key, value in (core.prefix_cache_stats() if core is not None else {}).items():
                total[key] = total.get(key, 0) + int(value)
        return total

    def _engine_in(self, world) -> object:
        """The engine of the nominal world in ``world.engine`` (:meth:`~evohum.physics.perturb.World.in_engine`):
        this runner's own, or one built the first time and kept."""
        if world.engine == self.physics.engine:
            return self.engine
        if world.engine not in self._in_engine:
            self._in_engine[world.engine] = make_engine(world.apply(self.scenario))
        return self._in_engine[world.engine]


def software() -> dict:
    """What must be the same in every process for the same bits: evohum and the ODE build."""
    from evohum._version import __version__

    return {"evohum": __version__, "ode": ode_info()}


def build_runner(model_bytes: bytes, sha256: str, spec: EpisodeSpec, physics: PhysicsConfig,
                 point_names: list[str]) -> EpisodeRunner:
    """A worker's engine, built from the model it received pickled as its content (URDF
    text and companion, whatever the start method or machine), after checking that it
    hashes as the parent's. Every executor's workers are built by it."""
    model = pickle.loads(model_bytes)  # rebuilds the robot and checks its content's hash
    if model.sha256 != sha256:
        raise ValueError(f"the robot model in a simulation worker hashes {model.sha256[:12]}..., "
                         f"the parent's {sha256[:12]}...: it differs from the parent's")
    return EpisodeRunner(Scenario(model, spec, physics, tuple(point_names)))


# One runner per local worker process, built by its pool's initializer.
_worker_runner: EpisodeRunner | None = None
_worker_error: BaseException | None = None


def _worker_init(*runner_args) -> None:
    """Build this worker process's engine (:func:`build_runner`)."""
    global _worker_runner, _worker_error
    try:  # an error here is raised by the first batch, not lost in a broken pool
        _worker_runner = build_runner(*runner_args)
    except Exception as e:  # noqa: BLE001 - reported to the parent
        _worker_error = e


def _worker_run(kind: str, data: np.ndarray, record_every: int, worlds: Sequence | None) -> BatchResult:
    if _worker_error is not None:
        raise _worker_error
    assert _worker_runner is not None
    return _worker_runner.run(kind, data, record_every, worlds)


def _cut(kind: str, data: np.ndarray, record_every: int, worlds: Sequence | None, bounds: np.ndarray) -> list[tuple]:
    """A batch's chunks for the workers, cut at ``bounds``: ``_worker_run``'s arguments."""
    return [(kind, data[a:b], record_every, None if worlds is None else worlds[a:b])
            for a, b in zip(bounds[:-1], bounds[1:])]


def _timed_worker_run(kind: str, data: np.ndarray, record_every: int, worlds: Sequence | None):
    start = time.process_time()
    result = _worker_run(kind, data, record_every, worlds)
    return result, time.process_time() - start


def run_cut(sim: "Simulator", genomes, bounds: np.ndarray) -> tuple[BatchResult, float]:
    """``genomes`` on ``sim``'s worker pool, cut into chunks at ``bounds`` (int
    ``(n_chunks + 1,)``) instead of :func:`~evohum.parallel.local.chunk_bounds`: the
    batch's results, in order, and the workers' CPU seconds for it. For timing how a
    cut keeps the workers busy (``python -m evohum.bench --chunks``)."""
    data = sim._genome_batch(genomes)
    done = map_chunks(sim._get_pool(), _timed_worker_run, _cut("genomes", data, 0, None, bounds))
    return BatchResult.concatenate([r for r, _ in done]), sum(c for _, c in done)


class Simulator:
    """Evaluates batches of episodes of one :class:`~evohum.physics.scenario.Scenario`.

    ``Simulator(scenario)``, or ``Simulator(model, spec, physics, points=...)``, which
    builds the scenario of a hand-made episode layout. ``workers``: processes to spread
    a batch over (default: all cores; 1 = in this process). Results are bit-identical
    for any worker count. Use as a context manager or call :meth:`close` to stop the
    workers. ``physics.engine`` picks the engine (each worker builds its own: one ODE
    simulator or one MjModel per process).

    ``executor``: ``"local"`` (the worker processes above) or ``"ray"``: ``workers``
    Ray actors (default: the cluster's CPUs), each holding one engine, on the cluster
    at ``ray_address`` (``"auto"``: the one ``ray start`` made on this machine; an
    ``"ip:port"``; None: the ``RAY_ADDRESS`` environment variable, else a Ray instance
    started on this machine). Every batch goes to the actors, and an actor that dies
    mid-batch has its episodes rerun: the results are those of ``"local"``, bit for bit
    (:mod:`evohum.parallel.ray`, docs/guide/ray.md).

    >>> import evohum, numpy as np
    >>> model = evohum.load_model()
    >>> from evohum.physics import EpisodeSpec, JointGroup
    >>> spec = EpisodeSpec(groups=(JointGroup("knee", ("right_knee", "left_knee")),), n_slots=2, steps_per_slot=50, speed=0.27)
    >>> with Simulator(model, spec, workers=1) as sim:
    ...     result = sim.run_genomes(np.array([[[[0, 1], [1, 0]]]]))
    >>> int(result.steps[0]), bool(result.fell[0])
    (100, False)
    """

    def __init__(
        self,
        scenario: Scenario | Model,
        spec: EpisodeSpec | None = None,
        physics: PhysicsConfig | None = None,
        *,
        workers: int | None = None,
        points: Sequence[str] | None = None,
        executor: str = "local",
        ray_address: str | None = None,
    ):
        if isinstance(scenario, Scenario):
            if spec is not None or physics is not None or points is not None:
                raise TypeError("Simulator(scenario) takes the scenario's spec, physics and points: give no others")
        elif spec is None:
            raise TypeError("Simulator needs a Scenario, or a model and an EpisodeSpec")
        else:
            scenario = Scenario(scenario, spec, PhysicsConfig() if physics is None else physics,
                                None if points is None else tuple(points))
        self.scenario = scenario
        self.model, self.spec, self.physics = scenario.model, scenario.spec, scenario.physics
        self.point_names = list(scenario.point_names)
        self.executor = check_executor(executor)
        if ray_address is not None and executor != "ray":
            raise ValueError(f"ray_address {ray_address!r} is for executor='ray' (this Simulator's is {executor!r})")
        if workers is not None and int(workers) < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self._local = EpisodeRunner(scenario)  # validates everything here
        self._pool: WorkerPool | None = None
        self._ray = None
        if self.executor == "ray":
            from evohum.parallel.ray import RayActorPool

            self._ray = RayActorPool(build_runner, self._runner_args(), method="run", software=software,
                                     workers=workers, address=ray_address)
            self.workers = self._ray.workers
            return
        self.workers = (os.cpu_count() or 1) if workers is None else int(workers)
        if self.workers > 1:
            self._get_pool()  # now, while the caller is most likely single-threaded

    # -- lifecycle -----------------------------------------------------------------------
    def __enter__(self) -> "Simulator":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(wait=exc_type is None)

    def close(self, wait: bool = True) -> None:
        """Stop the worker processes (or Ray actors). ``wait=False`` (on an error or
        Ctrl-C) does not wait for the episodes under way."""
        if self._ray is not None:
            ray_pool, self._ray = self._ray, None
            ray_pool.close()
        if self._pool is not None:
            pool, self._pool = self._pool, None
            if wait:
                pool.shutdown(wait=True, cancel_futures=True)
            else:
                pool.stop()

    def _runner_args(self) -> tuple:
        """:func:`build_runner`'s arguments: the model as its content, never a path."""
        return (pickle.dumps(self.model), self.model.sha256, self.spec, self.physics, self.point_names)

    def _get_pool(self) -> WorkerPool:
        if self._pool is None:
            self._pool = WorkerPool(self.workers, initializer=_worker_init, initargs=self._runner_args())
        return self._pool

    # -- inputs --------------------------------------------------------------------------
    def _genome_batch(self, genomes) -> np.ndarray:
        arr = np.asarray(genomes)
        if arr.ndim == 3:
            arr = arr[None]
        n_groups = len(self.spec.groups)
        if arr.ndim != 4 or arr.shape[1] != n_groups or arr.shape[3] != 2:
            raise ValueError(f"genomes.shape should be (episodes, {n_groups}, L, 2), got {arr.shape}")
        if not np.issubdtype(arr.dtype, np.integer):
            raise ValueError(f"genomes must hold integers, got dtype {arr.dtype}")
        return np.ascontiguousarray(arr, dtype=np.int64)

    def _reference_batch(self, refs) -> np.ndarray:
        arr = np.asarray(refs, dtype=np.float64)
        if arr.ndim == 2:
            arr = arr[None]
        n = len(self.model.joint_names)
        if arr.ndim != 3 or arr.shape[2] != n:
            raise ValueError(f"refs.shape should be (episodes, steps, {n}), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            e, s, j = np.argwhere(~np.isfinite(arr))[0]
            raise ValueError(f"refs holds a non-finite angle: episode {e}, step {s}, joint {self.model.joint_names[j]!r}")
        return np.ascontiguousarray(arr)

    def _world_list(self, worlds, n: int) -> list | None:
        if worlds is None:
            return None
        worlds = list(worlds)
        if len(worlds) != n:
            raise ValueError(f"worlds should hold one world (or None) per episode: {n}, got {len(worlds)}")
        for w in worlds:
            if w is not None and not (hasattr(w, "apply_model") and hasattr(w, "apply_references")):
                raise TypeError(f"a world should be None or an evohum.physics.perturb.World, got {type(w).__name__}")
        return worlds

    # -- running -------------------------------------------------------------------------
    def run_genomes(self, genomes, *, record_every: int = 0, worlds: Sequence | None = None) -> BatchResult:
        """Simulate genomes ``(E, n_groups, L, 2)`` (or one ``(n_groups, L, 2)``).

        ``worlds``: one :class:`evohum.physics.perturb.World` (or None: the nominal world) per
        episode; a world's episode plays the genome's nominal references, changed as the
        world says, on the world's model."""
        data = self._genome_batch(genomes)
        return self._run("genomes", data, record_every, self._world_list(worlds, len(data)))

    def run_references(self, refs, *, record_every: int = 0, worlds: Sequence | None = None) -> BatchResult:
        """Simulate raw reference trajectories ``(E, steps, n_joints)`` rad (or one 2-D);
        ``worlds`` as in :meth:`run_genomes`."""
        data = self._reference_batch(refs)
        return self._run("references", data, record_every, self._world_list(worlds, len(data)))

    def reference(self, genome) -> np.ndarray:
        """The reference angles ``(n_steps, n_joints)`` rad a genome drives the servos with
        (the same for every engine)."""
        return self._local.decoder(self._genome_batch(genome)[0])

    def initial_link_poses(self) -> np.ndarray:
        """Link-frame world poses ``(n_links, 7)`` of the settled state every episode starts from."""
        return self._local.engine.initial_link_poses()

    def _run(self, kind: str, data: np.ndarray, record_every: int, worlds: list | None) -> BatchResult:
        if len(data) == 0:
            raise ValueError("an empty batch: give at least one episode")
        bounds = chunk_bounds(len(data), self.workers)
        chunks = _cut(kind, data, record_every, worlds, bounds)
        if self.executor == "ray":
            if self._ray is None:
                raise RuntimeError("this Simulator is closed")
            labels = [f"episodes {a}-{b - 1}" for a, b in zip(bounds[:-1], bounds[1:])]
            return BatchResult.concatenate(self._ray.run_chunks(chunks, labels))
        if self.workers == 1 or len(data) == 1:
            return self._local.run(kind, data, record_every, worlds)
        for attempt in range(WORKER_RETRIES + 1):
            try:
                return BatchResult.concatenate(map_chunks(self._get_pool(), _worker_run, chunks))
            except cf.process.BrokenProcessPool as e:
                # A worker died (killed, out of memory, crashed): the episodes are
                # deterministic, so the batch is rerun in a fresh pool, to the same bits.
                pool, self._pool = self._pool, None
                if pool is not None:
                    pool.stop(grace=5.0)
                if attempt == WORKER_RETRIES:
                    raise WorkerError(
                        f"a simulation worker process died (killed, out of memory or crashed) {attempt + 1} times "
                        "in the same batch; the batch was not completed. Re-run (a run resumes from its checkpoint "
                        "with --resume), or use workers=1 to see the error in this process"
                    ) from e
        raise AssertionError("unreachable")
