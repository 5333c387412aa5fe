"""Batches of episodes on a physics engine, spread over worker processes.

The engine is the physics option ``engine``: ``"ode"`` (the C++ core, the default and
the reference) or ``"mujoco"`` (:mod:`evohum.engines.mujoco`, the optional extra
``evohum[mujoco]``). Both are driven by the same references: a genome is decoded here,
by :class:`evohum.decoding.GenomeDecoder` (the C++ decoder), and the engine only
simulates (docs/engines.md).

ODE's QuickStep draws from one random seed per process, so evohum runs one episode at
a time per process and parallelises with processes. Every episode starts from the same
settled state in a fresh world with the seed reset, so a result depends only on its
own inputs: the same bits for 1, 2 or N workers and any order of episodes.

An episode may run in a *world* of its own (``worlds=``): an object that changes the
robot model (masses, friction, gains, standby pose: a :class:`~evohum.model.Model`
built in memory) and the references it plays (:mod:`evohum.perturb`). Its engine is
built for that episode from the changed model, in whichever process runs it.

Workers receive the :class:`~evohum.model.Model` itself, pickled as its URDF text and
companion dict (never a file path), rebuild it and check its hash: a model built or
changed in memory simulates the same in every worker as in the parent.

The workers are chosen by an *executor*: ``"local"`` (worker processes on this
machine, the default) or ``"ray"`` (Ray actors on a cluster, one engine each:
:mod:`evohum.distributed`, the optional extra ``evohum[ray]``, docs/ray.md). Both cut
a batch into the same chunks and put the results back in episode order, so the
executor changes no result.
"""

from __future__ import annotations

import concurrent.futures as cf
import difflib
import math
import multiprocessing as mp
import os
import pickle
import threading
from dataclasses import asdict, dataclass, field
from typing import ClassVar, Literal, Sequence

import numpy as np

from . import _core
from .config import Options
from .decoding import GenomeDecoder
from .model import Model

__all__ = ["PhysicsConfig", "JointGroup", "EpisodeSpec", "BatchResult", "Simulator", "WorkerError", "ClusterError",
           "ExecutorUnavailable", "ode_info", "ENGINES", "EXECUTORS", "check_executor"]

#: The physics engines the ``engine`` option names (docs/engines.md).
ENGINES = ("ode", "mujoco")

#: Where a Simulator's workers run: ``"local"`` (processes on this machine) or
#: ``"ray"`` (Ray actors, on this machine or a cluster; docs/ray.md).
EXECUTORS = ("local", "ray")


class WorkerError(RuntimeError):
    """A simulation worker process died (crash, out of memory, killed)."""


class ClusterError(WorkerError):
    """The Ray cluster cannot be reached or went away (or its workers keep dying), so a
    batch cannot be completed. A run stopped by it resumes from its checkpoint."""


class ExecutorUnavailable(ImportError):
    """The executor asked for cannot run here (Ray is not installed); the message says
    what to install."""


def check_executor(name: str) -> str:
    """``name`` if it is one of :data:`EXECUTORS`, else a ValueError with the close match."""
    if name not in EXECUTORS:
        close = difflib.get_close_matches(str(name), EXECUTORS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; executors: {', '.join(EXECUTORS)}"
        raise ValueError(f"unknown executor {name!r}{hint}")
    return name


def add_executor_arguments(parser, where: str) -> None:
    """``--executor local|ray`` and ``--ray-address`` on a CLI's ``parser``; ``where``
    says what runs on the executor ("episodes", "runs, one Ray task per run")."""
    parser.add_argument("--executor", default="local", metavar="local|ray",
                        help=f"where {where} run: local processes (default) or a Ray cluster "
                             "(pip install 'evohum[ray]'; docs/ray.md); results do not depend on it")
    parser.add_argument("--ray-address", metavar="ADDRESS|auto",
                        help="the Ray cluster for --executor ray: its head's ip:port, or auto (the one `ray start` "
                             "made on this machine); default: RAY_ADDRESS, else a Ray instance started here")


def ode_info() -> dict:
    """ODE's version and build configuration (different builds give different bits)."""
    return {"version": _core.ode_version(), "configuration": _core.ode_configuration()}


@dataclass(frozen=True)
class PhysicsConfig(Options):
    """World settings (the ``physics`` section of a configuration).

    engine: ``"ode"`` (the C++ core: the default and the reference) or ``"mujoco"``
        (the same URDF, references, servo mode, dt and fall criteria in MuJoCo; needs
        ``pip install 'evohum[mujoco]'``). See docs/engines.md. The ODE-only settings
        (stepper, iterations, ERP/CFM, contact_max_correcting_vel, contacts per pair,
        high_gain_max_torque, welding) do not apply to MuJoCo.
    servo: ``"pd"`` (explicit PD torques with the model's gains, clamped to the joint
        efforts: OpenHRP's torque mode) or ``"high_gain"`` (every joint follows its
        reference angle exactly, as an implicit constraint; torques are outputs:
        OpenHRP's high-gain mode). See docs/physics.md.
    dt (s): the physics step. iterations: QuickStep solver iterations. gravity (m/s²),
    contact softness, self-collision between links at least ``self_collision_min_hops``
    joints apart, ``settle_time`` (s) standing in standby before the state every
    episode starts from is taken, from ``drop_height`` (m: the lowest box corner above
    the floor; 1 mm), ``seed`` for ODE's process-wide random generator (reset before
    every episode), ``high_gain_max_torque`` (N m), the force cap of the high-gain
    joint motors, large enough never to bind, ``high_gain_effort_limit``, which caps
    each high-gain motor at its joint's effort limit (the model's ``<limit effort>``)
    instead, a stiff position servo that saturates like the robot's motors (held
    joints are then not welded; ODE only), and ``contact_max_correcting_vel`` (m/s,
    None: unbounded, ODE's default), the fastest a contact pushes penetrating bodies
    apart.

    The defaults are the v1 tasks' physics (pd, 1 ms); a task version may set others
    (``Task.physics_defaults``)."""

    section: ClassVar[str] = "physics"
    # Added later: files written before them keep their physics table and hashes.
    omit_at_default: ClassVar[tuple[str, ...]] = ("engine", "drop_height", "high_gain_effort_limit",
                                                  "high_gain_velocity_limit", "effort_weld")

    engine: Literal["ode", "mujoco"] = "ode"
    servo: Literal["pd", "high_gain"] = "pd"
    stepper: Literal["quickstep", "dantzig"] = "quickstep"
    dt: float = 0.001
    iterations: int = 20
    gravity: float = 9.81
    contact_erp: float = 0.2
    contact_cfm: float = 1e-5
    world_erp: float = 0.2
    world_cfm: float = 1e-9
    max_contacts: int = 8
    self_collision_min_hops: int = 3
    settle_time: float = 0.5
    seed: int = 0
    high_gain_max_torque: float = 1000.0
    high_gain_effort_limit: bool = False
    # v3 servos (docs/physics.md): motor speed capped at the joints' URDF velocity, and
    # with high_gain_effort_limit, "within_effort" welds a held joint while its weld's
    # torque is within its effort ("never": no welds, the exact capped solution).
    high_gain_velocity_limit: bool = False
    effort_weld: Literal["never", "within_effort"] = "never"
    weld_held_joints: bool = True
    contact_max_correcting_vel: float | None = None
    drop_height: float = 0.001

    def check(self) -> None:
        if not (self.dt > 0 and math.isfinite(self.dt)):
            self._fail("dt", "finite and > 0 (seconds)")
        if self.iterations < 1:
            self._fail("iterations", ">= 1")
        if not (self.settle_time >= 0 and math.isfinite(self.settle_time)):
            self._fail("settle_time", "finite and >= 0")
        if not self.high_gain_max_torque > 0:
            self._fail("high_gain_max_torque", "> 0")
        if self.high_gain_effort_limit and self.servo != "high_gain":
            raise ValueError("physics high_gain_effort_limit applies to servo 'high_gain' (pd servos are clamped to "
                             f"the joint efforts already), got servo {self.servo!r}")
        if self.high_gain_velocity_limit and self.servo != "high_gain":
            self._fail("high_gain_velocity_limit", "used with servo 'high_gain' only")
        if self.effort_weld != "never" and not self.high_gain_effort_limit:
            self._fail("effort_weld", "'never' unless high_gain_effort_limit is true")
        if self.contact_max_correcting_vel is not None and not self.contact_max_correcting_vel > 0:
            self._fail("contact_max_correcting_vel", "> 0 m/s or None")
        if self.max_contacts < 1:
            self._fail("max_contacts", ">= 1")
        if not (self.drop_height >= 0 and math.isfinite(self.drop_height)):
            self._fail("drop_height", "finite and >= 0 (m)")

    def to_core(self, mu: float) -> "_core.PhysicsParams":
        p = _core.PhysicsParams()
        for key, value in asdict(self).items():
            if key not in ("settle_time", "seed", "engine", "drop_height") and value is not None:
                setattr(p, key, value)
        p.mu = mu
        return p


@dataclass(frozen=True)
class JointGroup:
    """One chromosome's joints: ``joints[0]`` follows the decoded trajectory q; joint k
    receives ``signs[k] * q + offsets[k]`` (rad), clamped to its own range."""

    name: str
    joints: tuple[str, ...]
    signs: tuple[float, ...] = ()
    offsets: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.joints)
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "signs", tuple(float(s) for s in self.signs) or (1.0,) * n)
        object.__setattr__(self, "offsets", tuple(float(o) for o in self.offsets) or (0.0,) * n)
        if n == 0 or len(self.signs) != n or len(self.offsets) != n:
            raise ValueError(f"joint group {self.name!r}: needs joints, with one sign and one offset each")


@dataclass(frozen=True)
class EpisodeSpec:
    """What a task asks of every episode.

    groups: the joint groups, one chromosome each; other joints hold standby.
    n_slots, steps_per_slot: episode = n_slots * steps_per_slot physics steps.
    speed: primitive speed, rad/s.
    fall_on_contact: geoms whose touching the floor is a fall: ``"link"`` (all its
        boxes), ``"link/box"``, ``"*"`` (all), ``"!link"`` (except), applied in order.
    max_torso_tilt: torso z-axis angle from vertical (rad) beyond which it is a fall.
    stop_at_fall: end the episode at the fall (saves time; the task must score it so).
    hold_steps: steps appended after the decoded motion, holding its last reference
        (a task that scores a held final pose); ``n_steps`` counts them.
    max_height: a body's centre of mass above this (m) makes the episode unstable: a
        robot thrown into the air is a physics failure, not a behaviour.
    max_flight_seconds: a flight (no geom on the floor) longer than this (s) ends the
        episode as unstable, a jump that only unbounded servo torques allow; infinite:
        flights are only reported (``BatchResult.longest_flight_steps``).
    fall_clearance: a ``fall_on_contact`` geom whose lowest point comes within this
        distance (m) of the floor counts as touching it (0: only a contact does),
        checked from the geom's pose after each step, in both engines.
    """

    groups: tuple[JointGroup, ...]
    n_slots: int
    steps_per_slot: int
    speed: float
    fall_on_contact: tuple[str, ...] = ()
    max_torso_tilt: float = math.inf
    stop_at_fall: bool = False
    hold_steps: int = 0
    max_height: float = math.inf
    max_flight_seconds: float = math.inf
    fall_clearance: float = 0.0

    @property
    def n_steps(self) -> int:
        return self.n_slots * self.steps_per_slot + self.hold_steps

    def max_flight_steps(self, dt: float) -> int | None:
        """The longest flight that does not end the episode, in steps of ``dt`` (None: no limit)."""
        if not math.isfinite(self.max_flight_seconds):
            return None
        return int(math.floor(self.max_flight_seconds / dt + 1e-9))


@dataclass
class BatchResult:
    """Per-episode results of a batch of E episodes (P reference points, B links,
    n joints, G geoms). Positions m, angles rad, times s. No field is ever NaN."""

    point_names: list[str]
    steps: np.ndarray            # (E,) int, physics steps simulated
    elapsed: np.ndarray          # (E,) s simulated
    fell: np.ndarray             # (E,) bool
    fall_step: np.ndarray        # (E,) int, -1 if it did not fall
    unstable: np.ndarray         # (E,) bool: the state blew up; results are the last sane state
    unstable_reason: list[str]
    max_torso_tilt: np.ndarray   # (E,) rad
    final_points: np.ndarray     # (E, P, 3)
    min_point_z: np.ndarray      # (E, P)
    max_point_z: np.ndarray      # (E, P)
    final_links: np.ndarray      # (E, B, 7) link-frame poses xyz + wxyz
    final_q: np.ndarray          # (E, n)
    final_ground_contact: np.ndarray  # (E, G) bool
    wall_seconds: np.ndarray     # (E,) wall-clock s per episode (timing only, not a result)
    peak_torque: np.ndarray      # (E, n) max |torque| each joint applied over the episode, N m
    over_effort_steps: np.ndarray  # (E, n) int, steps whose torque demand exceeded the joint's effort
    longest_flight_steps: np.ndarray  # (E,) int, the longest run of steps with no geom touching the floor
    recordings: list = field(default_factory=list)  # per episode: dict(time, q, points, links, torque) or None

    def __len__(self) -> int:
        return len(self.steps)

    def point(self, name: str) -> np.ndarray:
        """Final world position ``(E, 3)`` of a reference point."""
        return self.final_points[:, self.point_names.index(name)]

    @staticmethod
    def concatenate(parts: Sequence["BatchResult"]) -> "BatchResult":
        first = parts[0]
        out = {}
        for key in first.__dataclass_fields__:
            values = [getattr(p, key) for p in parts]
            if key == "point_names":
                out[key] = first.point_names
            elif isinstance(values[0], list):
                out[key] = [v for part in values for v in part]
            else:
                out[key] = np.concatenate(values)
        return BatchResult(**out)


# ---------------------------------------------------------------------------------------
# The per-process runner: the engine of the nominal world, the shared decoder, and an
# engine built per episode for an episode with a world of its own.


class _Runner:
    def __init__(self, model: Model, spec: EpisodeSpec, physics: PhysicsConfig, point_names: list[str]):
        from .engines import make_engine

        self.model, self.spec, self.physics, self.point_names = model, spec, physics, point_names
        self.engine = make_engine(model, spec, physics, point_names)  # validates everything
        self.decoder = GenomeDecoder(model, spec, physics.dt)

    def run(self, kind: str, data: np.ndarray, record_every: int, worlds: Sequence | None = None) -> BatchResult:
        from .engines import make_engine

        if kind == "references" and worlds is None:
            return self.engine.run_references(data, record_every)
        parts = []
        for e in range(len(data)):
            refs = self.decoder(data[e]) if kind == "genomes" else data[e]
            world = None if worlds is None else worlds[e]
            engine = self.engine
            if world is not None:  # a changed model (a fresh engine) and changed references
                engine = make_engine(world.apply_model(self.model), self.spec, world.apply_physics(self.physics),
                                     self.point_names)
                refs = world.apply_references(refs, self.model, self.spec, self.physics.dt)
            parts.append(engine.run_references(refs[None], record_every))
        return BatchResult.concatenate(parts)


def _resolve_geoms(patterns: Sequence[str], geom_names: list[str]) -> list[bool]:
    """Flags per geom from patterns: ``"link"`` (its boxes), ``"link/box"``, ``"*"``
    (every box), and ``"!pattern"`` to take boxes out again (applied in order)."""
    links = sorted({g.split("/", 1)[0] for g in geom_names})
    flags = [False] * len(geom_names)
    for pattern in patterns:
        value = not pattern.startswith("!")
        name = pattern.lstrip("!")
        hits = [i for i, g in enumerate(geom_names) if name == "*" or g == name or g.split("/", 1)[0] == name]
        if not hits:
            close = difflib.get_close_matches(name, geom_names + links, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"fall_on_contact names {name!r}, which is no link or 'link/box' of the model{hint}")
        for i in hits:
            flags[i] = value
    return flags


_worker_runner: _Runner | None = None
_worker_error: BaseException | None = None


def limit_blas_threads() -> None:
    """Run numpy's BLAS on one thread in this process. evohum's arrays are small, and an
    idle OpenBLAS pool spins beside the simulation workers: 6 % of a core in a 1-worker
    episode loop, and 2 workers scaled x1.79 with it against x1.86 without
    (BENCHMARKS.md)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")


def build_runner(model_bytes: bytes, sha256: str, spec: EpisodeSpec, physics: PhysicsConfig,
                 point_names: list[str]) -> _Runner:
    """A worker's engine, built from the model it received pickled as its content (URDF
    text and companion, whatever the start method or machine), after checking that it
    hashes as the parent's. Every executor's workers are built by it."""
    model = pickle.loads(model_bytes)  # rebuilds the robot and checks its content's hash
    if model.sha256 != sha256:
        raise ValueError(f"the robot model in a simulation worker hashes {model.sha256[:12]}..., "
                         f"the parent's {sha256[:12]}...: it differs from the parent's")
    return _Runner(model, spec, physics, point_names)


def _worker_init(model_bytes: bytes, sha256: str, spec: EpisodeSpec, physics: PhysicsConfig,
                 point_names: list[str]) -> None:
    """Build this worker process's engine (:func:`build_runner`)."""
    global _worker_runner, _worker_error
    import signal

    # Ctrl-C is the parent's to handle (it checkpoints and stops the pool); a worker
    # dying of it mid-batch would only turn the interrupt into a broken pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    limit_blas_threads()
    try:  # an error here is raised by the first batch, not lost in a broken pool
        _worker_runner = build_runner(model_bytes, sha256, spec, physics, point_names)
    except Exception as e:  # noqa: BLE001 - reported to the parent
        _worker_error = e


def _worker_run(kind: str, data: np.ndarray, record_every: int, worlds: Sequence | None) -> BatchResult:
    if _worker_error is not None:
        raise _worker_error
    assert _worker_runner is not None
    return _worker_runner.run(kind, data, record_every, worlds)


def chunk_bounds(n_episodes: int, workers: int) -> np.ndarray:
    """Where a batch of ``n_episodes`` is cut for ``workers`` workers: chunk k is
    episodes ``bounds[k]:bounds[k + 1]``. Several chunks per worker balance episodes
    that stop early at a fall."""
    n_chunks = min(n_episodes, workers * 4)
    return np.linspace(0, n_episodes, n_chunks + 1).astype(int)


class Simulator:
    """Evaluates batches of episodes of one task's :class:`EpisodeSpec`.

    ``workers``: processes to spread a batch over (default: all cores; 1 = in this
    process). Results are bit-identical for any worker count. Use as a context manager
    or call :meth:`close` to stop the workers. ``physics.engine`` picks the engine
    (each worker builds its own: one ODE simulator or one MjModel per process).

    ``executor``: ``"local"`` (the worker processes above) or ``"ray"``: ``workers``
    Ray actors (default: the cluster's CPUs), each holding one engine, on the cluster
    at ``ray_address`` (``"auto"``: the one ``ray start`` made on this machine; an
    ``"ip:port"``; None: the ``RAY_ADDRESS`` environment variable, else a Ray instance
    started on this machine). Every batch goes to the actors, and an actor that dies
    mid-batch has its episodes rerun: the results are those of ``"local"``, bit for bit
    (:mod:`evohum.distributed`, docs/ray.md).

    >>> import evohum, numpy as np
    >>> model = evohum.load_model()
    >>> spec = EpisodeSpec(groups=(JointGroup("knee", ("right_knee", "left_knee")),), n_slots=2, steps_per_slot=50, speed=0.27)
    >>> with Simulator(model, spec, workers=1) as sim:
    ...     result = sim.run_genomes(np.array([[[[0, 1], [1, 0]]]]))
    >>> int(result.steps[0]), bool(result.fell[0])
    (100, False)
    """

    def __init__(
        self,
        model: Model,
        spec: EpisodeSpec,
        physics: PhysicsConfig = PhysicsConfig(),
        *,
        workers: int | None = None,
        points: Sequence[str] | None = None,
        executor: str = "local",
        ray_address: str | None = None,
    ):
        self.model = model
        self.spec = spec
        self.physics = physics
        self.point_names = list(model.reference_points) if points is None else list(points)
        for name in self.point_names:
            if name not in model.reference_points:
                close = difflib.get_close_matches(name, list(model.reference_points), n=1)
                raise ValueError(f"unknown reference point {name!r}" + (f"; did you mean {close[0]!r}?" if close else ""))
        self.executor = check_executor(executor)
        if ray_address is not None and executor != "ray":
            raise ValueError(f"ray_address {ray_address!r} is for executor='ray' (this Simulator's is {executor!r})")
        if workers is not None and int(workers) < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self._local = _Runner(model, spec, physics, self.point_names)  # validates everything here
        self._pool: cf.ProcessPoolExecutor | None = None
        self._ray = None
        if self.executor == "ray":
            from .distributed import RayEpisodes

            self._ray = RayEpisodes(model, spec, physics, self.point_names, workers=workers, address=ray_address)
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
            if not wait:
                for process in list(getattr(pool, "_processes", {}).values()):
                    process.terminate()
            pool.shutdown(wait=wait, cancel_futures=True)

    def _get_pool(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            # fork needs no re-import of the caller's __main__ (scripts without an
            # `if __name__ == "__main__"` guard work); it is only safe while this
            # process has a single thread, so otherwise forkserver.
            single = threading.active_count() == 1 and "fork" in mp.get_all_start_methods()
            self._pool = cf.ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=mp.get_context("fork" if single else "forkserver"),
                initializer=_worker_init,
                initargs=(pickle.dumps(self.model), self.model.sha256, self.spec, self.physics, self.point_names),
            )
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
                raise TypeError(f"a world should be None or an evohum.perturb.World, got {type(w).__name__}")
        return worlds

    # -- running -------------------------------------------------------------------------
    def run_genomes(self, genomes, *, record_every: int = 0, worlds: Sequence | None = None) -> BatchResult:
        """Simulate genomes ``(E, n_groups, L, 2)`` (or one ``(n_groups, L, 2)``).

        ``worlds``: one :class:`evohum.perturb.World` (or None: the nominal world) per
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
        if self.executor == "ray":
            if self._ray is None:
                raise RuntimeError("this Simulator is closed")
            return self._ray.run(kind, data, record_every, worlds)
        if self.workers == 1 or len(data) == 1:
            return self._local.run(kind, data, record_every, worlds)
        bounds = chunk_bounds(len(data), self.workers)
        pool = self._get_pool()
        try:
            futures = [pool.submit(_worker_run, kind, data[a:b], record_every, None if worlds is None else worlds[a:b])
                       for a, b in zip(bounds[:-1], bounds[1:])]
            parts = [f.result() for f in futures]
        except cf.process.BrokenProcessPool as e:
            self._pool = None
            raise WorkerError(
                "a simulation worker process died (killed, out of memory or crashed); "
                "the batch was not completed. Re-run, or use workers=1 to see the error in this process"
            ) from e
        return BatchResult.concatenate(parts)
