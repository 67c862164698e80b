"""Shared test setup. The tests follow the package's layout, one folder per pipeline stage (aggregates/,
deposition/, microstructure/, meshing/, fem/, study/, analysis/, experiments/); the builders they share are
the helper modules beside this file (_meshes, _fe_meshes, _study_fakes, _pile_compare, deposit_sets), on the
import path because this file's folder is; the frozen reference implementation is reference/. Keep
stage-specific fixtures in the stage's test module."""
from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

# one BLAS thread per test process: the suite runs on 2 cores
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
