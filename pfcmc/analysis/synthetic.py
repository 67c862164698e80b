"""Synthetic study Datasets with known answers (tests and notebook demo).

The Dataset has exactly the study runner's layout (see
:mod:`pfcmc.analysis.data`). The generating model is stated here so that tests
can compare the analyses with it:

* metrics per sample, independent of each other and of the parameter set:
  ``AV ~ N(av_mean, av_sd)`` [%], ``ACL ~ N(acl_mean, acl_sd)`` [mm],
  ``theta_N ~ N(theta_mean, theta_sd)`` [degree]; ``CN = cn_intercept +
  cn_slope * AV + N(0, cn_sd)`` [1];
* modulus per sample and frequency f [Hz]:
  ``E = surface_f(Phi, DH) + sum_k slopes[k] * (x_k - mean_k) + N(0, noise_f)``
  [MPa] with ``surface_f = lab_mean_f * (1 + curvature * (((Phi - Phi*) /
  Phi_scale)^2 + ((DH - DH*) / DH_scale)^2))``: the misfit to the laboratory
  means is smallest at the known best pair ``best = (Phi*, DH*)``;
* per particle ``AI ~ N(ai_mean, ai_sd)``, ``FI ~ lognormal(fi_sigma,
  scale=fi_scale)``, ``size ~ U(1.18, 19)`` [mm], drawn once per replicate
  and repeated in every set (common random numbers, as the runner does), a random convex outline
  (ragged ``vertex_x/vertex_y`` as the study store writes them) in a
  100 x 150 mm window, and a gamma-distributed ``particle_stress`` [MPa].

Because the metrics do not depend on the set, every univariate fit of |E*| on
AV, ACL or theta_N has the stated slope as its expectation (the surface term
is independent noise for it).
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from ..errors import ConfigError
from .lab import paper_lab

VAR_ATTRS = {
    "AV": ("%", "air-void content"),
    "CN": ("1", "coordination number"),
    "FA": ("%", "floating aggregates"),
    "FA_mech": ("%", "mechanically floating aggregates"),
    "ACL": ("mm", "average contact length"),
    "theta_N": ("degree", "mean contact-normal orientation"),
    "fabric_anisotropy": ("1", "fabric anisotropy"),
    "fabric_direction": ("degree", "fabric principal direction"),
    "n_aggregates": ("1", "number of aggregates"),
    "n_contacts": ("1", "number of contacts"),
    "E_abs": ("MPa", "dynamic modulus |E*|"),
    "phase_angle": ("degree", "phase angle"),
    "particle_AI": ("1", "angularity index AI"),
    "particle_FI": ("1", "form index FI"),
    "particle_size": ("mm", "sieve size"),
    "particle_set": ("1", "parameter set of the particle"),
    "particle_replicate": ("1", "replicate of the particle"),
    "particle_aggregate": ("1", "index in the generated aggregate set"),
    "particle_stress": ("MPa", "mean stress in the particle"),
    "particle_vertex_start": ("1", "first vertex of the particle outline"),
    "particle_n_vertices": ("1", "vertices of the particle outline"),
    "vertex_x": ("mm", "outline vertex x"),
    "vertex_y": ("mm", "outline vertex y"),
}
for _n in ("xmin", "ymin", "xmax", "ymax"):
    VAR_ATTRS[f"window_{_n}"] = ("mm", f"microstructure window {_n}")
for _t in ("generate", "deposit", "measure", "mesh", "solve"):
    VAR_ATTRS[f"time_{_t}"] = ("s", f"wall time of stage {_t}")

STUDY_YAML = """\
name: synthetic
kind: study
seed: {seed}
grid:
  friction: {frictions}
  drop_height: {drop_heights}
replicates: {n_rep}
frequencies: {freqs}
"""


def synthetic_study(
    frictions=(0.0, 0.35, 0.40, 0.70),
    drop_heights=(0.0, 10.0, 15.0),
    n_replicates: int = 3,
    frequencies=(4.0, 10.0, 16.0),
    seed: int | np.random.Generator = 0,
    best=(0.45, 8.0),
    curvature: float = 0.15,
    scales=(0.35, 7.5),
    slopes=None,
    noise: float = 40.0,
    with_modulus: bool = True,
    n_particles: int = 40,
    av=(20.0, 2.0),
    cn=(6.0, -0.1, 0.3),
    acl=(1.5, 0.3),
    theta=(90.0, 8.0),
    ai=(0.1, 0.02),
    fi=(0.35, 1.4),
    failed=(),
    lab=None,
) -> xr.Dataset:
    """Build a synthetic study Dataset; see the module docstring for the model.

    Parameters
    ----------
    frictions, drop_heights : grid of (Phi [1], DH [mm]) parameter sets
    n_replicates : replicates per set
    frequencies : Hz; the laboratory means (``lab``, default the paper's) are
        interpolated linearly in log f to them
    best : (Phi*, DH*) minimising the misfit of the noise-free surface
    slopes : dict metric -> dE/dx [MPa per metric unit], default
        ``{"AV": -30, "ACL": 120, "theta_N": 2.0}``
    noise : sample noise sd [MPa]
    failed : iterable of (set index, replicate index) marked ``"failed"``
    """
    rng = np.random.default_rng(seed)
    if n_replicates < 1:
        raise ConfigError("n_replicates", n_replicates, ">= 1")
    slopes = {"AV": -30.0, "ACL": 120.0, "theta_N": 2.0} if slopes is None else dict(slopes)
    lab = paper_lab() if lab is None else lab
    fr_grid, dh_grid = np.meshgrid(np.asarray(frictions, float), np.asarray(drop_heights, float), indexing="ij")
    phi = fr_grid.ravel()
    dh = dh_grid.ravel()
    S, R = phi.size, int(n_replicates)
    F = np.asarray(frequencies, float)
    shape = (S, R)
    m = {
        "AV": rng.normal(av[0], av[1], shape),
        "ACL": rng.normal(acl[0], acl[1], shape),
        "theta_N": rng.normal(theta[0], theta[1], shape),
    }
    m["CN"] = cn[0] + cn[1] * m["AV"] + rng.normal(0.0, cn[2], shape)
    m["FA"] = rng.uniform(20.0, 40.0, shape)
    m["FA_mech"] = m["FA"] + rng.uniform(0.0, 5.0, shape)
    m["fabric_anisotropy"] = rng.uniform(0.05, 0.3, shape)
    m["fabric_direction"] = rng.normal(90.0, 10.0, shape)
    m["n_aggregates"] = rng.integers(80, 120, shape).astype(float)
    m["n_contacts"] = np.round(m["CN"] * m["n_aggregates"] / 2.0)
    means = {"AV": av[0], "ACL": acl[0], "theta_N": theta[0], "CN": cn[0] + cn[1] * av[0]}

    data_vars = {}
    for k, v in m.items():
        data_vars[k] = (("set", "replicate"), v)
    status = np.full(shape, "done", dtype=object)
    reason = np.full(shape, "", dtype=object)
    for s, r in failed:
        status[s, r] = "failed"
        reason[s, r] = "synthetic failure"
    for k in m:
        data_vars[k][1][status != "done"] = np.nan
    data_vars["status"] = (("set", "replicate"), status.astype(str))
    data_vars["reason"] = (("set", "replicate"), reason.astype(str))
    for t in ("generate", "deposit", "measure", "mesh", "solve"):
        data_vars[f"time_{t}"] = (("set", "replicate"), rng.uniform(0.1, 1.0, shape))

    if with_modulus:
        lab_mean = lab.mean_at(F)
        g = curvature * (((phi - best[0]) / scales[0]) ** 2 + ((dh - best[1]) / scales[1]) ** 2)
        surf = lab_mean[None, :] * (1.0 + g[:, None])  # (S, F)
        lin = np.zeros(shape) + sum(slopes[k] * (m[k] - means[k]) for k in slopes)  # (S, R)
        E = surf[:, None, :] + lin[:, :, None] + rng.normal(0.0, noise, (S, R, F.size))
        E[status != "done"] = np.nan
        data_vars["E_abs"] = (("set", "replicate", "frequency"), E)
        pa = 20.0 + 2.0 * np.log(F)[None, None, :] + rng.normal(0, 0.5, (S, R, F.size))
        pa[status != "done"] = np.nan
        data_vars["phase_angle"] = (("set", "replicate", "frequency"), pa)

    P = S * R * int(n_particles)
    data_vars["particle_set"] = (("particle",), np.repeat(np.arange(S), R * n_particles))
    data_vars["particle_replicate"] = (("particle",), np.tile(np.repeat(np.arange(R), n_particles), S))
    # common random numbers: replicate r has the same aggregates in every set
    rep_ai = rng.normal(ai[0], ai[1], (R, n_particles))
    rep_fi = fi[1] * rng.lognormal(0.0, fi[0], (R, n_particles))
    rep_size = rng.uniform(1.18, 19.0, (R, n_particles))
    data_vars["particle_aggregate"] = (("particle",), np.tile(np.arange(n_particles), S * R))
    data_vars["particle_AI"] = (("particle",), np.tile(rep_ai.ravel(), S))
    data_vars["particle_FI"] = (("particle",), np.tile(rep_fi.ravel(), S))
    data_vars["particle_size"] = (("particle",), np.tile(rep_size.ravel(), S))

    # outlines: one random convex k-gon per cell of a 5 x 8 grid over the window
    win = (0.0, 0.0, 100.0, 150.0)
    cols_, rows_ = 5, int(np.ceil(n_particles / 5))
    cw, ch = (win[2] - win[0]) / cols_, (win[3] - win[1]) / rows_
    vx, vy, nv = [], [], []
    for _ in range(S * R):
        for j in range(n_particles):
            k = int(rng.integers(7, 16))
            ang = np.sort(rng.uniform(0, 2 * np.pi, k))
            rad = 0.5 * min(cw, ch) * rng.uniform(0.6, 0.95)
            cx = win[0] + (j % cols_ + 0.5) * cw
            cy = win[1] + (j // cols_ + 0.5) * ch
            vx.append(cx + rad * np.cos(ang))
            vy.append(cy + rad * np.sin(ang))
            nv.append(k)
    nv = np.asarray(nv, np.int64)
    start = np.concatenate([[0], np.cumsum(nv)[:-1]])
    data_vars["particle_vertex_start"] = (("particle",), start)
    data_vars["particle_n_vertices"] = (("particle",), nv)
    data_vars["vertex_x"] = (("vertex",), np.concatenate(vx))
    data_vars["vertex_y"] = (("vertex",), np.concatenate(vy))
    data_vars["particle_stress"] = (("particle",), rng.gamma(2.0, 0.05, P))
    for k, nm in enumerate(("xmin", "ymin", "xmax", "ymax")):
        data_vars[f"window_{nm}"] = (("set", "replicate"), np.full(shape, win[k]))

    coords = {
        "set": np.arange(S),
        "replicate": np.arange(R),
        "frequency": ("frequency", F, {"units": "Hz", "long_name": "loading frequency"}),
        "friction": ("set", phi, {"units": "1", "long_name": "inter-particle friction Phi"}),
        "drop_height": ("set", dh, {"units": "mm", "long_name": "drop height DH"}),
    }
    ds = xr.Dataset(data_vars, coords=coords)
    for k, (u, ln) in VAR_ATTRS.items():
        if k in ds.variables:
            ds[k].attrs.update(units=u, long_name=ln)
    for k in ("status", "reason"):
        ds[k].attrs.update(units="", long_name=k)
    seed_attr = int(seed) if isinstance(seed, (int, np.integer)) else -1
    ds.attrs.update(
        study=STUDY_YAML.format(
            seed=seed_attr, frictions=list(map(float, frictions)), drop_heights=list(map(float, drop_heights)),
            n_rep=R, freqs=list(map(float, F)),
        ),
        pfcmc_version="synthetic",
        seed=seed_attr,
    )
    return ds
