"""The search layer: genomes, their operators, and the search algorithms (the paper's
generational GA and next-ascent hill climbing, CMA-ES from pycma, MAP-Elites on a pyribs
archive), behind one ask/tell interface with checkpointable state and a registry of them by
name. Nothing here knows about physics or tasks: a search is handed fitness values (and,
for an archive, the evaluations' task metrics)."""

from evohum.search import genome, operators
from evohum.search.base import Descriptor, SearchAlgorithm, SearchProblem
from evohum.search.cmaes import CMAES
from evohum.search.ga import GeneticAlgorithm
from evohum.search.hillclimb import NextAscentHillClimber
from evohum.search.mapelites import MapElites
from evohum.search.options import CMAESOptions, GAOptions, HillClimbOptions, MapElitesOptions
from evohum.search.record import HISTORY_FIELDS, SearchRecord, Summary
from evohum.search.registry import algorithm_names, get_algorithm, register

__all__ = ["genome", "operators", "GeneticAlgorithm", "NextAscentHillClimber", "CMAES", "MapElites", "GAOptions",
           "HillClimbOptions", "CMAESOptions", "MapElitesOptions", "HISTORY_FIELDS", "SearchRecord", "Summary",
           "SearchAlgorithm", "SearchProblem", "Descriptor", "register", "get_algorithm", "algorithm_names"]
