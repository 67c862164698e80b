"""Study runner: YAML studies, parameter sets x replicates, resumable xarray/netCDF store.

Public API::

    from pfcmc.study import load_study, run, status
    ds = run("studies/quick.yaml", out_dir="results/quick", jobs=2)

Modules: :mod:`.schema` (pydantic study file), :mod:`.sampling` (parameter
sets), :mod:`.identity` (hashes, seeds), :mod:`.stages` (stage table),
:mod:`.cache` (stage cache, atomic files), :mod:`.store` (sample files,
Dataset), :mod:`.runner` (orchestration), :mod:`.figure` (summary figure).
"""
from __future__ import annotations

from .runner import plan, run, status
from .schema import Study, json_schema, load_study, parse_study
from .stages import Stage, StageTable, default_stages
from .store import open_dataset, sample_polygons

__all__ = ["run", "plan", "status", "Study", "load_study", "parse_study", "json_schema",
           "Stage", "StageTable", "default_stages", "open_dataset", "sample_polygons"]
