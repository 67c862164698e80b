"""Export a :class:`pfcmc.meshing.mesher.Mesh` for other tools (units: mm, MPa, s).

* :func:`write_meshio` - VTK (``.vtu``/``.vtk``) or XDMF (``.xdmf``) through
  meshio, for ParaView: cell data ``phase`` (0 stone, 1 mortar), ``particle``
  (stone id, -1 mortar) and any extra per-element fields (e.g. von Mises, MPa).
* :func:`write_abaqus` - an Abaqus input deck (``.inp``) of the paper's model:
  nodes, 3-node plane elements (CPE3 plane strain or CPS3 plane stress with a
  thickness; the paper's element) or, with ``order=2``, 6-node quadratic ones
  (CPE6 / CPS6, a node at every edge midpoint: linear triangles are 8-16 %
  too stiff on the 60 um bridges, results/bench_fidelity.md, so an Abaqus
  check of a pfcmc |E*| wants these), element sets STONE / MORTAR, node sets BOTTOM / TOP, sections,
  materials (aggregate elastic; mortar elastic instantaneous modulus with a
  Prony series ``*VISCOELASTIC, TIME=PRONY`` when a Prony material is given)
  and, optionally, a steady-state dynamics step at the given frequencies with
  the bottom fixed and a uniform compressive pressure on the top edge.
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from .mesher import PHASE_AGGREGATE, PHASE_MORTAR, Mesh, element_edges

log = logging.getLogger(__name__)


def to_meshio(mesh: Mesh, cell_data: dict | None = None):
    """The mesh as a ``meshio.Mesh`` (points padded to 3D, z = 0)."""
    import meshio

    pts = np.column_stack([mesh.points, np.zeros(mesh.n_nodes)])
    cd = {"phase": [mesh.phase.astype(np.int32)], "particle": [mesh.particle.astype(np.int64)]}
    for k, v in (cell_data or {}).items():
        v = np.asarray(v)
        if v.shape[0] != mesh.n_elements:
            raise ConfigError(f"cell_data[{k!r}]", v.shape, f"an array with {mesh.n_elements} rows (one per element)")
        cd[k] = [v]
    return meshio.Mesh(pts, [("triangle", mesh.triangles.astype(np.int64))], cell_data=cd)


def write_meshio(mesh: Mesh, path, cell_data: dict | None = None) -> Path:
    """Write VTK/XDMF (format from the suffix: .vtu, .vtk, .xdmf). Returns the path."""
    path = Path(path)
    if path.suffix.lower() not in (".vtu", ".vtk", ".xdmf", ".xmf"):
        raise ConfigError("path", str(path), "a file name ending in .vtu, .vtk or .xdmf")
    m = to_meshio(mesh, cell_data)
    if path.suffix.lower() in (".xdmf", ".xmf"):
        # inline XML data: no HDF5 dependency, one self-contained file
        m.write(path, data_format="XML")
    else:
        m.write(path)
    return path


def _edge_nodes(points: np.ndarray, y: float, tol: float) -> np.ndarray:
    return np.flatnonzero(np.abs(points[:, 1] - y) <= tol)


def _top_faces(mesh: Mesh, tol: float):
    """(element index, Abaqus face number S1..S3) of element edges on the top edge."""
    edges, te, count = element_edges(mesh.triangles)
    on_top = (count == 1) & np.all(np.abs(mesh.points[edges, 1] - mesh.window[3]) <= tol, axis=1)
    el, side = np.nonzero(on_top[te])  # side k = edge (k, k+1) = Abaqus face S(k+1)
    return el, side + 1


def _fmt_rows(ids, rows, fmt) -> str:
    return "\n".join(f"{i}, " + ", ".join(fmt.format(x) for x in r) for i, r in zip(ids, rows))


def _set_lines(ids) -> str:
    ids = list(ids)
    return "\n".join(", ".join(str(i) for i in ids[k:k + 16]) for k in range(0, len(ids), 16))


def write_abaqus(mesh: Mesh, path, plane: str = "strain", thickness: float = 100.0,
                 aggregate=None, mortar=None, frequencies=None, pressure: float | None = None,
                 tol: float = 1e-9, order: int = 1) -> Path:
    """Write an Abaqus ``.inp`` deck of ``mesh``.

    Parameters
    ----------
    plane : "strain" (CPE3) or "stress" (CPS3, section thickness ``thickness`` mm)
    order : 1 (3-node triangles) or 2 (6-node CPE6 / CPS6: corner nodes, then
        the midpoints of edges 1-2, 2-3, 3-1, Abaqus's node order)
    aggregate : object with ``E`` [MPa] and ``nu`` (e.g. ``pfcmc.fem.materials.paper_aggregate()``)
    mortar : ``pfcmc.fem.materials.Prony`` (``rho`` [s], ``G`` [MPa], ``G_inf`` [MPa], ``nu``)
        or an elastic object with ``E`` and ``nu``
    frequencies : Hz; when given, a ``*STEADY STATE DYNAMICS, DIRECT`` step is written
    pressure : MPa, amplitude of the uniform compressive load on the top edge
        (default 1 MPa; the modulus is a ratio, the amplitude only scales the answer)
    """
    if plane not in ("strain", "stress"):
        raise ConfigError("plane", plane, "'strain' or 'stress'")
    if not (float(thickness) > 0):
        raise ConfigError("thickness", thickness, "> 0 mm")
    if order not in (1, 2):
        raise ConfigError("order", order, "1 (CPE3/CPS3) or 2 (CPE6/CPS6)")
    path = Path(path)
    etype = ("CPE" if plane == "strain" else "CPS") + ("3" if order == 1 else "6")
    points, conn = mesh.points, mesh.triangles
    if order == 2:  # a node at every edge midpoint, numbered after the vertices
        edges, te, _ = element_edges(mesh.triangles)
        points = np.vstack([mesh.points, mesh.points[edges].mean(axis=1)])
        conn = np.hstack([mesh.triangles, mesh.n_nodes + te])  # edges (1-2), (2-3), (3-1)
    nid = np.arange(1, len(points) + 1)
    eid = np.arange(1, mesh.n_elements + 1)
    out = ["*HEADING", f"pfcmc microstructure, window {mesh.window} mm; units mm, N, MPa, s, tonne",
           "*NODE", _fmt_rows(nid, points, "{:.12g}"),
           f"*ELEMENT, TYPE={etype}, ELSET=ALL", _fmt_rows(eid, conn + 1, "{:d}")]
    for name, ph in (("STONE", PHASE_AGGREGATE), ("MORTAR", PHASE_MORTAR)):
        sel = eid[mesh.phase == ph]
        if len(sel):
            out += [f"*ELSET, ELSET={name}", _set_lines(sel)]
    out += ["*NSET, NSET=BOTTOM", _set_lines(nid[_edge_nodes(points, mesh.window[1], tol)]),
            "*NSET, NSET=TOP", _set_lines(nid[_edge_nodes(points, mesh.window[3], tol)])]
    el, face = _top_faces(mesh, tol)
    for k in (1, 2, 3):
        sel = eid[el[face == k]]
        if len(sel):
            out += [f"*ELSET, ELSET=TOP_S{k}", _set_lines(sel)]
    out += ["*SURFACE, NAME=TOP_SURF, TYPE=ELEMENT"] + [f"TOP_S{k}, S{k}" for k in (1, 2, 3) if np.any(face == k)]
    sec = f"{float(thickness):.12g}" if plane == "stress" else ""
    for name, mat in (("STONE", "AGGREGATE"), ("MORTAR", "MORTAR")):
        if np.any(mesh.phase == (PHASE_AGGREGATE if name == "STONE" else PHASE_MORTAR)):
            out += [f"*SOLID SECTION, ELSET={name}, MATERIAL={mat}", sec]
    if aggregate is not None:
        out += ["*MATERIAL, NAME=AGGREGATE", "*ELASTIC", f"{aggregate.E:.12g}, {aggregate.nu:.12g}"]
    if mortar is not None:
        out += ["*MATERIAL, NAME=MORTAR"]
        if hasattr(mortar, "rho") and hasattr(mortar, "G"):
            g0 = float(mortar.G_inf + np.sum(mortar.G))
            e0 = 2.0 * g0 * (1.0 + mortar.nu)
            # Abaqus Prony: g_i = G_i / G_0; k_i = g_i (constant Poisson ratio, see pfcmc.fem.materials)
            out += ["*ELASTIC, MODULI=INSTANTANEOUS", f"{e0:.12g}, {mortar.nu:.12g}",
                    "*VISCOELASTIC, TIME=PRONY"]
            out += [f"{gi / g0:.12g}, {gi / g0:.12g}, {ri:.12g}" for gi, ri in zip(mortar.G, mortar.rho)]
        else:
            out += ["*ELASTIC", f"{mortar.E:.12g}, {mortar.nu:.12g}"]
    out += ["*BOUNDARY", "BOTTOM, 1, 2, 0.0"]
    if frequencies is not None:
        f = np.atleast_1d(np.asarray(frequencies, float))
        if not (np.all(np.isfinite(f)) and np.all(f > 0)):
            raise ConfigError("frequencies", frequencies, "positive frequencies in Hz")
        p = 1.0 if pressure is None else float(pressure)
        out += ["*STEP, NAME=DYNAMIC_MODULUS", "*STEADY STATE DYNAMICS, DIRECT"]
        out += [f"{x:.12g}, {x:.12g}, 1" for x in f]
        out += ["*DSLOAD", f"TOP_SURF, P, {p:.12g}", "*OUTPUT, FIELD, VARIABLE=PRESELECT", "*END STEP"]
    path.write_text("\n".join(out) + "\n")
    return path
