"""The fuzz targets: one harness per file evohum reads, each a function of one input.

A harness writes its input where the reader expects a file (a private temporary
directory per process), calls the reader through its public path, and then uses what
was read as a run would. It returns when the input works or is refused with an error
evohum raised on purpose (:func:`evohum.fuzz.check.deliberate`); it raises
:class:`~evohum.fuzz.check.Finding` (or lets the bare exception through) otherwise.
"""

from __future__ import annotations

import atexit
import functools
import json
import shutil
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from evohum.analysis.study.spec import load_spec
from evohum.fileio import read_json_file
from evohum.fuzz.check import Finding, deliberate
from evohum.physics.config import PhysicsConfig
from evohum.physics.decoding import GenomeDecoder
from evohum.physics.model import default_model_path, load_model
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.physics.spec import EpisodeSpec, JointGroup
from evohum.run.experiment import Experiment
from evohum.run.options import config_dict, resolve_config
from evohum.run.replay import differences, open_best
from evohum.rundir import BEST, CONFIG
from evohum.search.genome import from_json, validate_genome
from evohum.search.registry import GA, HC
from evohum.tasks import get_task

__all__ = ["Target", "TARGETS", "run_one", "seed_inputs", "REPO"]

#: The source checkout (the shipped files the corpora are seeded with).
def _checkout() -> Path:
    """The evohum checkout whose shipped files seed the corpora and whose tests/fuzz holds
    the saved inputs: the source tree this module lives in, else the working directory
    (an installed evohum run from its checkout, as the tests and CI do)."""
    for root in (Path(__file__).resolve().parents[3], Path.cwd()):
        if (root / "tests" / "fuzz").is_dir() and (root / "examples").is_dir():
            return root
    return Path.cwd()


REPO = _checkout()

#: Genome dtypes the raw genome input can carry (byte 1 chooses).
_DTYPES = (np.int64, np.int32, np.int16, np.int8, np.uint8, np.uint64, np.float64, np.bool_)


@dataclass(frozen=True)
class Target:
    """A fuzz target: ``one_input(data)`` runs the reader on ``data``; ``seeds`` are the
    shipped files its corpus starts from (paths relative to the checkout)."""

    name: str
    what: str
    one_input: Callable[[bytes], None]
    seeds: tuple[str, ...]


@functools.lru_cache(maxsize=None)
def _workdir() -> Path:
    path = Path(tempfile.mkdtemp(prefix="evohum-fuzz-"))
    atexit.register(shutil.rmtree, path, True)
    return path


@functools.lru_cache(maxsize=None)
def _model():
    return load_model()


def _write(name: str, data: bytes) -> Path:
    path = _workdir() / name
    path.write_bytes(data)
    return path


def _refused(error: BaseException) -> None:
    """Return if ``error`` is a deliberate refusal, else raise it (a finding)."""
    if not deliberate(error):
        raise error


def _finite(what: str, values) -> None:
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise Finding(f"{what}: a non-finite value leaked through: {arr[~np.isfinite(arr)][:3].tolist()}")


# -- the robot model ------------------------------------------------------------------------

def _simulate_briefly(model) -> None:
    """Build the ODE world of ``model`` and run one short episode moving its first
    joint: a model that loads must simulate to finite numbers."""
    spec = EpisodeSpec(groups=(JointGroup("fuzz", (model.joint_names[0],)),), n_slots=2, steps_per_slot=20,
                       speed=0.27, stop_at_fall=False)
    physics = PhysicsConfig(settle_time=0.01)
    with Simulator(model, spec, physics, workers=1, points=()) as sim:
        result = sim.run_genomes(np.array([[[[0, 1], [1, 0]]]], dtype=np.int64))
    _finite("final joint angles", result.final_q)
    _finite("final link poses", result.final_links)


def fuzz_urdf(data: bytes) -> None:
    """A URDF (beside the packaged companion, as ``robot.urdf`` + ``robot.json``),
    loaded with :func:`load_model`, then built into an ODE world and simulated."""
    companion = json.loads(default_model_path().read_text())
    companion["urdf"] = "robot.urdf"
    _write("robot.json", json.dumps(companion).encode())
    path = _write("robot.urdf", data)
    try:
        model = load_model(path)
    except Exception as e:  # noqa: BLE001 - judged by _refused
        return _refused(e)
    if model.joint_names:
        try:
            _simulate_briefly(model)
        except Exception as e:  # noqa: BLE001
            return _refused(e)


def fuzz_model_json(data: bytes) -> None:
    """A model companion JSON (naming the packaged URDF), loaded with :func:`load_model`;
    its arrays must be finite."""
    urdf = _workdir() / "hoap1.urdf"
    if not urdf.exists():
        shutil.copy(default_model_path().parent / "hoap1.urdf", urdf)
    path = _write("companion.json", data)
    try:
        model = load_model(path)
    except Exception as e:  # noqa: BLE001
        return _refused(e)
    for name in ("standby", "kp", "kd"):
        _finite(f"model.{name}", getattr(model, name))
    _finite("model.mu", [model.mu])
    if not np.all((model.lower <= model.standby) & (model.standby <= model.upper)):
        raise Finding("a standby angle outside its joint range was accepted")


# -- run configurations and study specs -------------------------------------------------------

def fuzz_config(data: bytes) -> None:
    """A run configuration (``--config FILE``) read with ``read_json_file`` and resolved
    for handstand-v2 and limbo-v2; what resolves must round-trip through its dict."""
    path = _write(CONFIG, data)
    try:
        config = read_json_file(path)
    except Exception as e:  # noqa: BLE001
        return _refused(e)
    for task in ("handstand-v2", "limbo-v2"):
        task_cls = get_task(task)
        try:
            resolved = resolve_config(task_cls, config)
        except Exception as e:  # noqa: BLE001
            _refused(e)
            continue
        again = resolve_config(task_cls, json.loads(json.dumps(config_dict(resolved))))
        if config_dict(again) != config_dict(resolved):
            raise Finding(f"{task}: a resolved configuration does not round-trip through its JSON")


def fuzz_study(data: bytes) -> None:
    """A study spec (TOML, or JSON when it starts with ``{``) read with ``load_spec``,
    each variant's configuration resolved for each of its tasks."""
    suffix = ".json" if data.lstrip()[:1] == b"{" else ".toml"
    path = _write("study" + suffix, data)
    try:
        spec = load_spec(path)
        for variant in spec.variants:
            config = spec.variant_config(variant)
            for ref in spec.variant_tasks(variant):
                if ref.endswith(".py"):
                    continue  # task files are Python, trusted by design
                resolve_config(get_task(ref), config, population=spec.population, generations=spec.generations,
                               algorithm=spec.algorithm)
    except Exception as e:  # noqa: BLE001
        return _refused(e)


# -- saved genomes, checkpoints and genome arrays ---------------------------------------------

def fuzz_best(data: bytes) -> None:
    """A best.json or examples/ file opened as replay opens it (:func:`open_best`: the
    task and physics rebuilt), each genome read and checked against the rebuilt
    episode, and the differences from this evohum listed."""
    path = _write(BEST, data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            opened = open_best(path)
            spec = opened.task.episode_spec(opened.physics.dt)
            for name in opened.algorithms:
                validate_genome(opened.genome(name), spec.n_slots, n_groups=len(spec.groups))
            differences(opened.best, task=opened.task, task_file=opened.task_path, physics=opened.physics,
                        model=_model())
        except Exception as e:  # noqa: BLE001
            return _refused(e)


#: The configuration of the run whose checkpoint seeds the checkpoint corpus
#: (:func:`checkpoint_seed`): a checkpoint must match its run to be read further.
CHECKPOINT_RUN = {"task": "limbo-v2", "config": {"task": {"duration": 1.0}, GA: {"chromosome_length": 4, "population": 4,
                                                                                   "generations": 2},
                                                 HC: {"batch_size": 2, "population": 4, "generations": 2},
                                                 "run": {"seed": 1}}}


_EXPERIMENTS: dict[Path, Experiment] = {}


def _checkpoint_experiment(out: Path) -> Experiment:
    """The Experiment of :data:`CHECKPOINT_RUN` in ``out``, as it is before any load:
    kept between inputs while a load was refused before it changed the searches (its
    file, format or fingerprint), built again otherwise."""
    if out not in _EXPERIMENTS:
        _EXPERIMENTS[out] = Experiment(CHECKPOINT_RUN["task"], CHECKPOINT_RUN["config"], out=out, workers=1,
                                       model=_model())
    return _EXPERIMENTS[out]


def fuzz_checkpoint(data: bytes) -> None:
    """A checkpoint.json read as ``--resume`` reads it (:meth:`Experiment.load_checkpoint`
    of the run it was made by), then each unfinished search asked for its next genomes,
    which must be valid."""
    out = _workdir() / "run"
    out.mkdir(exist_ok=True)
    (out / "checkpoint.json").write_bytes(data)
    exp = _checkpoint_experiment(out)
    try:
        exp.load_checkpoint()
    except Exception as e:  # noqa: BLE001
        if "damaged checkpoint, it cannot be resumed" in str(e):
            _EXPERIMENTS.pop(out)  # the searches may hold part of the input
        return _refused(e)
    _EXPERIMENTS.pop(out)
    for track in exp.tracks.values():
        if not track.done:
            for genome in track.search.ask():
                validate_genome(genome, exp.spec.n_slots, n_groups=len(exp.spec.groups))


@functools.lru_cache(maxsize=None)
def _decoder() -> tuple[GenomeDecoder, EpisodeSpec]:
    task = get_task("limbo-v2")(None)
    scenario = Scenario.of_task(_model(), task)
    return GenomeDecoder(scenario), scenario.spec


def _check_references(refs: np.ndarray, spec: EpisodeSpec) -> None:
    model = _model()
    _finite("decoded references", refs)
    if refs.shape != (spec.n_steps, len(model.joint_names)):
        raise Finding(f"decoded references have shape {refs.shape}, expected {(spec.n_steps, len(model.joint_names))}")
    if np.any(refs < model.lower - 1e-12) or np.any(refs > model.upper + 1e-12):
        raise Finding("a decoded reference is outside its joint's range")


def fuzz_genome(data: bytes) -> None:
    """A genome passed through the API: byte 0 even, the rest is genome JSON read with
    :func:`from_json`; odd, byte 1 picks a dtype, byte 2 the length L and the rest is
    the array's bytes. What validates is decoded and must stay in the joint ranges."""
    decoder, spec = _decoder()
    n_groups = len(spec.groups)
    if not data:
        return
    try:
        if data[0] % 2 == 0:
            genome = from_json(json.loads(data[1:].decode("utf-8")), spec.n_slots)
            validate_genome(genome, spec.n_slots, n_groups=n_groups)
        else:
            if len(data) < 3:
                return
            dtype = np.dtype(_DTYPES[data[1] % len(_DTYPES)])
            length = 1 + data[2] % 40
            raw = data[3:]
            raw = raw[: len(raw) // dtype.itemsize * dtype.itemsize]
            flat = np.frombuffer(raw, dtype=dtype)
            if flat.size < n_groups * length * 2:
                flat = np.resize(flat, n_groups * length * 2) if flat.size else np.zeros(n_groups * length * 2, dtype)
            genome = validate_genome(flat[: n_groups * length * 2].reshape(n_groups, length, 2), spec.n_slots,
                                     n_groups=n_groups)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        return  # not JSON: the genome reader is never handed it
    except Exception as e:  # noqa: BLE001
        return _refused(e)
    _check_references(decoder(genome), spec)


TARGETS: dict[str, Target] = {t.name: t for t in (
    Target("urdf", "URDF model via load_model, then its ODE world built and simulated", fuzz_urdf,
           ("models/hoap1.urdf", "tests/fuzz/seeds/hoap1-min.urdf", "tests/cpp/data/not_a_box.urdf")),
    Target("model-json", "the model companion JSON via load_model", fuzz_model_json, ("models/hoap1.json",)),
    Target("config", "run configuration JSON (read_json_file + resolve_config)", fuzz_config,
           ("tests/fuzz/seeds/config-tiny.json", "tests/fuzz/seeds/config-full.json")),
    Target("study", "study spec TOML/JSON (load_spec + each variant's configuration)", fuzz_study,
           tuple(f"studies/{p.name}" for p in sorted((REPO / "studies").glob("*.toml")))),
    Target("best", "best.json / examples/ file (open_best: task and physics rebuilt, genomes checked)", fuzz_best,
           tuple(f"examples/{p.name}" for p in sorted((REPO / "examples").glob("*.json")))
           + ("tests/data/jump-handstand-v2.json", "tests/data/thrown-into-the-air.json")),
    Target("checkpoint", "checkpoint.json read by --resume, then the searches asked for genomes", fuzz_checkpoint,
           ("tests/fuzz/seeds/checkpoint.json", "tests/fuzz/seeds/checkpoint-start.json")),
    Target("genome", "genome arrays and genome JSON: validate_genome, from_json, the decoder", fuzz_genome,
           ("tests/fuzz/seeds/genome-limbo.json", "tests/fuzz/seeds/genome-raw.bin")),
)}


def seed_inputs(target: str) -> list[Path]:
    """The shipped files that seed ``target``'s corpus (those present in this checkout)."""
    return [REPO / s for s in TARGETS[target].seeds if (REPO / s).is_file()]


def run_one(target: str, data: bytes) -> None:
    """Run ``target``'s harness on one input (a finding raises)."""
    TARGETS[target].one_input(data)
