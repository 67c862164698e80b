"""Stage B, gravity deposition: the rigid-body engine (engine), the convex pieces of concave stones
(decompose) and the stage's output type :class:`Packing` (packing). Units: mm, s."""
from .packing import DepositionDiagnostics, Packing

__all__ = ["DepositionDiagnostics", "Packing"]
