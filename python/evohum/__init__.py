"""evohum: evolutionary behaviour acquisition for a simulated Fujitsu HOAP-1 humanoid.

A reproduction and extension of Aydemir & Iba, "Evolutionary Behavior Acquisition for
Humanoid Robots": a genetic algorithm over chromosomes of (transition time, transition
type) allele pairs evolves open-loop joint trajectories, simulated with ODE.

The package is layered (docs/architecture.md): ``parallel`` (worker pools, Ray),
``search`` (genome, operators, GA, hill climbing), ``physics`` (model, decoder,
engines, simulator), ``tasks``, ``viz``, ``run`` (experiments, run directories,
replay), ``analysis`` (studies, robustness, claims, statistics), ``diagnostics``
(bench, accuracy, torques) and ``cli``; each imports only the layers below it.

Public API::

    model = evohum.load_model()                    # the packaged HOAP-1
    q = evohum.decode_chromosome(times, types, n_slots=..., steps_per_slot=..., dt=..., speed=...)
    scenario = evohum.Scenario.of_task(model, evohum.tasks.get_task("handstand")())
    with evohum.Simulator(scenario) as sim:        # or Simulator(model, spec): an evohum.EpisodeSpec
        result = sim.run_genomes(genomes)          # evohum.BatchResult
"""

from evohum import tasks
from evohum._version import __version__
from evohum.parallel import WorkerError
from evohum.physics.config import PhysicsConfig
from evohum.physics.decoding import decode_chromosome
from evohum.physics.model import Model, ReferencePoint, load_model
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator, ode_info
from evohum.physics.spec import BatchResult, EpisodeSpec, JointGroup, Prop
from evohum.search import genome

__all__ = [
    "__version__",
    "BatchResult",
    "EpisodeSpec",
    "JointGroup",
    "Prop",
    "Model",
    "PhysicsConfig",
    "ReferencePoint",
    "Scenario",
    "Simulator",
    "WorkerError",
    "decode_chromosome",
    "genome",
    "tasks",
    "load_model",
    "ode_info",
]
