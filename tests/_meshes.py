"""Hand-built packings and meshes shared by the mesh, geometry and FE tests (not a test module)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
import skfem

from pfcmc.deposition.packing import DepositionDiagnostics, Packing
from pfcmc.meshing.mesher import Mesh

T = 0.06


DIAG = DepositionDiagnostics(steps=0, simulated_time=0.0, dt=0.0, max_overlap=0.0, residual_speed=0.0, settled=True)


FAST = dict(h_bridge=0.06, h_mortar=0.3, h_stone=2.0, grading=1.0)  # MeshParams sizes of the fast test meshes


def packing(polys, window):
    return Packing(polygons=tuple(np.asarray(p, float) for p in polys), particle_ids=np.arange(len(polys)),
                   window=window, film=T, box_width=window[2] - window[0], diagnostics=DIAG)


def square(x0, y0, s):
    return [[x0, y0], [x0 + s, y0], [x0 + s, y0 + s], [x0, y0 + s]]


def grid(n=3, m=3, s=4.0, gap=0.05, x0=0.0, y0=0.0):
    polys = [square(x0 + i * (s + gap), y0 + j * (s + gap), s) for i in range(n) for j in range(m)]
    return packing(polys, (x0, y0, x0 + n * (s + gap) - gap, y0 + m * (s + gap) - gap))


def rotated_grid(n=2, m=3, s=3.0, gap=0.09, angle=0.8, seed=0, hair=True):
    """Stones on a grid, each turned by U(-angle, angle) degrees; window cut through the top and
    bottom rows, 0.5 mm of air (and free coating) on the left and right."""
    rng = np.random.default_rng(seed)
    sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * s / 2
    polys = []
    for i in range(n):
        for j in range(m):
            a = np.radians(rng.uniform(-angle, angle))
            R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
            polys.append(sq @ R.T + np.array([i * (s + gap) + s / 2, j * (s + gap) + s / 2]))
    W, H = n * (s + gap) - gap, m * (s + gap) - gap
    if hair:
        # a small triangle to the right of the grid, its vertex 2 t - 2e-4 mm
        # from the bottom-right stone (placed by exact shapely distance)
        tri = np.array([[0.0, 1.5], [1.0, 1.7], [0.8, 2.5]])
        nb = shapely.Polygon(polys[(n - 1) * m])
        x = W + 2 * T
        for _ in range(4):
            d = nb.distance(shapely.Polygon(tri + [x, 0.0]))
            x += 2 * T - 2e-4 - d
        polys.append(tri + [x, 0.0])
        W = x + 1.0
    return packing(polys, (-0.5, 0.2, W + 0.5, H - 0.2))


DATA = Path(__file__).parent / "data"


def deposit_pile(seed: int, window=None) -> Packing:
    """Deposited pile ``seed`` saved from results/bench_fidelity/cache (optionally a
    ``window`` = (w, h) sub-window at its lower-left corner, as pfcmc.bench.fem.packing_for)."""
    d = np.load(DATA / f"deposit_pile_{seed}.npz")
    off = d["offsets"]
    polys = tuple(d["xy"][a:b] for a, b in zip(off[:-1], off[1:]))
    win = tuple(float(x) for x in d["window"])
    if window is not None:
        win = (win[0], win[1], win[0] + window[0], win[1] + window[1])
    return Packing(polygons=polys, particle_ids=d["particle_ids"], window=win, film=float(d["film"]),
                   box_width=float(d["box_width"]), diagnostics=DIAG)


def checker_mesh(nx=8, ny=12, seed=0):
    m = skfem.MeshTri.init_tensor(np.linspace(0, 10, nx + 1), np.linspace(0, 15, ny + 1))
    p, t = m.p.T.copy(), m.t.T.copy()
    rng = np.random.default_rng(seed)
    c = p[t].mean(axis=1)
    cell = (np.floor(c[:, 0] / 2.5) + 4 * np.floor(c[:, 1] / 2.5)).astype(int)
    ph = (rng.random(cell.max() + 1) < 0.5)[cell].astype(np.int8)
    part = np.where(ph == 0, cell, -1)
    return Mesh(points=p, triangles=t, phase=ph, particle=part, window=(0.0, 0.0, 10.0, 15.0))
