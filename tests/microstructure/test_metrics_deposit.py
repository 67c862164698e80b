"""Metrics of a real deposited window (generator + deposition stages): slow."""
from __future__ import annotations

import numpy as np
import pytest
import shapely

from pfcmc.microstructure.metrics import MetricsParams, contact_tolerance_sensitivity, measure

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def packing():
    from dataclasses import replace

    from pfcmc.deposition.engine import DepositParams, make_packing
    from pfcmc.aggregates.generator import GeneratorParams

    gen = GeneratorParams()
    gen = replace(gen, box=(50.0, gen.box[1]))
    return make_packing(gen, DepositParams(box={"width": 50.0, "window": (50.0, 50.0)}), 3)


def test_deposited_window_is_consistent(packing):
    p = MetricsParams.for_packing(packing)
    m = measure(packing, p)
    v = m.values
    assert v["n_aggregates"] > 30 and v["n_contacts"] > v["n_aggregates"]
    assert v["AV"] + v["stone_fraction"] + v["mortar_fraction"] == pytest.approx(100.0)
    assert 0 <= v["FA"] <= 100 and 0 <= v["theta_N"] < 180
    # the definition of FA holds: every non-floating stone has two contacts or more
    total = m.degree + (m.touches_bottom + m.touches_top) * p.count_boundary
    assert np.all(total[~m.floating] >= 2)
    # contacts are exactly the pairs within 2 t + tol
    s = np.asarray(m.stones, dtype=object)
    i, j = np.triu_indices(len(s), 1)
    d = shapely.distance(s[i], s[j])
    assert {(int(a), int(b)) for a, b in m.contacts.pairs} == {
        (int(a), int(b)) for a, b, dd in zip(i, j, d) if dd <= 2 * p.film + p.contact_tol
    }
    # gravity: contact normals lean towards the vertical
    assert m.fabric[1, 1] > m.fabric[0, 0]
    m2 = measure(packing.translated(-7.5, 3.25), p)
    for k in ("CN", "FA", "AV", "n_contacts", "theta_N"):
        assert m2.values[k] == pytest.approx(v[k], rel=1e-9), k


def test_deposited_window_tolerance_sensitivity(packing):
    df = contact_tolerance_sensitivity(packing, [0.0, 0.01, 0.05, 0.2], MetricsParams.for_packing(packing))
    assert np.all(np.diff(df["n_contacts"]) >= 0) and np.all(np.diff(df["FA_pct"]) <= 0)


def test_a_dead_end_stone_carries_less_than_its_host(packing):
    """FEM layer on the same window. A topologically floating stone here is a dead end: one contact, to
    a host stone, and nothing else to bridge to, so it is not in series with any load path and is
    strained only through its host: it carries less stress than its host, and the stones the mesh
    dropped carry none. It need not carry "almost no stress" (mechanically floating at 0.1 x the mean):
    a dead end bonded to a loaded host along a long face deforms with it (on this window five dead ends
    on 0.09-0.58 mm contacts carry under 1 % of the mean stress, one on a 0.77 mm contact 19 %, against
    63 % in its host)."""
    from pfcmc.fem.modulus import solve
    from pfcmc.meshing.mesher import mesh
    from pfcmc.microstructure.metrics import mechanical_floating
    from pfcmc.fem.presets import preset

    mp, fp = preset("draft")  # with the preset's own quality gate (MeshParams.min_angle)
    me = mesh(packing, mp)
    mod = solve(me, [10.0], fp, fields=True)
    t = MetricsParams.for_packing(packing).film
    # the mesh closes cusps next to bridges with radius c (films up to 2 c
    # apart join there): a contact tolerance of 2 c makes every meshed
    # connection a contact, so topological FA are dead ends in the mesh too
    c = getattr(mp, "closing", None)
    c = t / 2 if c is None else c
    m = measure(packing, MetricsParams(film=t, contact_tol=2 * c))
    mm = mechanical_floating(m, mod)
    stress = dict(zip(mod.particle_ids.tolist(), mod.particle_von_mises[0].tolist()))
    of = np.array([stress.get(int(p), 0.0) for p in m.particle])
    floating = np.flatnonzero(m.floating)
    assert len(floating) >= 3  # the window has dead ends to test
    stones = np.asarray(m.stones, dtype=object)
    for k in floating:
        gaps = shapely.distance(stones[k], stones)
        gaps[k] = np.inf
        hosts = np.flatnonzero(gaps <= 2 * t + 2 * c)
        assert len(hosts) <= 1 and not (m.touches_bottom[k] or m.touches_top[k])
        host_stress = of[hosts].max() if len(hosts) else 0.0
        assert of[k] < host_stress or of[k] == host_stress == 0.0
    assert np.all(mm.floating_mech[np.isin(m.particle, me.dropped_particles)])
