"""FEM dynamic-modulus test of a meshed microstructure (frequency domain, scikit-fem).

The test (the paper, "FEM dynamic-modulus test")
-----------------------------------------------
* Domain: the :class:`pfcmc.meshing.mesher.Mesh` (stones phase 0, mortar phase 1; air
  voids are holes). Units mm, N, MPa, s.
* Bottom edge ``y = ymin``: displacement fully fixed (``support="fixed"``,
  the paper) or vertical rollers plus one horizontal pin at the bottom-left
  node (``support="rollers"``, verification).
* Top edge ``y = ymax``: a rigid loading platen (``top="platen"``, the
  default: every top vertical DOF tied to one master DOF) carrying the force
  of a compressive traction of amplitude ``amplitude`` [MPa] on the material
  part of the edge, or that uniform traction itself (``top="traction"``); see
  :class:`FemParams` for why the platen.
* Sides: free (``sides="free"``, the paper) or rollers ``u_x = 0``.
* Steady-state harmonic response: all fields ``x(t) = Re(x^ exp(i w t))``,
  ``w = 2 pi f``. Quasi-static (inertia neglected: the 150 mm specimen's first
  resonance is far above 16 Hz).

Definition of |E*| (exactly what is computed)
---------------------------------------------
``F = amplitude * L_top * thickness`` is the force amplitude [N], ``L_top`` the
length of material on the top edge [mm]. The nominal mean top stress is
``sigma = -F / (W * thickness)`` with ``W`` the window width (voids included,
as a laboratory load cell divides by the specimen section). The mean axial
strain is ``eps = u_top / H`` with ``u_top`` the complex amplitude of the
vertical displacement averaged over the material part of the top edge
(traction) or of the platen (platen) and ``H`` the window height. Then
``E* = sigma / eps`` (complex, MPa), ``|E*|`` its modulus and the phase angle
``arg(E*)`` in degrees (strain lags stress: positive).

Efficiency
----------
Assumption (constant Poisson ratio, :mod:`pfcmc.fem.materials`): every mortar
elastic constant is ``G*(w)`` times a real number, so the stiffness is
``K(w) = K_agg + G*(w) K_mortar`` with ``K_mortar`` assembled once for a unit
shear modulus; then one of

* ``solver.method="sweep"`` (default): one *real* SPD factorisation of
  ``Ka + c Km`` per group of frequencies and a Galerkin projection on the
  Krylov space it generates (:mod:`pfcmc.fem.linalg.sweep`): 8-10 triangular solves for
  three frequencies at 1e-10 agreement with the direct route, every
  frequency accepted on a certified energy-norm error bound
  (``SolverParams.sweep_energy_tol``) or, optionally, its true residual; a
  group that does not converge falls back to the direct route;
* ``solver.method="direct"``: one complex factorisation per frequency;
* ``solver.method="reuse"``: one real factorisation reused as the preconditioner of
  GMRES at every frequency (14-19 iterations, each two triangular solves:
  results/bench_fem.md).

Measured (results/bench_sweep.md, full 100 x 150 mm window, one core,
PARDISO): the sweep's linear algebra costs about half of three complex
factorisations, with less memory (no complex matrix is formed).
The sparse direct solver is ``SolverParams.backend`` (:mod:`pfcmc.fem.linalg.solvers`:
SciPy SuperLU or MKL PARDISO for the complex symmetric matrix; "auto" picks
PARDISO when the ``mkl`` package is installed); the direct route computes the
ordering and symbolic analysis at the first frequency only (every ``K(w)``
has the same sparsity pattern). Measured in results/bench_solver.md.

Safety: before solving, the element graph (elements sharing an edge: a shared
vertex is a hinge and transmits no moment) is split into connected components
and every component must be supported, otherwise :class:`SolverError`;
degenerate elements raise too; after solving the relative residual and the
finiteness of every output are checked. The solver never returns NaN.
"""
from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from ..errors import ConfigError, SolverError
from ..params import Grouped
from .linalg.solvers import (
    BACKENDS,
    NodeBlocks,
    Solver,
    block_upper_sum,
    factorize,
    full_from_upper,
    resolve,
    symmetric_matvec,
    upper_sum,
)
from .materials import Elastic, Prony, lame_over_shear, paper_aggregate, paper_mortar
from ..meshing.mesher import PHASE_AGGREGATE, PHASE_MORTAR, Mesh, element_edges

log = logging.getLogger(__name__)

#: ``SolverParams.ordering``: the factorisations' elimination order (:mod:`pfcmc.fem.linalg.ordering`)
ORDERINGS = ("auto", "mesh", "solver")

#: the paper: cyclic force 1,190 N on a 100 mm diameter specimen -> 0.1515 MPa
PAPER_STRESS_AMPLITUDE = 1190.0 / (np.pi * 50.0**2)


@dataclass(frozen=True)
class SolverParams:
    """How the linear systems of the dynamic-modulus test are solved (numerics only: the result does
    not depend on them beyond the stated tolerances).

    Attributes
    ----------
    method : "sweep" | "direct" | "reuse"
        "sweep" (default): one real factorisation per group of frequencies
        and a reduced-basis (Krylov) projection (:mod:`pfcmc.fem.linalg.sweep`);
        "direct": one complex factorisation per frequency; "reuse": one real
        factorisation as the GMRES preconditioner at every frequency (see
        :func:`solve_system`).
    backend : "auto" | "superlu" | "pardiso"
        Sparse direct solver (:mod:`pfcmc.fem.linalg.solvers`): "auto" is MKL PARDISO
        when the ``mkl`` package is installed (10-20x less CPU time, measured in
        results/bench_solver.md), else SciPy's SuperLU. With "direct" the
        ordering and symbolic analysis are computed once and reused at every
        frequency (same sparsity pattern).
    ordering : "auto" | "mesh" | "solver"
        Elimination order of PARDISO's factorisations: "mesh" is METIS's
        nested dissection of the mesh's vertex graph with the edge nodes
        placed by :mod:`pfcmc.fem.linalg.ordering` (full window at ``standard``:
        analysis + factorisation 3.0 -> 1.7 s plus 0.5 s for the ordering,
        README "Frequency sweep"), "solver" PARDISO's own minimum degree;
        "auto" is "mesh" where pymetis is installed, else "solver". The
        solution does not depend on it beyond rounding. SuperLU keeps its own.
    threads : int or None
        Threads of the PARDISO factorisation; None: ``MKL_NUM_THREADS``, else
        ``OMP_NUM_THREADS``, else 1 (one study worker per core).
    rtol : float
        GMRES relative tolerance for ``method="reuse"``; for ``"sweep"`` the
        relative change of the top displacement over the last basis vector
        below which the residual is checked.
    sweep_basis : int
        Largest reduced basis of one frequency group (``"sweep"``); a group
        not converged by then is solved by the direct route.
    sweep_group_ratio : float
        Largest ``max |G*| / min |G*|`` of the frequencies sharing one real
        factorisation (``"sweep"``; far-apart moduli converge slowly).
    sweep_energy_tol : float or None
        ``"sweep"`` accepts a group when the certified bound on the relative
        energy-norm error of every displacement field is at most this
        (:mod:`pfcmc.fem.linalg.sweep`, "Error bounds"), 1e-4 (the fields'
        own discretisation error at ``standard`` is about 1e-1; the Euclidean
        residual is reported but mixes DOFs of very different stiffness).
        None: accept on ``residual_tol`` instead.
    sweep_output_tol : float or None
        When no field is asked for, ``"sweep"`` accepts a group as soon as the
        certified bound on the relative error of the compliance, hence of
        |E*|, is at most this: 1e-6, four orders below ``standard``'s
        discretisation error. None: always ``sweep_energy_tol``.
    residual_tol : float
        Largest accepted relative residual ``|K u - f| / |f|`` of the solve.
    """

    method: str = "sweep"
    backend: str = "auto"
    ordering: str = "auto"
    threads: int | None = None
    rtol: float = 1e-9
    sweep_basis: int = 40
    sweep_group_ratio: float = 4.0
    sweep_energy_tol: float | None = 1e-4
    sweep_output_tol: float | None = 1e-6
    residual_tol: float = 1e-6

    def __post_init__(self):
        if self.method not in ("sweep", "direct", "reuse"):
            raise ConfigError("fem.solver.method", self.method, "'sweep', 'direct' or 'reuse'")
        if isinstance(self.sweep_basis, bool) or not isinstance(self.sweep_basis, int) or self.sweep_basis < 1:
            raise ConfigError("fem.solver.sweep_basis", self.sweep_basis, "an integer >= 1")
        if not (isinstance(self.sweep_group_ratio, (int, float)) and np.isfinite(self.sweep_group_ratio)
                and self.sweep_group_ratio >= 1):
            raise ConfigError("fem.solver.sweep_group_ratio", self.sweep_group_ratio, "a number >= 1")
        if self.backend not in BACKENDS:
            raise ConfigError("fem.solver.backend", self.backend, f"one of {list(BACKENDS)}")
        if self.ordering not in ORDERINGS:
            raise ConfigError("fem.solver.ordering", self.ordering, f"one of {list(ORDERINGS)}")
        if self.threads is not None and (isinstance(self.threads, bool) or not isinstance(self.threads, int)
                                         or self.threads < 1):
            raise ConfigError("fem.solver.threads", self.threads, "an integer >= 1 or None")
        for name in ("sweep_energy_tol", "sweep_output_tol"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not (isinstance(v, (int, float)) and 0 < v < 1)):
                raise ConfigError(f"fem.solver.{name}", v, "0 < value < 1, or None")
        for name in ("rtol", "residual_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0 < v < 1):
                raise ConfigError(f"fem.solver.{name}", v, "0 < value < 1")


@dataclass(frozen=True)
class FemParams(Grouped):
    """Parameters of the FEM dynamic-modulus test.

    Attributes
    ----------
    order : 1, 2 or 3
        Lagrange triangle order (P1: 3-node, P2: 6-node, P3: 10-node with its
        centroid bubble condensed element by element; straight sides).
    plane : "strain" | "stress"
        2D idealisation. Plane stress is the default, the paper's stated
        choice (with a 100 mm thickness); plane strain, the type of the
        paper's Abaqus elements (CPE3R/CPE4R), is available.
    thickness : float
        Out-of-plane thickness, mm (scales forces and stiffness alike; |E*|
        does not depend on it).
    amplitude : float
        Compressive traction amplitude on the top edge, MPa (the problem is
        linear: only field magnitudes depend on it).
    support : "fixed" | "rollers"
        Bottom edge condition (see module docstring).
    top : "platen" | "traction"
        "platen" (default): the top edge moves as one rigid loading platen, as
        the steel platen of the laboratory test; "traction": a uniform
        pressure on the material of the top edge. Why the platen: the top edge
        of a sawn window cuts stones, and a piece held to the skeleton by one
        thin bridge punches in under a uniform pressure; the mean top
        displacement, and so |E*|, is then that piece's. Measured on full
        bare-stone windows (standard preset, 10 Hz): traction 78 / 198 /
        1,852 / 2,545 MPa, platen 2,700 / 2,005 / 2,406 / 2,657 MPa on the
        same four meshes.
    sides : "free" | "rollers"
    edge_tol : float
        Tolerance, relative to the window height, for nodes on an edge.
    solver : :class:`SolverParams`
        The linear solver and its tolerances (a mapping of its fields is accepted).
    """

    order: int = 1
    plane: str = "stress"
    thickness: float = 100.0
    amplitude: float = PAPER_STRESS_AMPLITUDE
    support: str = "fixed"
    top: str = "platen"
    sides: str = "free"
    edge_tol: float = 1e-7
    solver: SolverParams = field(default_factory=SolverParams)

    PREFIX: ClassVar[str] = "fem"
    GROUPS: ClassVar[dict] = {"solver": SolverParams}

    def __post_init__(self):
        if self.order not in (1, 2, 3):
            raise ConfigError("fem.order", self.order, "1, 2 or 3")
        if self.plane not in ("strain", "stress"):
            raise ConfigError("fem.plane", self.plane, "'strain' or 'stress'")
        for name in ("thickness", "amplitude"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ConfigError(f"fem.{name}", v, "a finite number > 0")
        if self.support not in ("fixed", "rollers"):
            raise ConfigError("fem.support", self.support, "'fixed' or 'rollers'")
        if self.top not in ("traction", "platen"):
            raise ConfigError("fem.top", self.top, "'traction' or 'platen'")
        if self.sides not in ("free", "rollers"):
            raise ConfigError("fem.sides", self.sides, "'free' or 'rollers'")
        if not (isinstance(self.edge_tol, (int, float)) and 0 < self.edge_tol < 1):
            raise ConfigError("fem.edge_tol", self.edge_tol, "0 < value < 1")
        self._coerce_groups()


@dataclass(frozen=True, eq=False)
class Modulus:
    """Result of the dynamic-modulus test.

    Attributes
    ----------
    frequency : (nf,) Hz
    E_star : (nf,) complex, MPa
    E_abs : (nf,) MPa, |E*|
    phase_angle : (nf,) degree, arg(E*)
    von_mises : (nf, n_elements) MPa or None
        Peak over the load cycle of the von Mises stress, per element
        (element-mean stress; plane strain includes sigma_zz).
    stress : (nf, n_elements, 3) complex MPa or None
        Element-mean complex stress amplitudes (sxx, syy, sxy).
    particle_ids : (n_p,) int
        Stone ids (``Mesh.particle``) present in the mesh.
    particle_stress : (nf, n_p, 3) complex MPa or None
        Area-mean complex stress amplitude (sxx, syy, sxy) of each stone.
    particle_von_mises : (nf, n_p) MPa or None
        Area-mean of the element peak von Mises stress of each stone.
    timings : dict of str -> s
    info : dict (ndof, order, plane, solver iterations, ...)
    """

    frequency: np.ndarray
    E_star: np.ndarray
    von_mises: np.ndarray | None = None
    stress: np.ndarray | None = None
    particle_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    particle_stress: np.ndarray | None = None
    particle_von_mises: np.ndarray | None = None
    timings: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    @property
    def E_abs(self) -> np.ndarray:
        return np.abs(self.E_star)

    @property
    def phase_angle(self) -> np.ndarray:
        return np.degrees(np.angle(self.E_star))

    def to_frame(self):
        """One row per frequency: frequency_Hz, E_abs_MPa, phase_angle_degree."""
        import pandas as pd

        return pd.DataFrame(
            {
                "frequency_Hz": self.frequency,
                "E_abs_MPa": self.E_abs,
                "phase_angle_degree": self.phase_angle,
            }
        )

    def scalars(self) -> dict:
        """``{name: (values (nf,), units, long_name)}`` for the result store."""
        return {
            "E_abs": (self.E_abs, "MPa", "dynamic modulus |E*|"),
            "phase_angle": (self.phase_angle, "degree", "phase angle of E*"),
        }


# ----------------------------------------------------------------------------
# mesh checks
# ----------------------------------------------------------------------------
def _edges(tri: np.ndarray):
    """Unique edges of a triangulation (sorted vertex pairs, sorted) and, per element, its 3 edge ids
    (local edges (0, 1), (1, 2), (2, 0)): :func:`pfcmc.meshing.mesher.element_edges`."""
    edges, te, _ = element_edges(tri)
    return edges, te


def edge_components(triangles: np.ndarray, eid: np.ndarray | None = None) -> tuple[int, np.ndarray]:
    """Connected components of the element graph through shared edges.

    Two triangles that share only a vertex are in different components (a
    hinge transmits no moment, so such a link is a mechanism). ``eid``: the
    element-to-edge map of :func:`_edges` when already computed.
    Returns ``(n_components, labels (n_elements,))``.
    """
    tri = np.asarray(triangles)
    ne = len(tri)
    if eid is None:
        _, eid = _edges(tri)
    flat = eid.ravel()
    elem = np.repeat(np.arange(ne), 3)
    inc = sp.csr_matrix((np.ones(len(flat)), (elem, flat)))
    adj = inc @ inc.T
    return csgraph.connected_components(adj, directed=False)


def _clean_mesh(mesh: Mesh, params: FemParams):
    """Validate and compact the mesh; returns (points, triangles, keep_node_index)."""
    p = np.asarray(mesh.points, dtype=float)
    t = np.asarray(mesh.triangles, dtype=np.int64)
    if t.ndim != 2 or t.shape[1] != 3 or len(t) == 0:
        raise SolverError(f"mesh has no triangles (triangles shape {t.shape})")
    if p.ndim != 2 or p.shape[1] != 2 or not np.all(np.isfinite(p)):
        raise SolverError("mesh points must be a finite (n, 2) array")
    if t.min() < 0 or t.max() >= len(p):
        raise SolverError("mesh triangles index points out of range")
    if len(mesh.phase) != len(t) or not np.all(np.isin(mesh.phase, (PHASE_AGGREGATE, PHASE_MORTAR))):
        raise SolverError("mesh.phase must give 0 (stone) or 1 (mortar) for every triangle")
    used = np.unique(t)
    remap = -np.ones(len(p), np.int64)
    remap[used] = np.arange(len(used))
    p, t = p[used], remap[t]
    q = p[t]
    area = 0.5 * (
        (q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
        - (q[:, 2, 0] - q[:, 0, 0]) * (q[:, 1, 1] - q[:, 0, 1])
    )
    xmin, ymin, xmax, ymax = mesh.window
    ref = (xmax - xmin) * (ymax - ymin)
    bad = np.abs(area) <= 1e-12 * ref
    if bad.any():
        raise SolverError(f"{int(bad.sum())} degenerate (zero-area) triangles in the mesh")
    neg = area < 0
    if neg.any():  # orientation does not matter to the physics; make it CCW
        t = t.copy()
        t[neg] = t[neg][:, [0, 2, 1]]
    return p, t


def _check_support(p, t, edges, eid, bnd, mesh: Mesh, params: FemParams, pin_node: int | None):
    """Raise SolverError unless every edge-connected component is held.

    ``edges, eid``: :func:`_edges`; ``bnd``: boolean mask of the boundary edges (used by one element).
    """
    xmin, ymin, xmax, ymax = mesh.window
    tol = params.edge_tol * (ymax - ymin)
    ncomp, lab = edge_components(t, eid)
    owner = np.zeros(len(edges), np.int64)
    owner[eid.ravel()] = np.repeat(np.arange(len(t)), 3)
    y = p[:, 1]
    x = p[:, 0]
    on_bottom = bnd & (np.abs(y[edges[:, 0]] - ymin) < tol) & (np.abs(y[edges[:, 1]] - ymin) < tol)
    held_v = np.zeros(ncomp, bool)
    held_v[lab[owner[on_bottom]]] = True
    if params.support == "fixed":
        held = held_v
    else:
        held_h = np.zeros(ncomp, bool)
        if params.sides == "rollers":
            tolx = params.edge_tol * (xmax - xmin)
            for xs in (xmin, xmax):
                on = bnd & (np.abs(x[edges[:, 0]] - xs) < tolx) & (np.abs(x[edges[:, 1]] - xs) < tolx)
                held_h[lab[owner[on]]] = True
        if pin_node is not None:
            el = np.flatnonzero((t == pin_node).any(axis=1))
            held_h[lab[el]] = True
        held = held_v & held_h
    if not held.all():
        nfree = int((~held).sum())
        raise SolverError(
            f"{nfree} of {ncomp} edge-connected mesh components are not supported "
            f"(bottom support '{params.support}', sides '{params.sides}'): floating islands or "
            "hinge-only links make the stiffness matrix singular; remove them in the mesh stage"
        )
    return ncomp


# ----------------------------------------------------------------------------
# assembly
# ----------------------------------------------------------------------------
def _node_map(col: np.ndarray, tie: int | None = None) -> np.ndarray | None:
    """Reduced node of every node (-1: removed) when each node's two DOFs are kept together, else None.

    ``col``: reduced column of every interleaved DOF (``2k``, ``2k + 1`` of
    node ``k``); kept together means columns ``2r``, ``2r + 1`` for some
    ``r``, or both removed. A tie (the platen: several DOFs on one column) or
    a node with one DOF constrained (rollers) gives None, unless ``tie`` is the
    master column of the platen's block layout: a node whose second DOF is tied
    there keeps its block ``r`` (its slot ``2r + 1`` a dummy).
    """
    c = np.array(col).reshape(-1, 2)
    if tie is not None:
        on = c[:, 1] == tie
        c[on, 1] = c[on, 0] + 1
    kept = c[:, 0] >= 0
    if not np.array_equal(kept, c[:, 1] >= 0):
        return None
    k0 = c[kept, 0]
    if np.any(c[kept, 1] != k0 + 1) or np.any(k0 % 2) or (len(k0) and np.bincount(k0 // 2).max() > 1):
        return None
    return np.where(kept, c[:, 0] // 2, -1)


def _as_csr(U) -> sp.csr_matrix:
    return U.tocsr() if isinstance(U, NodeBlocks) else U


@dataclass(frozen=True, eq=False)
class FeMesh:
    """The discretisation a :class:`System` is assembled on: the cleaned mesh's vertices ``points``
    (n, 2) [mm] and ``triangles`` (ne, 3), ``phase`` and stone id ``particle`` per element, the element
    ``order``, and the edges: ``facets`` (2, n_facets), lower-numbered vertex first, sorted, and ``t2f``
    (3, ne) each element's edges (local edges (0, 1), (1, 2), (0, 2)), scikit-fem's own numbering."""

    order: int
    points: np.ndarray
    triangles: np.ndarray
    phase: np.ndarray
    particle: np.ndarray
    facets: np.ndarray
    t2f: np.ndarray


@dataclass(frozen=True)
class Lame:
    """The Lame constants a :class:`System` is assembled with, the ``plane`` condition applied [MPa]:
    the stones' ``lam_a`` and ``mu_a``, and the mortar's lambda per unit shear modulus ``lam_m_unit``
    [1] (the mortar's matrix is assembled at G = 1 and scaled by G*(omega))."""

    lam_a: float
    mu_a: float
    lam_m_unit: float
    plane: str


@dataclass(frozen=True, eq=False)
class System:
    """The assembled, reduced linear system of one mesh (no frequency yet).

    ``K(G) = Ka + G * Km`` in reduced coordinates ``u = P @ u_red``
    (``dof_map``: the reduced column of every DOF, -1 where constrained;
    :attr:`P` the sparse matrix, built on first use; :meth:`expand` applies
    it), stored as their upper triangles ``Ka_stored``, ``Km_stored`` (diagonal
    included: what the solvers use): :class:`pfcmc.fem.linalg.solvers.NodeBlocks` when
    every node's two DOFs are kept or removed together (fixed bottom: a
    quarter of the index memory, 61 MiB less on the full window at
    ``standard``), else SciPy CSR. :attr:`Ka_upper`,
    :attr:`Km_upper` give them as scalar CSR (converted on every access when
    stored as blocks: 0.2 s and 135 MiB on the full window) and :attr:`Ka`,
    :attr:`Km` the whole matrices (built on first use).
    With the platen on a fixed bottom (``tie``: the master's reduced column) the
    node blocks are kept: every top vertical DOF maps to the master, and the
    slots left free (each top node's vertical slot, the master block's second)
    are dummy unknowns, decoupled, with a positive diagonal and zero load, so
    they are zero in every solution (:func:`pfcmc.fem.linalg.block_assembly.tie_vertical`);
    ``info["ndof"]`` counts the unknowns without them.
    ``f`` the reduced load [N]; ``m`` the functional giving the mean top
    vertical displacement [mm] from ``u_red``; ``sigma`` the nominal mean
    top stress [MPa] (negative: compression); ``H`` the window height [mm].
    ``mesh`` (:class:`FeMesh`): the vertices, elements and edges in scikit-fem's
    facet numbering, so that for P1/P2 the DOF numbering of ``P`` is
    scikit-fem's; ``lame`` (:class:`Lame`): the materials' Lame constants;
    :attr:`skmesh` and :attr:`basis` (scikit-fem quadrature data, for
    post-processing ``P @ u`` with scikit-fem in a notebook; pfcmc's own
    stresses do not need them) are built on first use only. P3 uses
    pfcmc's numbering with the bubble condensed (:mod:`pfcmc.fem.elasticity`):
    no scikit-fem basis.
    """

    mesh: FeMesh
    lame: Lame
    dof_map: np.ndarray
    Ka_stored: sp.csr_matrix | NodeBlocks
    Km_stored: sp.csr_matrix | NodeBlocks
    f: np.ndarray
    m: np.ndarray
    sigma: float
    H: float
    info: dict
    tie: int | None = None

    @cached_property
    def P(self) -> sp.csr_matrix:
        """The reduction ``u = P @ u_red`` as a sparse 0/1 matrix (built on first use from :attr:`dof_map`)."""
        rows = np.flatnonzero(self.dof_map >= 0)
        return sp.csr_matrix((np.ones(len(rows)), (rows, self.dof_map[rows])), shape=(len(self.dof_map), self.ndof))

    def expand(self, u_red: np.ndarray) -> np.ndarray:
        """The full DOF vector ``P @ u_red`` (zero on the constrained DOFs, tied DOFs equal)."""
        u_red = np.asarray(u_red)
        out = np.zeros(len(self.dof_map), u_red.dtype)
        kept = self.dof_map >= 0
        out[kept] = u_red[self.dof_map[kept]]
        return out

    @cached_property
    def node_order(self) -> np.ndarray | None:
        """Elimination order of the reduced node blocks from the mesh (:func:`pfcmc.fem.linalg.ordering.node_order`,
        ``out[new] = old``), built on first use; None unless every node's two DOFs are kept or removed
        together (then PARDISO orders the scalar system itself)."""
        from .linalg.ordering import node_order

        node_map = _node_map(self.dof_map, self.tie)
        if node_map is None:
            return None
        perm = node_order(len(self.mesh.points), self.mesh.facets, self.mesh.order, node_map)
        if self.tie is not None:  # the platen's master block, coupled to every top node, eliminated last
            perm = np.r_[perm, self.tie // 2].astype(np.int32)
        return perm

    @property
    def Ka_upper(self) -> sp.csr_matrix:
        """Stone stiffness, upper triangle in sorted CSR (reduced coordinates)."""
        return _as_csr(self.Ka_stored)

    @property
    def Km_upper(self) -> sp.csr_matrix:
        """Unit-shear-modulus mortar stiffness, upper triangle in sorted CSR (reduced coordinates)."""
        return _as_csr(self.Km_stored)

    @property
    def ndof(self) -> int:
        return int(self.Ka_stored.shape[0])

    @cached_property
    def Ka(self) -> sp.csr_matrix:
        """Stone stiffness, whole symmetric matrix (reduced coordinates)."""
        return full_from_upper(self.Ka_upper)

    @cached_property
    def Km(self) -> sp.csr_matrix:
        """Unit-shear-modulus mortar stiffness, whole symmetric matrix (reduced coordinates)."""
        return full_from_upper(self.Km_upper)

    @cached_property
    def skmesh(self):
        """scikit-fem ``MeshTri`` of the mesh (vertex order kept: same facets as ``mesh.facets``)."""
        from skfem import MeshTri

        return MeshTri(self.mesh.points.T.copy(), self.mesh.triangles.T.copy(), sort_t=False)

    @cached_property
    def basis(self):
        """scikit-fem ``Basis`` (vector P1/P2) on :attr:`skmesh`, same DOF numbering as ``P``."""
        from skfem import Basis, ElementTriP1, ElementTriP2, ElementVector

        if self.mesh.order == 3:
            raise SolverError("no scikit-fem basis for order 3: pfcmc numbers P3 itself, bubble condensed")
        elem = ElementVector(ElementTriP1() if self.mesh.order == 1 else ElementTriP2())
        return Basis(self.skmesh, elem, intorder=max(2 * (self.mesh.order - 1), 1))

    @cached_property
    def _element_dofs(self) -> np.ndarray:
        from .elasticity import vector_dofs

        fm = self.mesh
        return vector_dofs(len(fm.points), fm.triangles, fm.t2f, fm.order, fm.facets)

    def element_dofs(self) -> np.ndarray:
        """Global (unreduced) vector DOFs of every element, ``(ne, 2 nb)`` (:func:`pfcmc.fem.elasticity.vector_dofs`;
        computed once: the stresses of every frequency use it)."""
        return self._element_dofs

    def element_areas(self) -> np.ndarray:
        q = self.mesh.points[self.mesh.triangles]
        return 0.5 * np.abs((q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
                            - (q[:, 2, 0] - q[:, 0, 0]) * (q[:, 1, 1] - q[:, 0, 1]))

    def strain(self, u_red: np.ndarray) -> np.ndarray:
        """Mean axial strain eps = u_top / H (complex for complex u)."""
        return (self.m @ u_red) / self.H

    def modulus(self, u_red: np.ndarray):
        return self.sigma / self.strain(u_red)


def _edge_dofs_on(edges, order: int, nv: int, sel: np.ndarray, comps) -> np.ndarray:
    """Vector DOFs (components ``comps``) of the vertices and (P2, P3) edge nodes of edges ``sel``."""
    sel = np.asarray(sel, np.int64)
    scal = [np.unique(edges[sel])]
    if order == 2:
        scal.append(nv + sel)
    elif order == 3:
        scal += [nv + 2 * sel, nv + 2 * sel + 1]
    s = np.concatenate(scal).astype(np.int64)
    return np.unique(np.concatenate([2 * s + c for c in comps]))


def _boundary_edges_on(edges, boundary, p, coord: int, value: float, tol: float) -> np.ndarray:
    """Boundary edges (ids into ``edges``) with both ends on the line ``x_coord = value``."""
    fv = edges[boundary]
    on = (np.abs(p[fv[:, 0], coord] - value) < tol) & (np.abs(p[fv[:, 1], coord] - value) < tol)
    return boundary[on]


def _top_load(edges, boundary, p, ymax: float, tol: float, order: int, nv: int, ndof: int, params: FemParams):
    """The top edges, the consistent load vector of a unit uniform traction on them (``int_top v_y ds``
    times the thickness, exact on straight edges), their length (mm) and the total force ``F`` (N)."""
    top = _boundary_edges_on(edges, boundary, p, 1, ymax, tol)
    if len(top) == 0:
        raise SolverError("no material on the top edge: nothing is loaded")
    fn = edges[top].T
    Lf = np.linalg.norm(p[fn[0]] - p[fn[1]], axis=1)
    L_top = float(Lf.sum())
    lvec = np.zeros(ndof)
    w_end, w_in = {1: (1 / 2, None), 2: (1 / 6, 2 / 3), 3: (1 / 8, 3 / 8)}[order]
    np.add.at(lvec, 2 * fn[0] + 1, w_end * Lf)
    np.add.at(lvec, 2 * fn[1] + 1, w_end * Lf)
    for j in range(order - 1):  # edge nodes: one row per edge each
        lvec[2 * (nv + (order - 1) * top + j) + 1] += w_in * Lf
    lvec *= params.thickness
    return top, lvec, L_top, params.amplitude * L_top * params.thickness


def _reduction(edges, boundary, p, window, tol: float, order: int, nv: int, ndof: int, top, lvec, L_top: float,
               F: float, pin, params: FemParams):
    """The constraints as a reduction map ``col`` (``u = P u_red``, ``P[i, col[i]] = 1``, -1 for a fixed
    DOF; with the platen every top vertical DOF tied to one master DOF), the number of reduced DOFs, the
    reduced load ``f`` (N), the output functional ``m`` (``m @ u`` is the mean top displacement, mm) and
    ``tie``: with the platen on a fixed bottom and free sides, the master column of the node-block
    layout (every node keeps its block; the tied vertical slots and the master block's second slot are
    dummy unknowns, zero in every solution), else None."""
    xmin, ymin, xmax, ymax = window
    bottom = _boundary_edges_on(edges, boundary, p, 1, ymin, tol)
    fixed = [_edge_dofs_on(edges, order, nv, bottom, (0, 1) if params.support == "fixed" else (1,))]
    if params.support != "fixed":
        fixed.append(np.array([2 * pin]))  # interleaved nodal DOFs: node k -> (2k, 2k+1)
    if params.sides == "rollers":
        tolx = params.edge_tol * (xmax - xmin)
        sides = np.concatenate([_boundary_edges_on(edges, boundary, p, 0, xmin, tolx),
                                _boundary_edges_on(edges, boundary, p, 0, xmax, tolx)])
        fixed.append(_edge_dofs_on(edges, order, nv, sides, (0,)))
    fixed = np.unique(np.concatenate(fixed).astype(np.int64))
    top_uy = _edge_dofs_on(edges, order, nv, top, (1,))
    if np.intersect1d(fixed, top_uy).size:
        raise SolverError("a top-edge DOF is also constrained: the window height is zero somewhere")

    is_free = np.ones(ndof, bool)
    is_free[fixed] = False
    col = -np.ones(ndof, np.int64)
    tie = None
    if params.top == "platen":
        untied = -np.ones(ndof, np.int64)
        untied[is_free] = np.arange(int(is_free.sum()))
        if _node_map(untied) is not None:  # node pairs hold without the tie: keep them, dummies in the tied slots
            col = untied
            master = tie = int(is_free.sum())  # the first DOF of one more node block (its second a dummy)
            nred = tie + 2
        else:
            indep = is_free.copy()
            indep[top_uy] = False
            col[indep] = np.arange(int(indep.sum()))
            master = int(indep.sum())
            nred = master + 1
        col[top_uy] = master  # every top vertical DOF tied to one master DOF
        f = np.zeros(nred)
        f[master] = -F
        mfun = np.zeros(nred)
        mfun[master] = 1.0
    else:
        nred = int(is_free.sum())
        col[is_free] = np.arange(nred)
        lr = lvec[is_free]
        f = -params.amplitude * lr
        mfun = lr / (L_top * params.thickness)
    return col, nred, f, mfun, tie


def _stiffness(p, t, t2f, facets, order: int, agg, col, nred: int, phases, params: FemParams, tie=None):
    """The stone and unit-shear-modulus mortar stiffness matrices in the reduced coordinates (upper
    triangles): node blocks when both DOFs of every node are kept or removed (``tie``: the platen's
    master column of the block layout, :func:`pfcmc.fem.linalg.block_assembly.tie_vertical`), else
    scalar entries."""
    from .elasticity import assemble_stiffness, vector_dofs
    from .linalg.block_assembly import assemble_blocks, tie_vertical

    node_map = _node_map(col, tie)
    blocks = None
    if node_map is not None:  # both DOFs of every node kept or removed: node blocks, no sort of entries
        blocks = assemble_blocks(p, t, t2f, facets, order, node_map, phases, params.thickness)
    if tie is not None:
        if blocks is None:
            raise SolverError("a mesh node lies in no element: the system is singular")
        tied = np.unique(node_map[np.asarray(col).reshape(-1, 2)[:, 1] == tie])
        return tuple(NodeBlocks(*tie_vertical(*b, tied), n=nred) for b in blocks)
    if blocks is not None:
        return tuple(NodeBlocks(*b, n=nred) for b in blocks)
    dofs = vector_dofs(len(p), t, t2f, order, facets)
    (_, lam_a, mu_a), (_, lam_m1, _) = phases
    Ka = assemble_stiffness(p, t[agg], dofs[agg], order, lam_a, mu_a, params.thickness, dof_map=col, n=nred,
                            upper=True)
    Km = assemble_stiffness(p, t[~agg], dofs[~agg], order, lam_m1, 1.0, params.thickness, dof_map=col,
                            n=nred, upper=True)
    return Ka, Km


def assemble(mesh: Mesh, params: FemParams = FemParams(), mortar: Prony | Elastic | None = None,
             aggregate: Elastic | None = None) -> System:
    """Assemble ``K_agg``, the unit-shear-modulus ``K_mortar`` and the load once.

    Element matrices by :mod:`pfcmc.fem.elasticity` (exact on straight-sided
    triangles; P1/P2 in scikit-fem's DOF numbering, P3 in pfcmc's with the bubble
    condensed), summed directly into the reduced
    coordinates; the consistent load of the uniform top traction on a
    straight edge of length L is exact: L/2 per vertex (P1), L/6 per vertex
    and 2L/3 at the edge midpoint (P2), L/8 per vertex and 3L/8 at each edge
    point (P3: Simpson's 3/8 rule, exact for cubics).
    """
    from .linalg.memory import release_free_heap

    mortar = paper_mortar() if mortar is None else mortar
    aggregate = paper_aggregate() if aggregate is None else aggregate
    t0 = time.perf_counter()
    p, t = _clean_mesh(mesh, params)
    phase = np.asarray(mesh.phase)
    particle = np.asarray(mesh.particle)
    xmin, ymin, xmax, ymax = mesh.window
    W, H = xmax - xmin, ymax - ymin
    tol = params.edge_tol * H

    pin = None
    if params.support == "rollers":
        bottom_nodes = np.flatnonzero(np.abs(p[:, 1] - ymin) < tol)
        if len(bottom_nodes) == 0:
            raise SolverError("no mesh node on the bottom edge: nothing is supported")
        pin = int(bottom_nodes[np.argmin(p[bottom_nodes, 0])])
    edges, eid = _edges(t)  # scikit-fem's facet numbering (sorted unique vertex pairs)
    bnd = np.bincount(eid.ravel(), minlength=len(edges)) == 1  # boundary edges: used by one element
    ncomp = _check_support(p, t, edges, eid, bnd, mesh, params, pin)
    boundary = np.flatnonzero(bnd)
    facets, t2f = edges.T, eid.T  # local edges (0, 1), (1, 2), (2, 0) = scikit-fem's (0, 1), (1, 2), (0, 2)

    order = params.order
    nv = len(p)
    ndof = 2 * (nv + (order - 1) * len(edges))  # vertices, then order - 1 nodes per edge

    lam_a = aggregate.G * lame_over_shear(aggregate.nu, params.plane)
    mu_a = aggregate.G
    lam_m1 = lame_over_shear(mortar.nu, params.plane)

    top, lvec, L_top, F = _top_load(edges, boundary, p, ymax, tol, order, nv, ndof, params)
    col, nred, f, mfun, tie = _reduction(edges, boundary, p, mesh.window, tol, order, nv, ndof, top, lvec, L_top,
                                         F, pin, params)
    agg = phase == PHASE_AGGREGATE
    Ka, Km = _stiffness(p, t, t2f, facets, order, agg, col, nred, [(agg, lam_a, mu_a), (~agg, lam_m1, 1.0)],
                        params, tie)
    sigma = -F / (W * params.thickness)
    info = {
        "ndof": int(np.count_nonzero(np.bincount(col[col >= 0], minlength=nred))),  # unknowns, dummies not counted
        "n_nodes": int(len(p)),
        "n_elements": int(len(t)),
        "n_components": int(ncomp),
        "order": params.order,
        "plane": params.plane,
        "L_top_mm": L_top,
        "force_N": F,
    }
    release_free_heap()  # the chunked assembly's freed temporaries (pfcmc.fem.linalg.memory)
    log.debug("assembled %d reduced DOFs in %.3f s", nred, time.perf_counter() - t0)
    return System(
        mesh=FeMesh(order=order, points=p, triangles=t, phase=phase, particle=particle, facets=facets, t2f=t2f),
        lame=Lame(lam_a=lam_a, mu_a=mu_a, lam_m_unit=lam_m1, plane=params.plane),
        dof_map=col.astype(np.int32 if nred < 2**31 else np.int64),
        Ka_stored=Ka, Km_stored=Km, f=np.asarray(f, float), m=np.asarray(mfun, float),
        sigma=sigma, H=H, info=info, tie=tie,
    )


# ----------------------------------------------------------------------------
# solve
# ----------------------------------------------------------------------------
def _check_solution(K, u, f, tol, what, upper: bool = False):
    """Relative residual of ``K u = f`` (``upper``: K holds its upper triangle); SolverError above ``tol``."""
    if not np.all(np.isfinite(u)):
        raise SolverError(f"non-finite displacement at {what}: the system is singular")
    Ku = symmetric_matvec(K, u) if upper else K @ u
    r = np.linalg.norm(Ku - f) / max(np.linalg.norm(f), 1e-300)
    if not np.isfinite(r) or r > tol:
        raise SolverError(f"relative residual {r:.3g} > {tol:g} at {what}: ill-conditioned or singular system")
    return r


def _factor(K, backend: str = "superlu", threads: int | None = None, upper: bool = False,
            perm: np.ndarray | None = None):
    """Factorise K (:func:`pfcmc.fem.linalg.solvers.factorize`); SolverError if singular.

    K = Ka + G Km with Ka, Km symmetric positive (semi)definite and
    Re G, Im G >= 0 has a positive-definite Hermitian part, so a symmetric
    factorisation without pivoting is stable (real SPD matrices as a special
    case). Callers pass ``SolverParams.backend``; the SuperLU default is for
    direct calls only. ``perm``: PARDISO's elimination order of the node
    blocks (:attr:`System.node_order`), None for its own.
    """
    return factorize(K, backend, threads, upper, perm=perm)


def _ordering(system: System, params: FemParams, backend: str) -> np.ndarray | None:
    """The elimination order PARDISO is given (``SolverParams.ordering``), or None for its own."""
    from .linalg import ordering

    if params.solver.ordering == "solver" or backend != "pardiso":
        return None
    if not ordering.available():
        if params.solver.ordering == "mesh":
            raise ConfigError("fem.solver.ordering", params.solver.ordering,
                              '"solver" or "auto" (pymetis is not installed)')
        return None
    return system.node_order


def solve_system(system: System, G: Sequence[complex], params: FemParams = FemParams(), fields: bool = True):
    """Solve ``(Ka + G_k Km) u = f`` for each mortar shear modulus ``G_k`` [MPa].

    ``method="direct"``: one complex factorisation per frequency by
    ``params.solver.backend`` (:mod:`pfcmc.fem.linalg.solvers`), the ordering and symbolic
    analysis of the first reused for the others (same sparsity pattern).
    ``method="reuse"``: one real
    factorisation of the SPD matrix ``P = Ka + c Km``, ``c`` the geometric
    mean of ``|G_k|``, used as the preconditioner of GMRES at every
    frequency. The preconditioned operator is ``I + (G - c) P^-1 Km``, whose
    eigenvalues lie on the segment from 1 to ``G / c`` (``c P^-1 Km`` has its
    spectrum in [0, 1)), away from 0 for any phase angle below 90 degrees, so
    GMRES converges in a few tens of iterations whatever the mesh. A failed
    GMRES falls back to the direct solve.

    ``method="sweep"``: :func:`pfcmc.fem.linalg.sweep.sweep` (one real factorisation per
    group of frequencies, reduced-basis projection, accepted on the certified
    energy-norm bound ``params.solver.sweep_energy_tol`` or, when None, on the true
    residual ``params.solver.residual_tol``; the true residual is reported either
    way); with ``fields=False`` (only |E*| is wanted) also on the certified
    compliance bound ``params.solver.sweep_output_tol``; the frequencies of a group
    that does not converge go the direct route.

    Returns ``(u_red (nf, ndof) complex, info dict)``; ``info["outputs"]``
    (nf,) complex holds ``system.m @ u`` (the mean top displacement) of every
    frequency. With ``fields=False`` ``u_red`` is None: the sweep then does
    not form the solutions (its outputs come from the reduced basis).
    """
    G = np.asarray(G, dtype=complex)
    backend = resolve(params.solver.backend)
    perm = _ordering(system, params, backend)
    acc = _Solutions.empty(len(G), system.ndof, fields)
    todo = np.arange(len(G))
    if params.solver.method == "sweep":
        todo = _sweep_route(system, G, params, backend, perm, fields, acc)
    lu = _reuse_factor(system, G, params, backend, perm, acc) if params.solver.method == "reuse" else None
    direct = Solver(backend, params.solver.threads, reuse=True)  # one analysis for every frequency
    if len(todo):
        f = system.f.astype(complex)  # 20 MiB on the full window: not held through the sweep's factorisation
        Ka_u, Km_u = system.Ka_upper, system.Km_upper  # scalar CSR, converted once for every frequency
        for k in todo.tolist():
            _solve_one(k, G[k], (Ka_u + G[k] * Km_u).tocsr(), f, system, params, direct, lu, fields, acc)
    direct.release()
    if lu is not None:
        lu.release()
    return acc.out, {"outputs": acc.q, "gmres_iterations": acc.iterations, "relative_residual": acc.residual.tolist(),
                     "method": acc.method, "backend": backend, "factor_s": acc.t_fac,
                     "triangular_solve_s": acc.t_sol, **acc.extra}


@dataclass
class _Solutions:
    """What :func:`solve_system` gathers frequency by frequency: the solutions (None without fields), the
    outputs ``m @ u``, the relative residuals, the route and GMRES iterations of each frequency, the
    factorisation and solve times (s) and the sweep's groups."""

    out: np.ndarray | None
    q: np.ndarray
    residual: np.ndarray
    method: list
    iterations: list
    t_fac: list
    t_sol: list
    extra: dict

    @classmethod
    def empty(cls, nf: int, ndof: int, fields: bool) -> "_Solutions":
        return cls(out=np.zeros((nf, ndof), complex) if fields else None, q=np.full(nf, np.nan, complex),
                   residual=np.full(nf, np.nan), method=["sweep"] * nf, iterations=[0] * nf, t_fac=[], t_sol=[],
                   extra={})


def _sweep_route(system: System, G, params: FemParams, backend: str, perm, fields: bool,
                 acc: _Solutions) -> np.ndarray:
    """The reduced-basis sweep (:func:`pfcmc.fem.linalg.sweep.sweep`) over every frequency; fills ``acc``
    for the converged ones and returns the indices of those left to the direct route."""
    from .linalg.sweep import sweep

    sp_ = params.solver
    t0 = time.perf_counter()
    r = sweep(system.Ka_stored, system.Km_stored, system.f, G,
              lambda K: _factor(K, backend, sp_.threads, upper=True, perm=perm), outputs=system.m,
              upper=True,
              combine=block_upper_sum if backend == "pardiso" else None,
              rtol=sp_.rtol, residual_tol=sp_.residual_tol, energy_tol=sp_.sweep_energy_tol,
              output_tol=None if fields else sp_.sweep_output_tol, max_basis=sp_.sweep_basis,
              group_ratio=sp_.sweep_group_ratio, solutions=fields)
    acc.q[r.converged] = r.outputs[r.converged]
    if fields and r.converged.all():
        acc.out = r.u  # no copy (62 MiB on the full window)
    elif fields:
        acc.out[r.converged] = r.u[r.converged]
    acc.residual[r.converged] = r.residual[r.converged]
    acc.t_fac = [g["factor_s"] for g in r.groups]
    acc.t_sol = [time.perf_counter() - t0 - sum(acc.t_fac)]
    acc.extra = {"sweep_groups": [{k: g[k] for k in ("shift", "basis", "converged", "triangular_solves",
                                                     "energy_bound", "compliance_bound") if k in g}
                                  for g in r.groups]}
    todo = np.flatnonzero(~r.converged)
    if len(todo):
        log.info("sweep not converged at %d of %d frequencies: direct solves", len(todo), len(G))
    return todo


def _reuse_factor(system: System, G, params: FemParams, backend: str, perm, acc: _Solutions):
    """The real factorisation of ``P = Ka + c Km``, ``c`` the geometric mean of ``|G_k|``: the
    preconditioner of GMRES at every frequency (``solver.method="reuse"``)."""
    c = float(np.exp(np.mean(np.log(np.maximum(np.abs(G), 1e-300)))))
    t0 = time.perf_counter()
    lu = _factor(upper_sum(system.Ka_stored, system.Km_stored, c), backend, params.solver.threads, upper=True,
                 perm=perm)
    acc.t_fac.append(time.perf_counter() - t0)
    return lu


def _solve_one(k: int, g: complex, K, f, system: System, params: FemParams, direct, lu, fields: bool,
               acc: _Solutions) -> None:
    """Frequency ``k`` (mortar modulus ``g``, upper triangle ``K``) by a direct factorisation, or by GMRES
    preconditioned with the reused factor ``lu`` (a direct solve when GMRES fails); its residual checked."""
    if lu is None:
        t0 = time.perf_counter()
        F = direct.factorize(K, upper=True)
        t1 = time.perf_counter()
        u = F.solve(f)
        acc.t_fac.append(t1 - t0)
        acc.t_sol.append(time.perf_counter() - t1)
        n_it, method = 0, "direct"
    else:
        count = [0]

        def cb(_):
            count[0] += 1

        def prec(v):  # real factor, complex vector: real and imaginary parts in one call
            return lu.solve(np.asarray(v, complex))

        n = system.ndof
        M = spla.LinearOperator((n, n), matvec=prec, dtype=complex)
        A = spla.LinearOperator(K.shape, matvec=lambda x: symmetric_matvec(K, x), dtype=complex)
        u, status = spla.gmres(A, f, x0=prec(f), M=M, rtol=params.solver.rtol, atol=0.0, restart=100,
                               maxiter=3, callback=cb, callback_type="pr_norm")
        n_it, method = count[0], "gmres"
        if status != 0 or not np.all(np.isfinite(u)):
            log.info("GMRES with the reused factorisation did not converge; direct solve")
            u = direct.factorize(K, upper=True).solve(f)
            method = "direct (gmres failed)"
    acc.residual[k] = _check_solution(K, u, f, params.solver.residual_tol, f"G* = {g:.4g} MPa", upper=True)
    acc.method[k] = method + (" (sweep not converged)" if params.solver.method == "sweep" else "")
    acc.iterations[k] = n_it
    acc.q[k] = system.m @ u
    if fields:
        acc.out[k] = u


def _element_stress(system: System, u_full: np.ndarray, G: complex):
    """Element-mean complex stress (sxx, syy, sxy, szz), MPa (exact element means, :mod:`pfcmc.fem.elasticity`)."""
    from .elasticity import element_mean_gradients

    dofs = system.element_dofs()
    fm = system.mesh
    g = element_mean_gradients(fm.points, fm.triangles, dofs, fm.order, u_full).transpose(1, 2, 0)
    exx, eyy, exy = g[0, 0], g[1, 1], 0.5 * (g[0, 1] + g[1, 0])
    agg = fm.phase == PHASE_AGGREGATE
    mu = np.where(agg, system.lame.mu_a, G)
    lam = np.where(agg, system.lame.lam_a, G * system.lame.lam_m_unit)
    tr = exx + eyy
    sxx = lam * tr + 2 * mu * exx
    syy = lam * tr + 2 * mu * eyy
    sxy = 2 * mu * exy
    szz = lam * tr if system.lame.plane == "strain" else np.zeros_like(tr)
    return np.stack([sxx, syy, sxy, szz], axis=-1)


def peak_von_mises(s: np.ndarray) -> np.ndarray:
    """Peak over a cycle of the von Mises stress of a harmonic stress ``Re(s^ e^{iwt})``.

    ``s`` (..., 4) complex amplitudes (sxx, syy, sxy, szz). With the deviator
    ``d``, ``d(t):d(t) = (d^:conj(d^) + Re(d^:d^ e^{2iwt})) / 2``, whose maximum
    over t is ``(d^:conj(d^) + |d^:d^|) / 2``; von Mises = sqrt(3/2 d:d).
    """
    p = (s[..., 0] + s[..., 1] + s[..., 3]) / 3.0
    d = np.stack([s[..., 0] - p, s[..., 1] - p, s[..., 3] - p], axis=-1)
    herm = np.sum(np.abs(d) ** 2, axis=-1) + 2 * np.abs(s[..., 2]) ** 2
    sq = np.sum(d * d, axis=-1) + 2 * s[..., 2] ** 2
    return np.sqrt(1.5 * 0.5 * (herm + np.abs(sq)))


def solve(mesh: Mesh, frequencies: Sequence[float], params: FemParams = FemParams(),
          mortar: Prony | Elastic | None = None, aggregate: Elastic | None = None,
          fields: bool = False) -> Modulus:
    """Dynamic modulus |E*| and phase angle of a meshed microstructure.

    Parameters
    ----------
    mesh : pfcmc.meshing.mesher.Mesh
    frequencies : sequence of float, Hz (>= 0)
    params : FemParams
    mortar : Prony (default :func:`paper_mortar`) or Elastic
    aggregate : Elastic (default :func:`paper_aggregate`)
    fields : bool
        Also compute per-element stresses, peak von Mises and per-stone means.

    Raises
    ------
    SolverError for unsupported components, degenerate elements, failed or
    non-finite solves. ConfigError for bad frequencies.
    """
    mortar = paper_mortar() if mortar is None else mortar
    aggregate = paper_aggregate() if aggregate is None else aggregate
    freq = np.atleast_1d(np.asarray(frequencies, dtype=float))
    if freq.ndim != 1 or len(freq) == 0:
        raise ConfigError("frequencies", frequencies, "a non-empty sequence of frequencies in Hz")
    G = np.atleast_1d(mortar.G_star(freq))  # raises ConfigError on bad values
    timings = {}
    t0 = time.perf_counter()
    system = assemble(mesh, params, mortar, aggregate)
    timings["assemble_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    u, sinfo = solve_system(system, G, params, fields=fields)
    timings["solve_s"] = time.perf_counter() - t1
    q = sinfo.pop("outputs")  # m @ u: the mean top displacement of every frequency
    E = system.sigma / (q / system.H)  # = System.modulus(u)
    if not np.all(np.isfinite(E)) or np.any(np.abs(E) <= 0):
        raise SolverError(f"non-finite or zero modulus {E}")
    out = dict(frequency=freq, E_star=E)
    if fields:
        t2 = time.perf_counter()
        stresses, vms, pstress, pvm = [], [], [], []
        fm = system.mesh
        sel = (fm.phase == PHASE_AGGREGATE) & (fm.particle >= 0)
        pids = np.unique(fm.particle[sel])
        area = system.element_areas()
        idx = np.searchsorted(pids, fm.particle[sel])
        wsum = np.bincount(idx, weights=area[sel], minlength=len(pids))
        for k, g in enumerate(G):
            s = _element_stress(system, system.expand(u[k]), g)
            vm = peak_von_mises(s)
            ps = np.zeros((len(pids), 3), complex)
            for c in range(3):
                ps[:, c] = (np.bincount(idx, weights=(s[sel, c] * area[sel]).real, minlength=len(pids))
                            + 1j * np.bincount(idx, weights=(s[sel, c] * area[sel]).imag, minlength=len(pids))) / wsum
            pvm.append(np.bincount(idx, weights=vm[sel] * area[sel], minlength=len(pids)) / wsum)
            stresses.append(s[:, :3])
            vms.append(vm)
            pstress.append(ps)
        out.update(
            stress=np.array(stresses), von_mises=np.array(vms), particle_ids=pids,
            particle_stress=np.array(pstress), particle_von_mises=np.array(pvm),
        )
        for name in ("stress", "von_mises", "particle_stress", "particle_von_mises"):
            if not np.all(np.isfinite(out[name])):
                raise SolverError(f"non-finite {name}")
        timings["fields_s"] = time.perf_counter() - t2
    timings["total_s"] = time.perf_counter() - t0
    info = dict(system.info)
    info.update(sinfo)
    info["solver"] = params.solver.method
    return Modulus(timings=timings, info=info, **out)
