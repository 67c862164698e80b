"""coating.closing: the mortar meniscus radius as a study parameter.

Checks: validation names the field; an unset closing leaves the dumped
sections (hence sample identities) as they were; a set closing reaches the
mesh stage and its cache key (and only it); the mesh stage's geometry with a
given closing against an independent shapely construction (closing 0 = the
plain film union) and the monotonicity of a closing with a growing disk
(mortar area and |E*| can only grow).

pfcmc.study.identity.stage_inputs hands a set closing to the mesh stage's
key (otherwise the mesh stage would silently share one cache entry between
two closings): tested on the real identity below.
"""
from __future__ import annotations

import numpy as np
import pytest
import shapely

from pfcmc.microstructure import coating
from pfcmc.errors import ConfigError
from pfcmc.meshing.mesher import PHASE_MORTAR
from pfcmc.study.runner import plan
from pfcmc.study.schema import Coating, parse_study
from pfcmc.study.stages import mesh_real
from _meshes import T, packing

def study(closing=None, grid=None):
    coat = {"thickness": T} if closing is None else {"thickness": T, "closing": closing}
    d = {"name": "c", "seed": 3, "replicates": 1, "coating": coat,
         "deposition": {"box": [20.0, 60.0], "window": [20.0, 10.0]}, "fem": {"preset": "draft"}}
    if grid:
        d["parameters"] = {"method": "grid", "values": grid}
    return parse_study(d)


def test_unset_closing_is_not_dumped_and_keeps_mesh_inputs():
    assert "closing" not in Coating().model_dump()
    assert "closing" not in Coating(thickness=0.05).model_dump(mode="json")
    p = plan(study())
    s = p.samples[0]
    assert "closing" not in p.sets[0].resolved["coating"]
    assert s.inputs["mesh"] == {"film": T, "preset": "draft", "contact_gap": coating.DEFAULT_CONTACT_GAP_MM}


def test_real_identity_passes_closing_to_the_mesh_key():
    a, b = plan(study(0.0)).samples[0], plan(study(T)).samples[0]
    assert a.keys["mesh"] != b.keys["mesh"]
    assert a.inputs["mesh"]["closing"] == 0.0 and b.inputs["mesh"]["closing"] == T


@pytest.mark.parametrize("bad", [-0.01, 10.0, "wide"])
def test_invalid_closing_names_the_field(bad):
    with pytest.raises(ConfigError) as e:
        study(bad)
    assert e.value.field == "coating.closing"


def test_set_closing_enters_mesh_key_only():
    p = plan(study(0.03, grid={"coating.closing": [0.0, 0.03, 0.06]}))
    s0, s1, s2 = p.samples
    assert [s.inputs["mesh"]["closing"] for s in p.samples] == [0.0, 0.03, 0.06]
    assert len({s.keys["mesh"] for s in p.samples}) == 3
    for stage in ("generate", "deposit", "measure"):
        assert s0.keys[stage] == s1.keys[stage] == s2.keys[stage], stage
    assert len({s.keys["solve"][10.0] for s in p.samples}) == 3  # the solve consumes the mesh
    assert "closing" in p.sets[0].resolved["coating"]


def _two_stones(gap):
    """Two stones stacked across the window, gap < 2 t: one mortar bridge between
    their facing edges, whose ends are the cusps a closing fills."""
    lo = [[0.0, -1.0], [3.0, -1.0], [3.0, 1.0], [0.0, 1.0]]
    hi = [[0.5, 1.0 + gap], [2.5, 1.0 + gap], [2.5, 3.0 + gap], [0.5, 3.0 + gap]]
    return packing([lo, hi], (-0.5, 0.0, 3.5, 2.0 + gap))


def _mortar_area(m):
    return float(m.element_areas()[m.phase == PHASE_MORTAR].sum())


@pytest.fixture(scope="module")
def meshes():
    p = _two_stones(gap=0.08)  # < 2 t = 0.12 mm
    out = {c: mesh_real(p, {"film": T, "preset": "draft", "closing": c}) for c in (0.0, 0.015, 0.03, 0.06)}
    out[None] = mesh_real(p, {"film": T, "preset": "draft"})
    return p, out


def test_closing_zero_is_the_plain_film_union(meshes):
    from pfcmc.microstructure import coating

    p, m = meshes
    stones = [shapely.Polygon(x) for x in p.polygons]
    win = shapely.box(*p.window)
    films = shapely.union_all([s.buffer(T, quad_segs=coating.QUAD_SEGS) for s in stones])
    expected = films.intersection(win).difference(shapely.union_all(stones)).area
    assert _mortar_area(m[0.0]) == pytest.approx(expected, rel=2e-3)


def test_closing_default_is_half_the_film_and_grows_monotonically(meshes):
    _, m = meshes
    a = {c: _mortar_area(x) for c, x in m.items()}
    assert a[None] == pytest.approx(a[0.03], rel=1e-12)
    assert a[0.0] < a[0.015] < a[0.03] < a[0.06]
    # a closing adds material only inside the bridge zone (within 2 t of both stones):
    # at most the zone's width (2 t + 2 x 2 t reach beside the 2 mm wide upper stone) x gap height
    assert a[0.06] - a[0.0] < (2.0 + 4 * T) * 2 * T


def test_more_meniscus_is_stiffer(meshes):
    from pfcmc.study.stages import solve_real

    _, m = meshes
    prm = {"preset": "draft", "plane": "stress", "thickness": 100.0}
    e0 = solve_real(m[0.0], [10.0], prm)[0]["E_abs"]
    e1 = solve_real(m[0.06], [10.0], prm)[0]["E_abs"]
    assert np.isfinite(e0) and np.isfinite(e1)
    assert e1 > e0
