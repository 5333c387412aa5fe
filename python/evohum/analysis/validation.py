"""Choosing a robot-ready run's best in validation worlds (docs/research/robot-ready.md, H-RR13).

A search scores its genomes in worlds of its own (the nominal one, its common or
per-genome perturbed worlds); a refinement moves a behaviour's margin in those worlds, and
which of two candidate bests transfers is what they cannot tell. **Validation worlds** are
held out from the search and from the robustness report alike: world k is drawn from
``[seed, VALIDATION_TAG, k]`` (the search's common worlds are ``[seed, RUN_WORLDS_TAG, k]``,
its per-genome ones are seeded by the genome's hash, the report's are ``[report_seed, k]``),
and each is played in both engines, so a candidate that holds only in ODE's contact model,
or only in MuJoCo's, scores low.

:func:`validate` replays one genome nominally and in the validation worlds in each engine;
:func:`choose` ranks candidates by what the report asks (the behaviour nominally, within
the efforts, and in the worlds of both engines): eligible first, then the larger of the
engines' smaller success share, then the larger mean share, then the later candidate.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from evohum.analysis.duty import above_rated, motor_duty
from evohum.analysis.robustness import ROBUST_SURVIVAL, hold_steps, replay_worlds
from evohum.fileio import atomic_write_json, read_json_file
from evohum.physics.engines import EngineUnavailable, other_engine
from evohum.physics.model import Model, load_model
from evohum.physics.perturb import default_kinds, draw
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.physics.torques import TorqueTrace
from evohum.run.replay import open_best

__all__ = ["VALIDATION_TAG", "SELECTION", "validation_worlds", "validate", "over_rated", "choose", "selection_key",
           "passes", "select_best"]

#: The second word of a validation world's seed ("VAL"), so that validation worlds are never
#: a search's common worlds (:data:`evohum.physics.perturb.RUN_WORLDS_TAG`) nor the report's.
VALIDATION_TAG = 0x56414C
#: A robot-ready run's record of its selection (in its directory).
SELECTION = "selection.json"


def validation_worlds(seed: int, count: int, model: Model, spec, physics, kinds: Sequence[str] | None = None) -> list:
    """The ``count`` validation worlds of run seed ``seed``: world k from
    ``[seed, VALIDATION_TAG, k]``, perturbing ``kinds`` (None: the report's default kinds)."""
    if count < 1:
        raise ValueError(f"validation worlds should be >= 1, got {count}")
    kinds = default_kinds(spec) if kinds is None else kinds
    base = [int(seed) & 0xFFFFFFFF, VALIDATION_TAG]
    return [draw(base + [k], model, spec, physics, kinds) for k in range(count)]


def validate(path: str | Path, algorithm: str, *, worlds: int = 10, seed: int = 0, hold_seconds: float = 5.0,
             model: Model | None = None, workers: int | None = None) -> dict:
    """``algorithm``'s genome of a best.json judged in validation worlds, by the task's
    own rule (:meth:`~evohum.tasks.Task.judged`: no search margins): nominally in its own
    engine, and in ``worlds`` validation worlds (:func:`validation_worlds` of ``seed``) in
    that engine and in the other one (never the other engine's nominal world, which the
    robustness report's plain ``sendable`` judges).

    Returns ``verdict`` (the task's first verdict, or ``"survived"``), ``nominal`` (it holds
    in the nominal world), ``torque_feasible`` (the nominal motion within the efforts),
    ``fitness`` (nominal) and ``shares`` (engine -> the share of the validation worlds in
    which the behaviour holds through the episode and a ``hold_seconds`` hold). An other
    engine that is not installed is left out, and named in ``skipped``."""
    opened = open_best(path, algorithms=[algorithm])
    task, physics = opened.task.judged(), opened.physics
    model = model if isinstance(model, Model) else load_model(model)
    scenario = Scenario.of_task(model, task, physics)
    drawn = validation_worlds(seed, worlds, model, scenario.spec, physics)
    verdict = task.verdicts[0] if task.verdicts else "survived"
    extra = hold_steps(task, physics, hold_seconds)
    genome = {algorithm: opened.genome(algorithm)}
    out: dict = {"file": str(path), "algorithm": algorithm, "verdict": verdict, "worlds": worlds, "seed": seed,
                 "shares": {}, "skipped": {}}
    assessed = replay_worlds(scenario, task, model, genome, [None, *drawn], extra, workers)[algorithm]
    out.update(nominal=bool(assessed[0][verdict]), torque_feasible=bool(assessed[0]["torque_feasible"]),
               fitness=float(assessed[0]["fitness"]))
    out["shares"][physics.engine] = float(np.mean([w[verdict] for w in assessed[1:]]))
    other = other_engine(physics.engine)
    try:  # its perturbed worlds only: the other engine's nominal world stays the report's, unseen
        assessed = replay_worlds(scenario.replace(physics=replace(physics, engine=other)), task, model, genome,
                                 drawn, extra, workers=1)[algorithm]
        out["shares"][other] = float(np.mean([w[verdict] for w in assessed]))
    except EngineUnavailable as e:
        out["skipped"][other] = str(e)
    return out


def over_rated(path: str | Path, algorithm: str, *, hold_seconds: float, effort_scale: float = 1.0,
               model: Model | None = None) -> dict[str, dict]:
    """The joints whose RMS torque over the last ``hold_seconds`` (s) of ``algorithm``'s
    nominal episode in a best.json is above their probable rated torque on motors
    ``effort_scale`` x the HOAP-1's (:func:`~evohum.analysis.duty.motor_duty`: joint ->
    its duty). The episode is the one the file's own run recorded (its torques.csv), replayed
    with every step's torque."""
    opened = open_best(path, algorithms=[algorithm])
    model = model if isinstance(model, Model) else load_model(model)
    with Simulator(Scenario.of_task(model, opened.task, opened.physics), workers=1) as sim:
        rec = sim.run_genomes(opened.genome(algorithm)[None], record_every=1).recordings[0]
    # step 0 is the start (no torque before it), as in the run's torques.csv
    trace = TorqueTrace(time=rec["time"][1:], joint_names=list(model.joint_names), torque=rec["torque"][1:],
                        effort=model.effort)
    return above_rated(motor_duty(trace, hold_seconds, effort_scale))


def selection_key(entry: dict) -> tuple[bool, float, float]:
    """How :func:`choose` ranks a :func:`validate` entry (larger is better): eligible (the
    behaviour nominally and within the efforts, and, where the entry holds ``over_rated``
    (the joints :func:`over_rated` names), no joint above its rated torque), the smaller of
    its engines' shares, their mean."""
    shares = list(entry["shares"].values())
    eligible = entry["nominal"] and entry["torque_feasible"] and not entry.get("over_rated")
    return (bool(eligible), float(min(shares)), float(np.mean(shares)))


def choose(entries: Sequence[dict]) -> int:
    """The index of the best of :func:`validate` entries by :func:`selection_key`; on a
    tie, the later one (a later stage has refined further)."""
    if not entries:
        raise ValueError("choose needs at least one candidate")
    keys = [selection_key(e) for e in entries]
    return max(range(len(entries)), key=lambda i: (keys[i], i))


def passes(entry: dict, bar: float = ROBUST_SURVIVAL) -> bool:
    """Whether a :func:`validate` entry meets the validation's bar: its behaviour
    nominally and within the efforts, and in at least ``bar`` of the validation worlds of
    each engine (by default :data:`~evohum.analysis.robustness.ROBUST_SURVIVAL`, the
    share a sendable best holds in the report's worlds)."""
    eligible, weakest, _ = selection_key(entry)
    return eligible and weakest >= bar


def select_best(candidates: dict[str, tuple[str | Path, str]], *, worlds: int, seed: int, record: Path,
                workers: int | None = None, say: Callable[[str], None] = print,
                duty: dict | None = None) -> dict:
    """Validate each candidate (name -> its best.json and the algorithm whose genome it is,
    in stage order) and choose one (:func:`choose`). Returns the selection (the worlds,
    the seed, the ``chosen`` name and each candidate's entry), written atomically to
    ``record``; a candidate already in ``record`` (same worlds and seed) is not replayed
    again, so a resumed run, or a retry that adds candidates, validates only the new ones
    (the record keeps the entries this choice does not take, ``validated_earlier``, for a
    resumed run's later attempts).

    ``duty``: the keywords of :func:`over_rated` but the path (``hold_seconds``,
    ``effort_scale``); with it each entry also holds ``over_rated``, its joints above their
    rated torque, and the choice and the bar ask for none (H-RR22). Without it no entry
    holds ``over_rated``, also one a plan with the duty recorded (its shares are the same)."""
    old = read_json_file(record, "selection") if record.exists() else {}
    known = ({c["stage"]: c for c in old.get("candidates", []) + old.get("validated_earlier", [])}
             if (old.get("worlds"), old.get("seed")) == (worlds, seed) else {})
    new = [name for name in candidates if name not in known]
    if new:
        say(f"choosing the best of {', '.join(candidates)} in {worlds} validation worlds per engine "
            "(never the search's nor the report's)")
    model = load_model() if new else None
    entries = []
    for name, (path, algorithm) in candidates.items():
        if name not in known:
            e = validate(path, algorithm, worlds=worlds, seed=seed, model=model, workers=workers)
            known[name] = {"stage": name, **{k: e.get(k) for k in ("nominal", "torque_feasible", "fitness", "shares")}}
        if duty is not None and "over_rated" not in known[name]:  # one nominal episode, so a record without it is kept
            model = load_model() if model is None else model
            known[name]["over_rated"] = sorted(over_rated(path, algorithm, model=model, **duty))
        if duty is None:  # a record made with the duty (reused by a plan without it): the duty is not this bar's
            known[name].pop("over_rated", None)
        entries.append(known[name])
    selection = {"worlds": worlds, "seed": seed, "chosen": list(candidates)[choose(entries)], "candidates": entries}
    earlier = [e for name, e in known.items() if name not in candidates]
    if earlier:  # validated for a later choice (a resumed run's later attempts): kept, so not replayed again
        selection["validated_earlier"] = earlier
    atomic_write_json(record, selection)
    return selection
