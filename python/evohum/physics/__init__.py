"""The physics layer: the robot model (URDF and companion), the chromosome decoder, the
engines (ODE's C++ core, MuJoCo), perturbed worlds, the :class:`Scenario` that holds one
task's episodes on one robot and physics, and the :class:`Simulator` that runs
batches of episodes on worker processes or a Ray cluster."""

from evohum.physics.config import ENGINES, PhysicsConfig, ode_info
from evohum.physics.decoding import GenomeDecoder, decode_chromosome
from evohum.physics.model import Model, ReferencePoint, load_model
from evohum.physics.scenario import Scenario, scaled_efforts
from evohum.physics.simulator import Simulator
from evohum.physics.spec import BatchResult, EpisodeSpec, JointGroup, Prop

__all__ = ["ENGINES", "PhysicsConfig", "ode_info", "GenomeDecoder", "decode_chromosome", "Model", "ReferencePoint",
           "load_model", "Scenario", "scaled_efforts", "Simulator", "BatchResult", "EpisodeSpec", "JointGroup", "Prop"]
