"""The search layer: genomes, their operators, the generational GA and next-ascent hill
climbing, behind one ask/tell interface with checkpointable state. Nothing here knows
about physics or tasks: a search is handed fitness values."""

from evohum.search import genome, operators
from evohum.search.ga import GeneticAlgorithm
from evohum.search.hillclimb import NextAscentHillClimber
from evohum.search.options import GAOptions, HillClimbOptions
from evohum.search.record import HISTORY_FIELDS, SearchRecord, Summary

__all__ = ["genome", "operators", "GeneticAlgorithm", "NextAscentHillClimber", "GAOptions", "HillClimbOptions",
           "HISTORY_FIELDS", "SearchRecord", "Summary"]
