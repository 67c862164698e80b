"""Fast fake stages for the runner tests (no physics), injected through the StageTable.

They use the real AggregateSet/Packing/Mesh dataclasses and codecs, so caching
round trips are exercised. Every call appends "<stage> <key info>" to a log
file (when given), so tests can count what ran, across processes.
"""
from __future__ import annotations

import fcntl
import functools
import time
from dataclasses import dataclass

import numpy as np
import shapely

from pfcmc.aggregates.aggregate_set import AggregateSet
from pfcmc.errors import DepositionError
from pfcmc.meshing.mesher import Mesh
from pfcmc.deposition.packing import DepositionDiagnostics, Packing
from pfcmc.study import stages as real


def _log(path, line):
    if path is None:
        return
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        f.write(line + "\n")


def fake_generate(params, seed, log=None, sleep=0.0):
    rng = np.random.default_rng(seed)
    w, h = params["box"]
    n = 6 + params["replicate"]
    size = rng.uniform(4.0, 12.0, n)
    x = rng.uniform(10, w - 10, n)
    y = np.sort(rng.uniform(10, h - 10, n))
    verts = [np.array([[xi - s / 2, yi - s / 2], [xi + s / 2, yi - s / 2], [xi + s / 2, yi + s / 2],
                       [xi - s / 2, yi + s / 2]]) for xi, yi, s in zip(x, y, size)]
    _log(log, f"generate {params['replicate']}")
    if sleep:
        time.sleep(sleep)
    return AggregateSet(tuple(verts), size, np.zeros(n, int), (w, h), rng.uniform(0.05, 0.2, n),
                        rng.uniform(1.0, 2.5, n))


def fake_deposit(aggs, params, seed, log=None, sleep=0.0, fail_friction=None, unsettled_friction=None):
    params = params["deposition"]
    _log(log, f"deposit {params['friction']} {params['drop_height']}")
    if sleep:
        time.sleep(sleep)
    if fail_friction is not None and params["friction"] == fail_friction:
        raise DepositionError(f"fake pile too short at friction {params['friction']}")
    # squash heights: more friction -> looser (less squashed) pile; drop height compacts
    k = 0.3 + 0.5 * params["friction"] / (1 + params["friction"]) - 0.005 * params["drop_height"]
    polys = tuple(v * np.array([1.0, k]) for v in aggs.vertices)
    ww, wh = params["window"]
    diag = DepositionDiagnostics(steps=10, simulated_time=0.1, dt=0.01, max_overlap=0.0,
                                 residual_speed=0.0, settled=params["friction"] != unsettled_friction)
    return Packing(polys, np.arange(len(polys)), (0.0, 0.0, ww, wh), params["film"], params["box"][0], diag,
                   size=aggs.size, AI=aggs.AI, FI=aggs.FI)


@dataclass(frozen=True)
class FakeMetrics:
    AV: float
    n: int

    def scalars(self):
        return {"AV": (self.AV, "%", "air voids"), "CN": (2.0 + self.n / 10, "1", "coordination number"),
                "n_aggregates": (float(self.n), "1", "aggregates"), "extra_metric": (1.5, "mm", "an extra one")}


def fake_measure(packing, params, log=None):
    _log(log, "measure")
    ids, polys = packing.window_polygons()
    a = shapely.union_all(polys).area if polys else 0.0
    win = packing.window_polygon().area
    return FakeMetrics(AV=100.0 * (1 - a / win), n=len(polys))


def fake_mesh(packing, params, log=None, fail=False):
    _log(log, "mesh")
    if fail:
        from pfcmc.errors import MeshError

        raise MeshError("fake: nothing connects top to bottom")
    x0, y0, x1, y1 = packing.window
    pts = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    n = packing.n
    return Mesh(points=pts, triangles=np.array([[0, 1, 2], [0, 2, 3]]), phase=np.array([0, 1], np.int8),
                particle=np.array([0, -1]), window=packing.window, info={"n": n})


#: the sigmoid of fake_solve(master=True): log10 |E*| = 1.2 + 2.6 / (1 + exp(-0.9 - 0.55 log10 f)), MPa
FAKE_SIGMOID = (1.2, 2.6, -0.9, -0.55)


def fake_solve(mesh, frequencies, params, log=None, master=False, group_sensitive=False):
    _log(log, "solve " + " ".join(f"{f:g}" for f in frequencies))
    n = mesh.info["n"]
    out = []
    # like the sweep, whose value at one frequency depends on the others of its group within its tolerance
    group = 1.0 + 1e-7 * (len(frequencies) + sum(frequencies)) if group_sensitive else 1.0
    for f in frequencies:
        if master:  # a mixture-like master curve, scaled by the window's stone count
            d, a, b, g = FAKE_SIGMOID
            E = 10 ** (d + a / (1 + np.exp(b + g * np.log10(f)))) * (1 + 0.01 * n)
        else:
            E = 1000.0 * (1 + np.log10(f)) * (1 + 0.01 * n)
        rec = {"E_abs": E * group, "phase_angle": 30.0 - f,
               "particle_stress": None}
        if params.get("fields"):
            rec["particle_stress"] = np.linspace(0.0, 1.0, n) * f
        out.append(rec)
    return out


def fake_floating(metrics, particle_stress):
    return 100.0 * float(np.mean(np.asarray(particle_stress) < 0.05))


def fake_table(log=None, sleep=0.0, fail_friction=None, picture=False, fail_mesh=False,
               gen_sleep=0.0, unsettled_friction=None, master=False, group_sensitive=False) -> real.StageTable:
    P = functools.partial
    return real.StageTable(
        generate=real.Stage("generate", P(fake_generate, log=log, sleep=gen_sleep), real.encode_aggregates, real.decode_aggregates),
        deposit=real.Stage("deposit", P(fake_deposit, log=log, sleep=sleep, fail_friction=fail_friction,
                                        unsettled_friction=unsettled_friction),
                           real.encode_packing, real.decode_packing),
        measure=real.Stage("measure", P(fake_measure, log=log)),
        mesh=real.Stage("mesh", P(fake_mesh, log=log, fail=fail_mesh), real.encode_mesh, real.decode_mesh),
        solve=real.Stage("solve", P(fake_solve, log=log, master=master, group_sensitive=group_sensitive),
                         real.encode_solve, real.decode_solve),
        geometry=real.geometry_real,
        scalars=real.scalars_real,
        mechanical_floating=fake_floating,
        picture=real.picture_real if picture else None,
        deposit_scalars=real.deposit_scalars_real,
        resolve=real.resolve_real,  # the real stages' keys, so that plans without a stage table agree
    )


def fake_table_master() -> real.StageTable:
    """Windows that follow a known master curve (for the CLI tests of master-curve studies)."""
    return fake_table(master=True)


def fake_table_troubled() -> real.StageTable:
    """Frictionless piles fail, piles at friction 0.7 hit the time cap unsettled (for the CLI tests)."""
    return fake_table(fail_friction=0.0, unsettled_friction=0.7)


def study_dict(**over):
    d = {
        "name": "fake",
        "seed": 7,
        "replicates": 2,
        "deposition": {"box": [60.0, 120.0], "window": [60.0, 40.0]},
        "fem": {"preset": "draft", "frequencies": [4.0, 10.0]},
        "parameters": {"method": "grid", "values": {"deposition.friction": [0.0, 0.4, 0.7],
                                                    "deposition.drop_height": [0.0, 10.0]}},
    }
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(d.get(k), dict) and k != "parameters":
            d[k] = {**d[k], **v}
        else:
            d[k] = v
    return d


def strip(ds):
    """The dataset without wall times and the git commit (what may differ between runs)."""
    ds = ds.drop_vars([v for v in ds.data_vars if v.startswith("time_")])
    ds.attrs = {k: v for k, v in ds.attrs.items() if k != "git_commit"}
    return ds


def no_attrs(ds):
    """A copy of the dataset without any attributes, its own or its variables' (``Dataset.drop_attrs`` of
    newer xarray)."""
    ds = ds.copy()
    ds.attrs = {}
    for v in ds.variables.values():
        v.attrs = {}
    return ds


def read_log(path):
    try:
        return open(path).read().split("\n")[:-1]
    except FileNotFoundError:
        return []


def _deposit_or_die(aggs, params, seed):
    """fake_deposit, but the worker process dies (as killed for memory) on piles at friction 0.7."""
    import os

    if params["deposition"]["friction"] == 0.7:
        os._exit(137)
    return fake_deposit(aggs, params, seed)


def fake_table_killer() -> real.StageTable:
    """A stage table whose deposit kills its worker process on friction 0.7 (for the cluster tests)."""
    return fake_table().replaced(deposit=real.Stage("deposit", _deposit_or_die, real.encode_packing,
                                                    real.decode_packing))
