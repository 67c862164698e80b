"""Mesh quality gate: grazing window edges are cleaned (no sliver wedge), degenerate geometry is refused.

Constructed hard cases (independent of any deposited sample):

* a stone face crossing the window edge at 0.057 degree (a stone resting
  against the box wall with a slight tilt, as in the contact_radius study): the
  wedge between face and edge forces elements as sharp as the tilt, so
  without ``edge_snap`` the default gate must refuse it; with it the face lies
  on the edge, the gate passes, no stone or load path is lost and the area
  moved is bounded by the strip ``edge_snap`` x face length;
* a film outline grazing the window edge (a stone resting t from the wall):
  the wedge there is air, so it passes either way;
* a needle stone of 0.05 degree inside the window: real degenerate geometry
  that the cleaning must not hide; the gate refuses it.
"""
from __future__ import annotations

import numpy as np
import pytest
import shapely

from pfcmc.errors import ConfigError, MeshError
from pfcmc.meshing.mesher import PHASE_AGGREGATE, MeshParams, mesh
from _meshes import FAST, T, packing

W, H = 6.0, 6.05


def _tilted_wall_stack(dx_top: float, dx_bottom: float = 0.0):
    """Two stones stacked bottom to top (a 0.05 mm bridge between them); the
    right face of the lower one runs from x = W + dx_bottom (y = 0) to
    x = W + dx_top (y = 3), i.e. nearly along the window's right edge."""
    low = [[0.5, -0.5], [W + dx_bottom, -0.5], [W + dx_top, 3.0], [0.5, 3.0]]
    top = [[0.5, 3.05], [W - 0.5, 3.05], [W - 0.5, H + 0.5], [0.5, H + 0.5]]
    return packing([low, top], (0.0, 0.0, W, H))


def test_grazing_stone_face_is_refused_without_edge_snap():
    # face from (W + 0.0008, 0.5 below) to (W - 0.004, 3): crosses x = W at 0.079 degree
    p = _tilted_wall_stack(-0.004, 0.0008)
    with pytest.raises(MeshError, match="quality"):
        mesh(p, MeshParams(sizes=FAST, cleaning={"edge_snap": 0.0}))


def test_grazing_stone_face_is_put_on_the_edge():
    p = _tilted_wall_stack(-0.004, 0.0008)  # vertices on the 4 um snap grid
    m0 = mesh(p, MeshParams(sizes=FAST, cleaning={"edge_snap": 0.0}, mesher={"min_angle": 0.0}))
    m = mesh(p, MeshParams(sizes=FAST))
    assert m.min_angle() >= MeshParams().mesher.min_angle > m0.min_angle()
    # both stones kept, each linked bottom to top
    assert set(np.unique(m.particle[m.phase == PHASE_AGGREGATE])) == {0, 1}
    assert len(m.dropped_particles) == 0
    # the lower stone now fills the strip up to x = W: its area grows by the
    # wedge, at most edge_snap x face length (3.5 mm) and at least the exact
    # wedge area computed with shapely
    low = shapely.Polygon([[0.5, -0.5], [W + 0.0008, -0.5], [W - 0.004, 3.0], [0.5, 3.0]])
    wedge = shapely.box(0, 0, W, 3.0).difference(low).intersection(shapely.box(W - 0.01, 0, W, 3.0)).area
    a0 = m0.element_areas()[m0.particle == 0].sum()
    a1 = m.element_areas()[m.particle == 0].sum()
    assert a1 - a0 == pytest.approx(wedge, rel=0.02)
    assert a1 - a0 <= MeshParams().edge_snap_eff * 3.5
    # the mesh reaches the edge along the whole face: the edge nodes span y in [0, 3]
    on_edge = m.points[np.abs(m.points[:, 0] - W) < 1e-12]
    assert on_edge[:, 1].min() == pytest.approx(0.0) and on_edge[:, 1].max() >= 3.0 - 1e-9


def test_grazing_film_outline_passes_and_moves_a_thin_strip_only():
    # lower stone resting t (+- 4 um of tilt) from the right wall: its film
    # outline grazes the window edge. The wedge beside it is air (not meshed),
    # so the gate passes with or without edge_snap; edge_snap moves the
    # outline onto the edge where it is within edge_snap: the mortar area
    # changes by less than edge_snap x the 3.5 mm face
    p = _tilted_wall_stack(-T - 0.004, -T + 0.0008)
    m0 = mesh(p, MeshParams(sizes=FAST, cleaning={"edge_snap": 0.0}))
    m = mesh(p, MeshParams(sizes=FAST))
    assert min(m.min_angle(), m0.min_angle()) >= MeshParams().mesher.min_angle
    assert len(m.dropped_particles) == 0
    stone = [mm.element_areas()[mm.phase == PHASE_AGGREGATE].sum() for mm in (m0, m)]
    assert stone[1] == pytest.approx(stone[0], abs=1e-9)
    dmortar = m.element_areas().sum() - m0.element_areas().sum()
    assert 0 <= dmortar <= MeshParams().edge_snap_eff * 3.5


def test_needle_stone_inside_the_window_is_still_refused():
    # a 0.08 degree needle stone embedded in the film on a slab, away from
    # the window edges: degenerate geometry the cleaning leaves alone (it is
    # wider than the snap grid), so the gate must refuse the mesh
    half = 4.5 * np.tan(np.radians(0.08)) / 2
    needle = [[1.0, 1.03], [5.5, 1.03 - half], [5.5, 1.03 + half]]
    slab = [[-0.5, -0.5], [W + 0.5, -0.5], [W + 0.5, 1.0], [-0.5, 1.0]]
    slab2 = [[-0.5, 1.0 + 0.05], [0.8, 1.05], [0.8, H + 0.5], [-0.5, H + 0.5]]
    p = packing([slab, slab2, needle], (0.0, 0.0, W, H))
    # without the contact layer: 30 um from the slab, a layer of 34 um would trim the needle away
    m = mesh(p, MeshParams(contact_gap=0.0, sizes=FAST, mesher={"min_angle": 0.0}))
    assert 2 in set(m.particle.tolist())  # the needle is in the load-carrying mesh
    with pytest.raises(MeshError, match="quality"):
        mesh(p, MeshParams(contact_gap=0.0, sizes=FAST))


def test_edge_snap_validation():
    with pytest.raises(ConfigError):
        MeshParams(cleaning={"edge_snap": -1e-3})
    with pytest.raises(ConfigError):
        MeshParams(cleaning={"edge_snap": 0.1})  # > film
    assert MeshParams().edge_snap_eff == pytest.approx(T / 2)
