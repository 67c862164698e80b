"""Sparse direct solvers for the FEM systems, behind one function.

The FEM matrices (:mod:`pfcmc.fem.modulus`) are ``K = Ka + G Km`` with ``Ka``, ``Km``
real symmetric positive semi-definite and ``Re G, Im G >= 0``: ``K`` is
complex *symmetric* (``K = K^T``, not Hermitian) and its Hermitian part is
positive definite, so a symmetric factorisation without pivoting is stable.
The real systems of the ``reuse`` strategy (``Ka + c Km``, ``c > 0``) are SPD.

Backends (:data:`BACKENDS`)
---------------------------
``"superlu"``
    SciPy's SuperLU (always available, single-threaded): LU of the full
    matrix with a minimum-degree ordering of ``K + K^T`` and diagonal pivots
    (``SymmetricMode``). Every factorisation computes its own ordering:
    reusing the first one (the next matrix permuted symmetrically and
    factorised in natural order) gave the same fill but was 6x slower (30 x 45
    mm draft sample, 56k DOFs, 3 frequencies: 56 s CPU against 9 s), so it
    was removed.
``"pardiso"``
    Intel oneMKL PARDISO called through ``ctypes`` on ``libmkl_rt`` (the PyPI
    package ``mkl``; ``pypardiso`` depends on it and is not used itself: it
    only does real matrices). Complex symmetric matrices use ``mtype = 6``
    (the upper triangle only, Bunch-Kaufman pivoting), real SPD ones
    ``mtype = 2`` (Cholesky); minimum-degree ordering (:data:`PARDISO_ORDERING`);
    0-based CSR.
    The analysis (ordering + symbolic factorisation, phase 11) is reused by
    :class:`Solver` for matrices with the same pattern (only phase 22 runs).
    Real SPD matrices whose entries come in 2 x 2 node blocks (the two
    displacement components of each node next to each other, as the
    reduced FEM systems with both components of a constrained node fixed)
    are handed over in 2 x 2 block CSR (``iparm[36] = 2``, see
    :func:`_block_upper`): PARDISO then orders and analyses the node graph,
    a quarter of the entries. Measured on the full 100 x 150 mm window at
    ``standard`` (P3, 1.29 M DOFs, one thread): analysis 3.3-3.6 -> 1.25 s
    CPU and its permanent memory 749 -> 254 MiB, the same fill (70 M
    entries), factorisation about equal, a triangular solve 0.18 -> 0.27 s.
    A caller may hand over the block triangle itself (:class:`BlockUpper`,
    :func:`block_upper`) and free its CSR first. After a real Cholesky
    without perturbed pivots the matrix values are not kept (the solve phase
    reads only the factor when no iterative refinement runs; see
    ``_Pardiso.factor``).
    PARDISO never stops on a zero pivot: it perturbs it (``iparm[13]`` counts
    them). For the matrices above no pivot is that small unless the matrix is
    singular, so any perturbed pivot raises :class:`SolverError`.
``"auto"``
    ``"pardiso"`` when MKL can be loaded, else ``"superlu"`` (measured:
    results/bench_solver.md).

Threads: SuperLU has one. PARDISO uses ``threads`` OpenMP threads, set for
the calling thread only (``mkl_set_num_threads_local``) and restored after
each call; ``threads=None`` takes ``MKL_NUM_THREADS``, else
``OMP_NUM_THREADS``, else **1** (the study runner runs one worker per core).

Every backend raises :class:`pfcmc.errors.SolverError` on a singular matrix
(an exactly zero pivot for SuperLU, a perturbed pivot for PARDISO) and on
non-finite values; the caller still checks the residual of the solution.
"""
from __future__ import annotations

import ctypes
import glob
import logging
import os
import sys
import time
from ctypes.util import find_library

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .node_blocks import merged_sum, symmetric_product
from ...errors import ConfigError, SolverError

log = logging.getLogger(__name__)

#: accepted values of ``backend``
BACKENDS = ("auto", "superlu", "pardiso")


# ----------------------------------------------------------------------------
# threads
# ----------------------------------------------------------------------------
def default_threads() -> int:
    """``MKL_NUM_THREADS``, else ``OMP_NUM_THREADS``, else 1."""
    for name in ("MKL_NUM_THREADS", "OMP_NUM_THREADS"):
        v = os.environ.get(name, "").strip()
        if v:
            try:
                n = int(v.split(",")[0])
            except ValueError:
                continue
            if n >= 1:
                return n
    return 1


def _threads(threads) -> int:
    if threads is None:
        return default_threads()
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise ConfigError("threads", threads, "an integer >= 1 or None")
    return int(threads)


# ----------------------------------------------------------------------------
# MKL PARDISO through ctypes
# ----------------------------------------------------------------------------
_MKL = None  # ctypes.CDLL | False (tried, absent)


def _load_mkl():
    """``libmkl_rt`` (from the ``mkl`` wheel in this environment, or the system), or None."""
    global _MKL
    if _MKL is not None:
        return _MKL or None
    cands = []
    env = os.environ.get("PYPARDISO_MKL_RT")
    if env:
        cands.append(env)
    for pre in dict.fromkeys((sys.prefix, sys.base_prefix)):
        cands += sorted(glob.glob(os.path.join(pre, "lib", "libmkl_rt.so*")), key=len)
        cands += sorted(glob.glob(os.path.join(pre, "Library", "bin", "mkl_rt*.dll")), key=len)
    for name in ("mkl_rt", "mkl_rt.2", "mkl_rt.1"):
        f = find_library(name)
        if f:
            cands.append(f)
    for c in cands:
        try:
            lib = ctypes.CDLL(c)
            lib.pardiso  # noqa: B018  (symbol check)
        except (OSError, AttributeError):
            continue
        P = ctypes.POINTER
        i32p = P(ctypes.c_int32)
        lib.pardiso.argtypes = [P(ctypes.c_int64), i32p, i32p, i32p, i32p, i32p, ctypes.c_void_p, i32p, i32p,
                                i32p, i32p, i32p, i32p, ctypes.c_void_p, ctypes.c_void_p, i32p]
        lib.pardiso.restype = None
        lib.MKL_Set_Num_Threads_Local.argtypes = [ctypes.c_int]
        lib.MKL_Set_Num_Threads_Local.restype = ctypes.c_int
        _MKL = lib
        log.debug("MKL PARDISO from %s", c)
        return lib
    _MKL = False
    return None


def available() -> list[str]:
    """Backends usable in this environment (``"auto"`` excluded)."""
    out = ["superlu"]
    if _load_mkl() is not None:
        out.append("pardiso")
    return out


def resolve(backend: str) -> str:
    """The concrete backend ``"auto"`` (or a name) stands for here; ConfigError if unknown/unavailable."""
    if backend not in BACKENDS:
        raise ConfigError("backend", backend, f"one of {list(BACKENDS)}")
    if backend == "auto":
        return "pardiso" if _load_mkl() is not None else "superlu"
    if backend not in available():
        raise ConfigError("backend", backend, f"one available here: {available()} (pardiso needs the 'mkl' package)")
    return backend


#: PARDISO fill-reducing ordering (iparm[1]): 0 = minimum degree, 2 = METIS
#: nested dissection. Minimum degree gave 4-5 % less fill and a 3x cheaper
#: analysis on the P2 meshes of deposited samples (55k to 1.5M DOFs,
#: results/bench_solver_ordering.md), so it is the default.
PARDISO_ORDERING = {"md": 0, "metis": 2}
_PARDISO_ORDERING = PARDISO_ORDERING["md"]

_PARDISO_ERRORS = {
    -1: "input inconsistent", -2: "not enough memory", -3: "reordering problem",
    -4: "zero pivot, numerical factorisation or iterative refinement problem",
    -5: "unclassified (internal) error", -6: "reordering failed", -7: "diagonal matrix is singular",
    -8: "32-bit integer overflow problem", -9: "not enough memory for OOC", -10: "error opening OOC files",
    -11: "read/write error with OOC files", -12: "pardiso_64 called from 32-bit library",
}


def full_from_upper(U) -> sp.csr_matrix:
    """The symmetric matrix whose upper triangle (diagonal included) is ``U``."""
    U = sp.csr_matrix(U)
    return (U + sp.triu(U, k=1, format="csr").T).tocsr()


def symmetric_matvec(U, x, diag=None):
    """``A @ x`` for the symmetric ``A`` stored as its upper triangle ``U`` (no full copy).

    ``diag``: ``U.diagonal()`` if already known.
    """
    d = U.diagonal() if diag is None else diag
    if np.iscomplexobj(x) and not np.iscomplexobj(U.data):
        return symmetric_matvec(U, x.real, d) + 1j * symmetric_matvec(U, x.imag, d)
    return U @ x + U.T @ x - d * x


def _is_sorted_upper(U) -> bool:
    """CSR, every row starting with its stored diagonal entry, no entry below it, sorted."""
    if not sp.isspmatrix_csr(U) or U.shape[0] != U.shape[1] or not U.has_sorted_indices:
        return False
    n = U.shape[0]
    if np.any(np.diff(U.indptr) == 0):
        return False
    return bool(np.array_equal(U.indices[U.indptr[:-1]], np.arange(n)))


#: smallest share of stored entries in the 2 x 2 blocks (diagonal blocks: 3 of 4 in
#: the upper triangle) for the block format; below it the padding costs more than
#: the smaller graph saves
BLOCK_FILL_MIN = 0.95


def _block_upper(U: sp.csr_matrix):
    """2 x 2 block upper triangle of the sorted upper-triangle CSR ``U`` (even size), or None.

    Returns ``(indptr, indices, values (nb, 2, 2) row-major)`` with every
    diagonal block whole (its lower entry mirrored from the upper one), or
    None when fewer than :data:`BLOCK_FILL_MIN` of the block entries would be
    stored ones (the DOFs are not paired by node).
    """
    n = U.shape[0]
    if n % 2 or n == 0:
        return None
    B = U.tobsr(blocksize=(2, 2))
    nblk = B.indptr[-1]
    ndiag = n // 2
    if U.nnz < BLOCK_FILL_MIN * (4 * nblk - ndiag):
        return None
    B.sort_indices()
    rows = np.repeat(np.arange(n // 2), np.diff(B.indptr))
    if np.any(B.indices < rows) or not np.array_equal(B.indices[B.indptr[:-1]], np.arange(n // 2)):
        return None  # not an upper triangle with every diagonal block stored
    data = B.data  # this function's own conversion: mirrored in place
    first = B.indptr[:-1]  # diagonal block = first block of each block row
    data[first, 1, 0] = data[first, 0, 1]
    return B.indptr.astype(np.int32), B.indices.astype(np.int32), data


class BlockUpper:
    """A real symmetric matrix as its 2 x 2 block upper triangle (what PARDISO's block input takes).

    ``indptr``, ``indices`` (int32, block rows and columns) and ``data``
    (nb, 2, 2), every diagonal block whole; made by :func:`block_upper`.
    Handing this to :func:`factorize` instead of the scalar upper triangle
    lets the caller drop the CSR before the factorisation: on the full 100 x
    150 mm window at ``standard`` the CSR of ``Ka + c Km`` is 236 MiB that
    would otherwise stay resident through the numerical factorisation, the
    peak of the solve.
    """

    def __init__(self, indptr, indices, data, n: int):
        self.indptr, self.indices, self.data, self.n = indptr, indices, data, int(n)
        self.shape = (self.n, self.n)
        self.dtype = data.dtype

    def tocsr(self) -> sp.csr_matrix:
        """The scalar upper triangle (diagonal included) in sorted CSR."""
        B = sp.bsr_matrix((self.data, self.indices, self.indptr), shape=self.shape)
        return sp.triu(B, format="csr")


def _paired_blocks(U):
    """The 2 x 2 block upper triangle of ``U`` by index arithmetic, or None unless its pattern pairs exactly.

    ``U``: real sorted upper-triangle CSR (diagonal stored) whose every node
    block is whole (as :func:`pfcmc.fem.elasticity.assemble_stiffness` gives for
    each phase when the reduction keeps or removes nodes whole): scalar row
    ``2r`` holds columns ``2c, 2c+1`` for every block column ``c >= r`` and
    row ``2r+1`` holds ``2r+1``, then the same pairs for ``c > r``. Returns a
    SciPy BSR matrix (sorted, diagonal blocks mirrored) or None when any row
    departs from that (then the caller converts by SciPy's own route).
    """
    n = U.shape[0]
    if n % 2 or U.shape[1] != n or not U.has_sorted_indices:
        return None
    ip, ind, val = U.indptr, U.indices, U.data
    L = np.diff(ip)
    Le, Lo = L[0::2], L[1::2]
    mb = Le // 2  # blocks per block row
    if np.any(Le % 2) or not np.array_equal(Lo, np.where(mb > 0, Le - 1, 0)):
        return None
    bptr = np.concatenate([[0], np.cumsum(mb)])
    nblk = int(bptr[-1])
    has = mb > 0
    od0 = ip[1::2][has]  # odd rows: their diagonal entry comes first
    kind = np.repeat(np.tile(np.array([0, 1], np.int8), n // 2), L)  # entry on an even (0) / odd (1) row
    kind[od0] = 2
    ev = np.flatnonzero(kind == 0).reshape(-1, 2)  # even rows: entries (2j, 2j+1) are block j's top row
    od = np.flatnonzero(kind == 1).reshape(-1, 2)  # odd rows past the diagonal: the bottom rows of the others
    del kind
    cols = ind[ev[:, 0]]
    if np.any(cols % 2) or np.any(ind[ev[:, 1]] != cols + 1):
        return None
    data = np.empty((nblk, 2, 2))
    data[:, 0, 0], data[:, 0, 1] = val[ev[:, 0]], val[ev[:, 1]]
    first = bptr[:-1][has]  # the diagonal block leads each block row
    diag = 2 * np.flatnonzero(has)
    if np.any(cols[first] != diag) or np.any(ind[od0] != diag + 1):
        return None
    data[first, 1, 1] = val[od0]
    data[first, 1, 0] = data[first, 0, 1]
    other = np.ones(nblk, bool)
    other[first] = False
    if np.any(ind[od[:, 0]] != cols[other]) or np.any(ind[od[:, 1]] != cols[other] + 1):
        return None
    data[other, 1, 0], data[other, 1, 1] = val[od[:, 0]], val[od[:, 1]]
    return sp.bsr_matrix((data, (cols // 2).astype(np.int32), bptr.astype(np.int32)), shape=U.shape)


class NodeBlocks:
    """A real symmetric matrix whose DOFs pair by node, stored as its 2 x 2 block upper triangle.

    What :mod:`pfcmc.fem.modulus` keeps of ``Ka`` and ``Km`` when every node's two
    DOFs are kept or removed together (a fixed bottom, no platen tie): the
    node-block pattern ``indptr``, ``indices`` (int32, block rows and
    columns, sorted, every stored block row led by its diagonal block) and
    ``data`` (nblk, 2, 2), block-major, diagonal blocks whole (the layout of
    :mod:`pfcmc.fem.linalg.node_blocks`). One int32 index per four values instead of one per
    value: on the full 100 x 150 mm window at ``standard`` 103 instead of 135
    MiB for the stone matrix. ``A @ x`` is one compiled pass over the blocks
    (:meth:`matvec`); :class:`BlockUpper`, what PARDISO takes, is made from
    two of these by :func:`block_upper_sum`.
    """

    def __init__(self, indptr, indices, data, n: int):
        self.indptr, self.indices, self.n = indptr, indices, int(n)
        self.data = np.ascontiguousarray(data, float).reshape(-1, 2, 2)
        self.shape = (self.n, self.n)
        self.dtype = np.dtype(float)
        self._rows = np.flatnonzero(np.diff(indptr) > 0).astype(np.int32)  # block rows holding blocks
        self._dpos = indptr[:-1][self._rows]  # their diagonal blocks (each leads its row)

    @classmethod
    def from_upper(cls, U):
        """The node blocks of the real sorted upper-triangle CSR ``U``, or None unless its DOFs pair exactly."""
        if not sp.isspmatrix_csr(U) or np.iscomplexobj(U.data):
            return None
        B = _paired_blocks(U)
        if B is None:
            return None
        return cls(B.indptr.astype(np.int32, copy=False), B.indices.astype(np.int32, copy=False), B.data,
                   n=U.shape[0])

    @property
    def nnz(self) -> int:
        """Stored scalar entries of the upper triangle (a diagonal block's lower entry not counted)."""
        return 4 * len(self.indices) - int(np.count_nonzero(np.diff(self.indptr)))

    def diagonal(self) -> np.ndarray:
        d = np.zeros(self.n)
        d[2 * self._rows], d[2 * self._rows + 1] = self.data[self._dpos, 0, 0], self.data[self._dpos, 1, 1]
        return d

    def support(self) -> np.ndarray:
        """Bool (n,): the DOFs whose row of the symmetric matrix holds a block."""
        nb = self.n // 2
        rows = np.diff(self.indptr) > 0
        rows[self.indices] = True
        return np.repeat(rows, 2) if nb else rows

    def matvec(self, x):
        """``A @ x`` of the whole symmetric matrix, ``x`` (n,) real or complex."""
        return symmetric_product(self.indptr, self.indices, self.data, x)

    def bsr(self) -> sp.bsr_matrix:
        """The block upper triangle as a SciPy BSR matrix (sharing the values)."""
        return sp.bsr_matrix((self.data, self.indices, self.indptr), shape=self.shape)

    def tocsr(self) -> sp.csr_matrix:
        """The scalar upper triangle (diagonal included) in sorted CSR: what the assembly would give."""
        U = sp.triu(self.bsr(), format="csr")
        U.sort_indices()
        return U


def upper_sum(A, B, c):
    """Scalar sorted upper-triangle CSR of ``A + c B`` for upper triangles in CSR or :class:`NodeBlocks`."""
    if isinstance(A, NodeBlocks):
        A = A.tocsr()
    if isinstance(B, NodeBlocks):
        B = B.tocsr()
    return (A + c * B).tocsr()


def _valid_triangle(indptr, indices, nb: int) -> bool:
    """Every block row holds blocks and is led by its diagonal block (a valid SPD block triangle)."""
    return not np.any(np.diff(indptr) == 0) and np.array_equal(indices[indptr[:-1]], np.arange(nb))


def block_upper_sum(A, B, c: float):
    """``A + c B`` for real upper triangles ``A``, ``B``: a :class:`BlockUpper` when both pair by node.

    ``A``, ``B``: :class:`NodeBlocks` or sorted upper-triangle CSR. Two
    :class:`NodeBlocks` are merged row by row in one compiled pass
    (:func:`pfcmc.fem.linalg.node_blocks.merged_sum`: on the full 100 x 150 mm window at
    ``standard`` 0.07 s, 0.2-0.3 s when its 180 MiB are fresh pages, where
    SciPy's BSR sum took 0.4 s; the union of two int32 patterns, at most
    2**31 - 1 blocks as PARDISO's input allows). CSR inputs are
    put in 2 x 2 blocks by index arithmetic (:func:`_paired_blocks`) and
    added by SciPy's BSR sum; both are exact where the scalar sum is not
    node-paired (CSR addition drops entries that sum to an exact zero), and
    give the same bits. Falls back to ``block_upper`` of the scalar CSR sum
    otherwise.
    """
    nb = A.shape[0] // 2
    if isinstance(A, NodeBlocks) and isinstance(B, NodeBlocks):
        indptr, indices, data = merged_sum(A.indptr, A.indices, A.data, B.indptr, B.indices, B.data, c)
        if not _valid_triangle(indptr, indices, nb):
            return block_upper(upper_sum(A, B, c))
        return BlockUpper(indptr.astype(np.int32), indices, data, n=A.shape[0])

    def blocks(X):
        if isinstance(X, NodeBlocks):
            return X.bsr()
        return _paired_blocks(X) if sp.isspmatrix_csr(X) and not np.iscomplexobj(X.data) else None

    a = blocks(A)
    b = blocks(B) if a is not None else None
    if a is None or b is None:
        return block_upper(upper_sum(A, B, c))
    b.data = b.data * c
    K = a + b
    del a, b
    K.sort_indices()
    if not _valid_triangle(K.indptr, K.indices, nb):
        return block_upper(upper_sum(A, B, c))  # a node without its diagonal block: not a valid SPD triangle
    nblk = int(K.indptr[-1])
    return BlockUpper(K.indptr.astype(np.int32, copy=False), K.indices[:nblk].astype(np.int32),
                      K.data[:nblk].copy(), n=A.shape[0])


def block_upper(U):
    """:class:`BlockUpper` of the real sorted upper triangle ``U`` when its DOFs pair by node, else ``U``."""
    if not sp.issparse(U) or np.iscomplexobj(U.data) or not _is_sorted_upper(U):
        return U
    b = _block_upper(U)
    return U if b is None else BlockUpper(*b, n=U.shape[0])


class _Pardiso:
    """One PARDISO instance (its ``pt`` handle): analysis once, factorisations, solves.

    ``upper=True``: ``A`` is already the sorted upper triangle with every
    diagonal entry stored (:func:`pfcmc.fem.elasticity.assemble_stiffness` with
    ``upper=True``); it is checked and used as is (else converted).
    """

    def __init__(self, A: sp.spmatrix, threads: int, upper: bool = False, perm: np.ndarray | None = None):
        self.lib = _load_mkl()
        if self.lib is None:
            raise ConfigError("backend", "pardiso", f"one available here: {available()}")
        self.threads = threads
        self.complex = np.iscomplexobj(A.data)
        self.dtype = np.complex128 if self.complex else np.float64
        self.mtype = 6 if self.complex else 2  # complex symmetric / real SPD
        self.n = A.shape[0]
        self.upper = upper
        U, blocks = self._input(A, blocks=not self.complex)
        self.block = 2 if blocks is not None else 1
        if blocks is not None:
            self.indptr, self.indices, vals = blocks[0], blocks[1], blocks[2].ravel()
        else:
            self.indptr, self.indices, vals = U.indptr.astype(np.int32), U.indices.astype(np.int32), U.data
        self.pt = np.zeros(64, np.int64)
        self.iparm = np.zeros(64, np.int32)
        ip = self.iparm
        ip[0] = 1  # no solver defaults
        ip[1] = _PARDISO_ORDERING
        self.perm = np.zeros(1, np.int32)
        if perm is not None:  # the caller's elimination order of the (block) rows, out[new] = old
            perm = np.asarray(perm, np.int32)
            if self.block == 1 and 2 * len(perm) == self.n:  # node order of a scalar matrix: both DOFs
                perm = np.stack([2 * perm, 2 * perm + 1], axis=1).ravel().astype(np.int32)
            if len(perm) != self.n // self.block:
                raise ValueError(f"perm has {len(perm)} entries for {self.n // self.block} rows")
            self.perm = np.array(perm, np.int32)  # PARDISO reads it in the analysis; ours, not the caller's
            ip[4] = 1
        ip[7] = 0  # iterative refinement: automatic (only after perturbed pivots)
        ip[9] = 8 if self.mtype == 6 else 7  # pivot perturbation 1e-8 / 1e-7 (MKL defaults)
        ip[10] = 0  # no scaling (Hermitian part positive definite: not needed)
        ip[12] = 0  # no weighted matching
        ip[17] = -1  # report nnz(L)
        ip[20] = 1  # Bunch-Kaufman 1x1/2x2 pivots (mtype 6)
        ip[34] = 1  # 0-based indices
        ip[36] = 2 if self.block == 2 else 0  # 2 x 2 block CSR
        self._alive = False
        self.nnz_factor = 0
        self._first = (A, vals)  # the analysed matrix's values: its first factor() needs no new triangle
        self.analyse_s = self._call(11, vals)
        self._alive = True
        self.nnz_factor = int(ip[17]) * self.block ** 2  # entries (blocks of 4 in block format)

    def _input(self, A, blocks: bool):
        """``(U, blocks)``: A's sorted upper triangle (None for a :class:`BlockUpper`) and, when
        ``blocks``, its 2 x 2 block triple ``(indptr, indices, data)`` (None when not node-paired)."""
        if isinstance(A, BlockUpper):
            return None, (A.indptr, A.indices, A.data)
        U = self._upper(A)
        return U, (_block_upper(U) if blocks else None)

    def _upper(self, A):
        """Upper triangle in CSR with every diagonal entry stored (PARDISO needs them), sorted."""
        if self.upper and _is_sorted_upper(A):
            return A
        A = sp.csr_matrix(A)
        if A.shape[0] != A.shape[1]:
            raise SolverError(f"matrix is not square: {A.shape}")
        C = sp.triu(A, format="coo")
        n = A.shape[0]
        r = np.concatenate([C.row, np.arange(n)])
        c = np.concatenate([C.col, np.arange(n)])
        v = np.concatenate([C.data, np.zeros(n, C.data.dtype)])
        U = sp.csr_matrix((v, (r, c)), shape=(n, n))  # duplicates summed; explicit zeros kept
        U.sort_indices()
        return U

    def _values(self, A):
        """Values of A's upper triangle in this instance's pattern (same pattern required)."""
        first, self._first = self._first, None
        if first is not None and first[0] is A:
            return np.ascontiguousarray(first[1], dtype=self.dtype)
        U, blocks = self._input(A, blocks=self.block == 2)
        if self.block == 2:
            if blocks is None:
                raise ValueError("matrix pattern differs from the analysed one")
            indptr, indices, data = blocks
            data = data.ravel()
        elif U is None:  # blocks handed to an instance that analysed scalar entries
            raise ValueError("matrix pattern differs from the analysed one")
        else:
            indptr, indices, data = U.indptr, U.indices, U.data
        if len(indices) != len(self.indices) or not (np.array_equal(indptr, self.indptr)
                                                     and np.array_equal(indices, self.indices)):
            raise ValueError("matrix pattern differs from the analysed one")
        return np.ascontiguousarray(data, dtype=self.dtype)

    def _call(self, phase, a, b=None, x=None, nrhs=1):
        lib = self.lib
        i32 = ctypes.c_int32
        err = i32(0)
        a = np.ascontiguousarray(a, dtype=self.dtype)
        self._a = a  # kept alive between phases (the solve phase gets it again; see factor() for real Cholesky)
        perm = self.perm
        bp = b.ctypes.data if b is not None else None
        xp = x.ctypes.data if x is not None else None
        prev = lib.MKL_Set_Num_Threads_Local(int(self.threads))
        t0 = time.perf_counter()
        try:
            lib.pardiso(self.pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), ctypes.byref(i32(1)),
                        ctypes.byref(i32(1)), ctypes.byref(i32(self.mtype)), ctypes.byref(i32(phase)),
                        ctypes.byref(i32(self.n // self.block)), a.ctypes.data,
                        self.indptr.ctypes.data_as(ctypes.POINTER(i32)),
                        self.indices.ctypes.data_as(ctypes.POINTER(i32)),
                        perm.ctypes.data_as(ctypes.POINTER(i32)), ctypes.byref(i32(nrhs)),
                        self.iparm.ctypes.data_as(ctypes.POINTER(i32)), ctypes.byref(i32(0)), bp, xp,
                        ctypes.byref(err))
        finally:
            lib.MKL_Set_Num_Threads_Local(prev)
        dt = time.perf_counter() - t0
        if err.value != 0:
            msg = _PARDISO_ERRORS.get(err.value, "unknown error")
            if phase != -1:
                self.release()
            raise SolverError(f"PARDISO phase {phase} failed: error {err.value} ({msg})")
        return dt

    def factor(self, A) -> float:
        a = self._values(A)
        if not np.all(np.isfinite(a)):
            raise SolverError("non-finite matrix entries")
        dt = self._call(22, a)
        npert = int(self.iparm[13])
        if npert > 0:
            raise SolverError(f"PARDISO perturbed {npert} tiny pivots: the matrix is singular or nearly so")
        if self.mtype == 2 and int(self.iparm[7]) == 0:
            # Cholesky without perturbed pivots and no iterative refinement asked for: the
            # solve phase reads only the factor, not the matrix values, so they need not stay
            # resident (176 MiB on the full window at standard). A zero-filled array of the same
            # size stands in (its pages are never touched, so it costs no memory; were a
            # future MKL to read it, solutions would be wrong, not memory unsafe, and
            # test_pardiso_solve_after_factor_matches_superlu fails).
            self._a = np.zeros(self._a.size, self.dtype)
        return dt

    def solve(self, b):
        b = np.asarray(b)
        one = b.ndim == 1
        B = b.reshape(self.n, -1)
        if not self.complex and np.iscomplexobj(B):  # real factor, complex right-hand side: one call
            X = self._solve(np.hstack([B.real, B.imag]))
            k = B.shape[1]
            X = X[:, :k] + 1j * X[:, k:]
        else:
            X = self._solve(B)
        return X[:, 0] if one else X

    def _solve(self, B):
        B = np.asfortranarray(B, dtype=self.dtype)
        X = np.zeros_like(B, order="F")
        self._call(33, self._a, B, X, nrhs=B.shape[1])
        return X

    def memory_MiB(self) -> float:
        """PARDISO's own peak memory report: max(analysis, permanent + factorisation), MiB."""
        ip = self.iparm
        return max(int(ip[14]), int(ip[15]) + int(ip[16])) / 1024.0

    def release(self):
        if self._alive and self.lib is not None:
            self._alive = False
            try:
                self._call(-1, np.zeros(1, self.dtype))
            except SolverError:  # pragma: no cover
                pass

    def __del__(self):
        try:
            self.release()
        except Exception:  # pragma: no cover  (interpreter shutdown)
            pass


# ----------------------------------------------------------------------------
# factor objects
# ----------------------------------------------------------------------------
class Factor:
    """A factorised matrix: ``solve(b)`` for (n,) or (n, k) right-hand sides.

    Attributes: ``backend``, ``n``, ``nnz_factor`` (entries of the factors),
    ``analyse_s`` (ordering + symbolic, 0 when reused), ``factor_s``.
    """

    backend = ""

    def solve(self, b):  # pragma: no cover - interface
        raise NotImplementedError

    def release(self):
        """Free the factor's memory now (also done when it is garbage-collected)."""


class _SuperLUFactor(Factor):
    backend = "superlu"

    def __init__(self, K, upper: bool = False):
        K = sp.csc_matrix(full_from_upper(K) if upper else K)
        if K.shape[0] != K.shape[1]:
            raise SolverError(f"matrix is not square: {K.shape}")
        if not np.all(np.isfinite(K.data)):
            raise SolverError("non-finite matrix entries")
        self.n = K.shape[0]
        t0 = time.perf_counter()
        try:
            self.lu = spla.splu(K, permc_spec="MMD_AT_PLUS_A", options=dict(SymmetricMode=True, DiagPivotThresh=0.0))
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise SolverError(f"sparse factorisation failed: {exc}") from None
        self.factor_s = time.perf_counter() - t0
        self.analyse_s = 0.0  # not separable in SciPy's SuperLU: inside factor_s
        self.nnz_factor = int(self.lu.L.nnz + self.lu.U.nnz)

    def solve(self, b):
        b = np.asarray(b)
        if np.iscomplexobj(b) and self.lu.L.dtype.kind != "c":  # real factor, complex right-hand side
            return self.lu.solve(np.ascontiguousarray(b.real)) + 1j * self.lu.solve(np.ascontiguousarray(b.imag))
        return self.lu.solve(b)

    def release(self):
        self.lu = None


class _PardisoFactor(Factor):
    backend = "pardiso"

    def __init__(self, K, threads, handle: _Pardiso | None = None, upper: bool = False,
                 perm: np.ndarray | None = None):
        self.n = K.shape[0]
        reused = handle is not None
        self.h = handle if reused else _Pardiso(K, threads, upper, perm)
        self.analyse_s = 0.0 if reused else self.h.analyse_s
        self.factor_s = self.h.factor(K)
        self.nnz_factor = self.h.nnz_factor

    def solve(self, b):
        return self.h.solve(b)

    def memory_MiB(self):
        return self.h.memory_MiB()

    def release(self):
        self.h.release()


def factorize(K, backend: str = "auto", threads: int | None = None, upper: bool = False,
              perm: np.ndarray | None = None) -> Factor:
    """Factorise the sparse square matrix ``K`` (complex symmetric or real SPD).

    Returns a :class:`Factor` with ``.solve(b)``. ``backend`` in
    :data:`BACKENDS`; ``threads`` for PARDISO (None: :func:`default_threads`).
    ``upper``: ``K`` holds only the upper triangle of the symmetric matrix.
    ``perm``: PARDISO's elimination order (``perm[new] = old``) of the 2 x 2
    node blocks (of the DOF pairs ``2 r, 2 r + 1`` when ``K`` is factorised
    as scalars), e.g. :func:`pfcmc.fem.linalg.ordering.node_order`; None: its own
    minimum degree. SuperLU ignores it. Raises SolverError on a singular
    matrix, ConfigError on a bad backend.
    """
    name = resolve(backend)
    if name == "superlu":
        return _SuperLUFactor(K.tocsr() if isinstance(K, BlockUpper) else K, upper)
    return _PardisoFactor(K, _threads(threads), upper=upper, perm=perm)


class Solver:
    """Factorisations of a sequence of matrices with one sparsity pattern.

    PARDISO: the first :meth:`factorize` computes the ordering and symbolic
    analysis (phase 11); the next ones reuse it when ``reuse=True`` (phase 22
    only). A matrix with another pattern starts a new analysis. Only the
    latest factor is valid (they share one handle). SuperLU: every matrix is
    factorised afresh (see the module docstring).
    """

    def __init__(self, backend: str = "auto", threads: int | None = None, reuse: bool = True):
        self.backend = resolve(backend)
        self.threads = _threads(threads) if self.backend == "pardiso" else 1
        self.reuse = reuse
        self._h = None  # _Pardiso handle
        self._pattern = None

    def _same_pattern(self, K):
        K = sp.csr_matrix(K)
        key = (K.shape, K.nnz)
        if self._pattern is not None and self._pattern[0] == key and np.array_equal(self._pattern[1], K.indptr) \
                and np.array_equal(self._pattern[2], K.indices):
            return True
        self._pattern = (key, K.indptr.copy(), K.indices.copy())
        return False

    def factorize(self, K, upper: bool = False) -> Factor:
        K = sp.csr_matrix(K)
        K.sort_indices()
        if self.backend == "superlu":
            return _SuperLUFactor(K, upper)
        same = self.reuse and self._same_pattern(K)
        if same and self._h is not None and self._h.complex == np.iscomplexobj(K.data) and self._h._alive \
                and self._h.upper == upper:
            return _PardisoFactor(K, self.threads, handle=self._h)
        if self._h is not None:
            self._h.release()
        f = _PardisoFactor(K, self.threads, upper=upper)
        self._h = f.h if self.reuse else None
        return f

    def release(self):
        if self._h is not None:
            self._h.release()
            self._h = None
