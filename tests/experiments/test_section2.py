"""Section-2 experiment: sphere sizes, 3D deposition, planar cuts, shared metric code."""
from __future__ import annotations

import importlib.util

import numpy as np
from scipy.integrate import trapezoid
import pytest

import pfcmc.microstructure.metrics as metrics
from pfcmc.errors import ConfigError
from pfcmc.aggregates.gradation import Gradation
from pfcmc.experiments.section2 import grading, sections
from pfcmc.experiments.section2.experiment import DiskParams, Section2Params, measure_3d, measure_cuts
from pfcmc.experiments.section2.spheres import SphereParams, settle_spheres, sphere_slab_volume


#: the 3D stage needs MuJoCo (a declared dependency); skip, loudly, where it is missing
needs_mujoco = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None,
                                  reason="mujoco not installed (pip install mujoco)")


# ---------------------------------------------------------------- grading
def test_volume_shares_follow_gradation():
    # independent check: volume shares computed from the drawn diameters
    d, cls = grading.sample_diameters(20000, np.random.default_rng(1), cutoff=4.75)
    g = Gradation.fdot()
    want = g.class_shares(4.75)
    v = d ** 3
    got = np.array([v[cls == k].sum() for k in range(len(want))]) / v.sum()
    assert np.allclose(got, want, atol=0.01)
    for k, c in enumerate(g.classes(4.75)):
        assert np.all((d[cls == k] >= c.lower) & (d[cls == k] <= c.upper))
    assert np.all(np.diff(d) <= 0)  # coarsest first


def test_class_counts_round_expected_counts():
    # expected count of class k ~ share_k / E[d^3]_k, E[d^3] estimated here by
    # Monte Carlo of the log-uniform law (independent of grading.mean_cube)
    g = Gradation.fdot()
    rng = np.random.default_rng(2)
    m = np.array([np.mean((c.lower * (c.upper / c.lower) ** rng.random(200000)) ** 3) for c in g.classes(1.18)])
    w = g.class_shares(1.18) / m
    expected = 406 * w / w.sum()
    d, cls = grading.sample_diameters(406, np.random.default_rng(0), cutoff=1.18)
    counts = np.bincount(cls, minlength=len(m))
    assert counts.sum() == 406
    assert np.all(np.abs(counts - expected) < 1.0 + 0.01 * expected)
    with pytest.raises(ConfigError):
        grading.sample_diameters(0, np.random.default_rng(0))


# ---------------------------------------------------------------- volumes
def test_slab_volume_analytic():
    r = np.array([1.0, 2.5])
    zc = np.array([3.0, 3.0])
    whole = sphere_slab_volume(zc, r, -100, 100)
    assert np.allclose(whole, 4 / 3 * np.pi * r ** 3)
    half = sphere_slab_volume(zc, r, -100, 3.0)
    assert np.allclose(half, 0.5 * whole)
    # conservation over a partition of the axis, and a quadrature of pi (r^2 - z^2)
    cuts = np.linspace(0, 6, 13)
    parts = sum(sphere_slab_volume(zc, r, a, b) for a, b in zip(cuts[:-1], cuts[1:]))
    assert np.allclose(parts, whole)
    z = np.linspace(3.2, 4.1, 20001)
    q = trapezoid(np.pi * np.clip(2.5 ** 2 - (z - 3) ** 2, 0, None), z)
    assert np.isclose(sphere_slab_volume(zc[1:], r[1:], 3.2, 4.1)[0], q, rtol=1e-6)


# ---------------------------------------------------------------- sections
def test_sections_have_exact_radius():
    rng = np.random.default_rng(3)
    c = rng.uniform(0, 60, (200, 3))
    r = rng.uniform(1, 9, 200)
    for axis, k in (("x", 0), ("y", 1)):
        sec = sections.cut(c, r, axis, 27.3, (60, 60))
        # every sphere that crosses the plane is in the section, none other
        assert set(sec.ids) == set(np.flatnonzero(np.abs(c[:, k] - 27.3) < r))
        # lift the circles' points back to 3D: each lies on its sphere
        t = np.linspace(0, 2 * np.pi, 17)
        for (u, z), rc, i in zip(sec.centres, sec.radii, sec.ids):
            pts = np.zeros((len(t), 3))
            pts[:, k] = 27.3
            pts[:, 1 - k] = u + rc * np.cos(t)
            pts[:, 2] = z + rc * np.sin(t)
            assert np.allclose(np.linalg.norm(pts - c[i], axis=1), r[i], rtol=0, atol=1e-9)
    small = sections.cut(c, r, "x", 27.3, (60, 60), min_diameter=4.0)
    assert np.all(2 * small.radii >= 4.0) and small.n < sections.cut(c, r, "x", 27.3, (60, 60)).n


def test_circle_polygons_inscribed():
    polys = sections.circle_polygons([[1.0, 2.0]], [3.0])
    n = sections.CIRCLE_VERTICES
    assert np.isclose(polys[0].area, 0.5 * n * 9.0 * np.sin(2 * np.pi / n))
    assert polys[0].area < np.pi * 9.0


def test_ball_network_chain_and_threshold():
    # three disks stacked between the platens, shells of t = 0.06 touching
    # (pressed by 1e-6 mm so that round-off cannot open the contacts)
    t, r = 0.06, 1.0
    s = r + t - 5e-7
    c = np.array([[5.0, s], [5.0, 3 * s], [5.0, 5 * s]])
    rr = np.full(3, r)
    top = 6 * s
    m = sections.ball_metrics(c, rr, t, 0.0, 0.0, top)
    assert m["n_contacts"] == 2 and m["FA"] == 0.0 and np.isclose(m["CN"], 4 / 3)
    # open the middle gap just past 2 t + tol: the chain breaks, all float
    c2 = c.copy()
    c2[2, 1] += 0.011
    m2 = sections.ball_metrics(c2, rr, t, 0.01, 0.0, top + 0.011)
    assert m2["n_contacts"] == 1 and m2["FA"] == 100.0
    m3 = sections.ball_metrics(c2, rr, t, 0.012, 0.0, top + 0.011)
    assert m3["n_contacts"] == 2 and m3["FA"] == 0.0
    # a ball wholly above the window is not counted
    c4 = np.vstack([c, [[5.0, top + 2 * r]]])
    assert sections.ball_metrics(c4, np.full(4, r), t, 0.0, 0.0, top)["n"] == 3


# ---------------------------------------------------------------- 3D engine
@needs_mujoco
def test_sphere_stack_rests_at_analytic_heights():
    # a box just wider than one sphere forces a vertical stack: centres at (2k + 1)(r + t)
    p = SphereParams(n_spheres=3, box=(4.3, 4.3), film=0.06, timestep=1e-4, max_time=1.0, settle_speed=0.5)
    pk = settle_spheres(np.full(3, 2.0), p, np.random.default_rng(0))
    z = np.sort(pk.centres[:, 2])
    assert pk.diagnostics.settled
    assert np.allclose(z, (2 * np.arange(3) + 1) * 2.06, atol=0.01)
    assert pk.diagnostics.max_overlap < 0.01


@pytest.fixture
def network_calls(monkeypatch):
    """Spy on pfcmc.microstructure.metrics.network_metrics: the list of particle counts it was called with."""
    calls = []
    real = metrics.network_metrics

    def spy(*args, **kw):
        calls.append(args[0])
        return real(*args, **kw)

    monkeypatch.setattr(metrics, "network_metrics", spy)
    return calls


@pytest.fixture(scope="module")
def small_packing():
    p = SphereParams(n_spheres=40, box=(30.0, 30.0), cutoff=4.75, timestep=2e-4)
    from pfcmc.experiments.section2.spheres import deposit_spheres

    return deposit_spheres(p, 7), p


@needs_mujoco
def test_small_packing_no_overlap_inside_box(small_packing):
    pk, p = small_packing
    assert pk.diagnostics.settled
    _, gap = pk.gaps()
    # shells (core + t) may penetrate only by the engine's softness, far below t
    assert gap.min() >= 2 * p.film - 0.01
    assert pk.diagnostics.max_overlap < 0.01
    lo = pk.centres - pk.radii[:, None]
    hi = pk.centres + pk.radii[:, None]
    assert lo.min() > 0 and hi[:, 0].max() < 30 and hi[:, 1].max() < 30
    # a pile: nothing left floating mid-air near the initial column's top
    assert pk.top() < 0.8 * (4 / 3 * np.pi * (pk.radii ** 3).sum()) / (0.25 * 900)


@needs_mujoco
def test_deposition_is_deterministic():
    p = SphereParams(n_spheres=12, box=(20.0, 20.0), cutoff=4.75, timestep=2e-4, max_time=0.6)
    from pfcmc.experiments.section2.spheres import deposit_spheres

    a, b = deposit_spheres(p, 11), deposit_spheres(p, 11)
    assert np.array_equal(a.centres, b.centres) and np.array_equal(a.radii, b.radii)


@needs_mujoco
def test_same_metric_code_for_3d_and_cuts(small_packing, network_calls):
    pk, p = small_packing
    calls = network_calls
    params = Section2Params(spheres=p, offsets=(-5.0, 0.0, 5.0), contact_tol=(0.0, 1.0),
                            disks=DiskParams(enabled=False))
    t3, zw = measure_3d(pk, params)
    n3 = len(calls)
    assert n3 == 2  # one network per tolerance
    tc = measure_cuts(pk, params, zw)
    # per cut and tolerance: measure_polygons and the exact circle check both call it
    assert len(calls) - n3 == 2 * 6 * 2
    # the polygon metrics agree with the exact circle-gap network
    both = tc[["CN", "CN_exact"]].to_numpy()
    assert np.allclose(both[:, 0], both[:, 1], equal_nan=True, atol=1e-9)
    assert np.allclose(tc["FA_pct"], tc["FA_exact_pct"])
    # cuts lose contacts: at tol 0 the 3D CN exceeds every cut's
    cn3 = float(t3.loc[t3.contact_tol_mm == 0.0, "CN_all"].iloc[0])
    assert (tc.loc[tc.contact_tol_mm == 0.0, "CN_all"] < cn3).all()


def test_params_validation():
    with pytest.raises(ConfigError):
        SphereParams(box=(0.0, 60.0))
    with pytest.raises(ConfigError):
        SphereParams(cutoff=3.0)
    with pytest.raises(ConfigError):
        Section2Params(offsets=(40.0,))
    with pytest.raises(ConfigError):
        Section2Params(contact_tol=(-1.0,))
    with pytest.raises(ConfigError):
        Section2Params.from_dict({"kind": "section2", "bogus": 1})
    with pytest.raises(ConfigError):
        Section2Params.from_dict({"spheres": {"n_sphere": 3}})


def test_disk_part_uses_deposition_disk_mode_and_same_metrics(network_calls):
    from pfcmc.experiments.section2.experiment import disk_packing, measure_disks

    calls = network_calls
    params = Section2Params(spheres=SphereParams(box=(30.0, 30.0), cutoff=4.75), offsets=(0.0,),
                            contact_tol=(0.0, 0.5), disks=DiskParams(n_packings=1, box=(30.0, 60.0), window_height=15.0))
    tab, _ = measure_disks(params, [np.random.default_rng(5)])
    assert len(calls) == 2 and list(tab.contact_tol_mm) == [0.0, 0.5]
    # disks: the packing's stones are circles (64-gons) of diameter = sieve size
    pk = disk_packing(params, np.random.default_rng(5))
    for v, d in zip(pk.polygons, pk.size):
        rad = np.linalg.norm(v - v.mean(axis=0), axis=1)
        assert np.allclose(rad, rad[0], rtol=1e-6)
    # a larger tolerance never removes a contact
    assert tab.n_contacts.iloc[1] >= tab.n_contacts.iloc[0]


def test_grid_solid_fraction_matches_analytic_volume():
    from pfcmc.experiments.section2.spheres import grid_solid_fraction

    c = np.array([[5.0, 5.0, 5.0], [12.0, 5.0, 5.0]])
    r = np.array([3.0, 2.0])
    # the second sphere is cut in half by the region's face x = 12
    f = grid_solid_fraction(c, r, (0, 0, 0), (12, 10, 10), h=0.15)
    want = (4 / 3 * np.pi * 27 + 0.5 * 4 / 3 * np.pi * 8) / 1200
    assert np.isclose(f, want, rtol=0.01)


def test_cli_rejects_wrong_kind(tmp_path, capsys):
    from pfcmc.cli import main

    f = tmp_path / "s.yaml"
    f.write_text("kind: study\n")
    assert main(["section2", str(f), "--out", str(tmp_path)]) == 2
    assert "section2" in capsys.readouterr().err
    assert not (tmp_path / "s.csv").exists()


@needs_mujoco
def test_cli_writes_side_by_side_tables(tmp_path):
    import pandas as pd

    from pfcmc.cli import main

    f = tmp_path / "tiny.yaml"
    f.write_text(
        "kind: section2\nseed: 3\nspheres: {n_spheres: 15, box: [25.0, 25.0], timestep: 2.0e-4, max_time: 0.8}\n"
        "offsets: [-4.0, 0.0, 4.0]\nsurface_margin: 0.0\ncontact_tol: [0.0, 1.0]\n"
    )
    assert main(["section2", str(f), "--out", str(tmp_path), "--no-2d"]) == 0
    tab = pd.read_csv(tmp_path / "tiny.csv")
    # one 3D row and six cut rows per tolerance
    assert (tab.part == "3D spheres").sum() == 2 and (tab.part == "2D cuts").sum() == 12
    assert set(tab[tab.part == "2D cuts"]["sample"]) == {f"{a} = {v:g} mm" for a in "XY" for v in (8.5, 12.5, 16.5)}
    md = (tmp_path / "tiny.md").read_text()
    assert "Side by side" in md and "run time" in md
