"""Stage D1, the mesh: the cleaned stone/mortar planar graph (graph), the conforming gmsh mesh of it
(mesher: :class:`Mesh`, :class:`MeshParams`, :func:`mesh`) and exports for other tools (export). Units: mm."""
from .mesher import PHASE_AGGREGATE, PHASE_MORTAR, Mesh, MeshParams, mesh

__all__ = ["PHASE_AGGREGATE", "PHASE_MORTAR", "Mesh", "MeshParams", "mesh"]
