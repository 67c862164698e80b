"""pfcmc: Monte Carlo reliability studies of porous asphalt (PFC) 2D microstructures.

The package is laid out by pipeline stage; each stage is a pure function of its inputs and parameters::

    aggregates/      gradation, shapes, placement -> AggregateSet   pfcmc.generate()
    deposition/      rigid-body engine            -> Packing        pfcmc.deposit()
    microstructure/  coating, contacts, metrics   -> Metrics        pfcmc.measure()
    meshing/         planar graph, gmsh mesher    -> Mesh           pfcmc.mesh()
    fem/             materials, |E*| solve        -> Modulus        pfcmc.solve()
    study/           schema, runner, store        -> xarray.Dataset pfcmc.study.run()
    analysis/, experiments/, report, plots/, cli/   post-processing and the command line
    bench/           benchmarks (nothing of the main path imports them)

The stage functions are importable from here (loaded on first use). Units: :mod:`pfcmc.units`
(mm, N, MPa, s).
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

#: the stage functions of the top-level API: name -> (module, attribute), imported on first use
_API = {
    "generate": ("pfcmc.aggregates.generator", "generate"),
    "deposit": ("pfcmc.deposition.engine", "deposit"),
    "measure": ("pfcmc.microstructure.metrics", "measure"),
    "mesh": ("pfcmc.meshing.mesher", "mesh"),
    "solve": ("pfcmc.fem.modulus", "solve"),
}


def __getattr__(name):
    if name in _API:
        import importlib

        mod, attr = _API[name]
        return getattr(importlib.import_module(mod), attr)
    if name == "study":
        import importlib

        return importlib.import_module("pfcmc.study")
    raise AttributeError(f"module 'pfcmc' has no attribute {name!r}")

__all__ = [
    "__version__",
    "generate",
    "deposit",
    "measure",
    "mesh",
    "solve",
    "PfcmcError",
    "ConfigError",
    "GeometryError",
    "DepositionError",
    "MeshError",
    "SolverError",
    "StudyError",
]
