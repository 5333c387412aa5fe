"""Shared fixtures: the packaged model and a small episode spec (cheap to simulate)."""

import numpy as np
import pytest

import evohum


@pytest.fixture(scope="session")
def model():
    return evohum.load_model()


@pytest.fixture(scope="session")
def arm_spec():
    """Shoulder pitch and knee groups, mirrored, 1 s episodes of 10 slots."""
    return evohum.EpisodeSpec(
        groups=(
            evohum.JointGroup("arm", ("right_shoulder_pitch", "left_shoulder_pitch")),
            evohum.JointGroup("knee", ("right_knee", "left_knee")),
        ),
        n_slots=10,
        steps_per_slot=100,
        speed=0.27 * 4,
        fall_on_contact=("torso",),
    )


def with_joint_effort(model, joint: str, effort: float):
    """``model`` with one joint's URDF ``<limit effort>`` set to ``effort`` (N m)."""
    import re

    from evohum.physics.model import Model

    text, n = re.subn(rf'(<joint name="{re.escape(joint)}".*?effort=")[0-9.]+(")',
                      lambda m: f"{m.group(1)}{effort!r}{m.group(2)}", model.urdf_text, count=1, flags=re.S)
    assert n == 1, f"no effort limit of joint {joint!r} in the URDF"
    return Model(None, model.companion, urdf_text=text, name=model.name)


def random_genomes(rng, n, n_groups=2, length=4, n_slots=10):
    out = np.zeros((n, n_groups, length, 2), dtype=np.int64)
    for e in range(n):
        for g in range(n_groups):
            times = np.concatenate([[0], rng.choice(np.arange(1, n_slots), length - 1, replace=False)])
            out[e, g, :, 0] = times
            out[e, g, :, 1] = rng.integers(0, 2, length)
    return out


def wait_for_history_rows(out, rows: int = 4, timeout: float = 120.0) -> None:
    """Wait until a run under way in ``out`` has written ``rows`` lines of history.csv
    (the header and rows - 1 checkpointed generations), to interrupt it there."""
    import time

    deadline = time.time() + timeout
    while time.time() < deadline:
        history = out / "history.csv"
        if history.exists() and len(history.read_text().splitlines()) >= rows:
            return
        time.sleep(0.05)


def run_interrupted_then_resumed(experiment, monkeypatch, after_saves: int) -> None:
    """Run ``experiment()`` (a fresh :class:`~evohum.run.experiment.Experiment` each call)
    until its ``after_saves``-th checkpoint is written, stop it there as Ctrl-C would,
    then resume a fresh one to the end: the run a resumed one must equal."""
    from evohum.run.experiment import Experiment

    saves, original = [], Experiment.save_checkpoint

    def save_then_stop(self):
        original(self)
        saves.append(1)
        if len(saves) == after_saves:
            raise KeyboardInterrupt

    monkeypatch.setattr(Experiment, "save_checkpoint", save_then_stop)
    with pytest.raises(KeyboardInterrupt):
        experiment().run(progress=False)
    monkeypatch.setattr(Experiment, "save_checkpoint", original)
    experiment().run(resume=True, progress=False)


def short_kick_batch(n: int, seed: int = 4):
    """kick-v1 in 2 s with a 0.5 s hold, its physics and spec, and ``n`` quiet genomes
    (6 genes): episodes in which the ball is often touched, for determinism tests."""
    from evohum.physics.config import PhysicsConfig
    from evohum.search.genome import quiet_genome
    from evohum.tasks import get_task

    task = get_task("kick")({"duration": 2.0, "hold_seconds": 0.5})
    physics = PhysicsConfig.from_dict(task.physics_defaults)
    spec = task.episode_spec(physics.dt)
    rng = np.random.default_rng(seed)
    genomes = np.stack([quiet_genome(rng, len(spec.groups), 6, spec.n_slots, 0.2) for _ in range(n)])
    return task, physics, spec, genomes
