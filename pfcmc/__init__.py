"""pfcmc: Monte Carlo reliability studies of porous asphalt (PFC) 2D microstructures.

Pipeline (each stage a pure function of its inputs and parameters)::

    gradation, shapes, placement -> AggregateSet   pfcmc.generator.generate()
    deposit                      -> Packing        pfcmc.deposit.deposit()
    coating, metrics             -> Metrics        pfcmc.metrics.measure()
    mesh                         -> Mesh           pfcmc.mesh.mesh()
    materials, fem               -> Modulus        pfcmc.fem.solve()
    study (schema, runner, store)-> xarray.Dataset pfcmc.study.run()

Units: see :mod:`pfcmc.units` (mm, N, MPa, s).
"""
from __future__ import annotations

import logging
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("pfcmc")
except PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+unknown"

from .errors import (  # noqa: E402
    ConfigError,
    DepositionError,
    GeometryError,
    MeshError,
    PfcmcError,
    SolverError,
    StudyError,
)

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = [
    "__version__",
    "PfcmcError",
    "ConfigError",
    "GeometryError",
    "DepositionError",
    "MeshError",
    "SolverError",
    "StudyError",
]
