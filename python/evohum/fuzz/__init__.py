"""Fuzzing every file evohum reads (docs/guide/fuzzing.md).

One harness per reader (:data:`TARGETS`): the URDF model with its ODE world, the model
companion JSON, run configurations, study specs, best.json and examples/ files,
checkpoints and genome arrays. A harness passes when every input works or is refused
with an error evohum raised on purpose; ``evohum fuzz TARGET --runs N`` runs a
coverage-guided campaign with atheris, and the default test run replays the saved
corpus and crash inputs (tests/fuzz/) without it.
"""

from evohum.fuzz.check import Finding, deliberate
from evohum.fuzz.runner import campaign, corpus_dir, crash_dir, replay_inputs, saved_inputs
from evohum.fuzz.targets import TARGETS, Target, run_one, seed_inputs

__all__ = ["Finding", "deliberate", "TARGETS", "Target", "run_one", "seed_inputs", "campaign", "corpus_dir",
           "crash_dir", "replay_inputs", "saved_inputs"]
