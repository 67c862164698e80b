"""Post-processing of finished studies.

Input is the study runner's :class:`xarray.Dataset` (layout: dims ``set``,
``replicate``, ``frequency``, ``particle``; see :mod:`pfcmc.analysis.data`).
Every function here is a pure function of that Dataset (or of plain arrays)
and explicit parameters; randomness (bootstraps) only through a ``seed`` /
``numpy.random.Generator`` argument.

Modules
-------
data           selection helpers (done samples, varied parameters, labels)
regression     per-frequency linear fits with CI, R^2, p; multivariate lstsq
distributions  normal / lognormal / Weibull / gamma fits ranked by AIC, KS, AD
reliability    P_f with Clopper-Pearson interval, beta index, convergence
sensitivity    variance-based first-order indices and SALib's delta method
lab            laboratory |E*| table of the paper (default calibration target)
calibration    agreement ranking and quadratic response surface over (Phi, DH)
synthetic      synthetic Datasets with known answers (tests, notebook demo)
"""
from __future__ import annotations
