"""Shared fixtures. Keep stage-specific fixtures in the stage's test module."""
from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

# one BLAS thread per test process: the suite runs on 2 cores
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
