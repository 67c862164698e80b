"""Stage A, the aggregates: gradation, stone shapes, placement in the box, the generator, shape fitting.

``generator.generate(params, seed) -> AggregateSet``; :class:`AggregateSet` (aggregate_set) is the stage's
output type. Units: mm.
"""
from .aggregate_set import AggregateSet

__all__ = ["AggregateSet"]
