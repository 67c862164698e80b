"""The 2 x 2 node-block upper triangle: its pattern, summation, the sum of two, the product.

A node-paired symmetric matrix (both DOFs of every node kept or removed
together: a fixed bottom, no platen tie) is stored as the upper triangle of
its 2 x 2 node blocks: ``indptr`` (nb + 1,), ``indices`` (nblk,) int32, block
rows sorted and each led by its diagonal block, ``data`` (nblk, 2, 2)
block-major (the layout PARDISO's block input reads), every diagonal block
whole and symmetric.

Why compiled (Cython, ``pfcmc/fem/linalg/_node_blocks.pyx``)
--------------------------------------------
On the full 100 x 150 mm window at ``standard`` (P3, 170k elements, 645k
nodes) these steps are loops over 5 M blocks or 9 M element pairs with a few
operations each. As NumPy/SciPy array operations they needed sorts, index
arithmetic and temporaries of their own: the pattern 1.7 s (a CSR sort of
every node pair numbered by arithmetic), the sum into blocks 0.5 s
(``np.add.at`` and masked copies), ``Ka + c Km`` 0.4 s (SciPy's BSR sum), a
product 89 ms (eight scalar CSR/CSC products and a diagonal correction). As
one sequential pass each they cost what their arithmetic and memory traffic
cost (README, "Frequency sweep"). Cython rather than a JIT: numba did the
same in the same time, but its import and code loading keep ~150 MiB resident
in every process, a tenth of the 1.5 GB a full-window sample may use, and
cost ~0.6 s per fresh process; the extension module costs neither. It is
built by ``pip install`` (``setup.py``).

All loops run in a fixed order: the same input gives the same bits.
"""
from __future__ import annotations

import numpy as np

try:
    from . import _node_blocks as _blocks
except ImportError as exc:  # pragma: no cover - an install problem, not a runtime one
    raise ImportError("pfcmc's compiled module pfcmc.fem.linalg._node_blocks is missing: install pfcmc with pip "
                      "(`pip install -e .` from a checkout builds it; it needs a C compiler)") from exc


def condense_pairs(K: np.ndarray, nblk: int, n2: int, r: np.ndarray, c: np.ndarray) -> np.ndarray:
    """P3 bubble condensation on the pair entries alone: ``K[:, q] - K_ib[r_q] K_bb^-1 K_bi[c_q]``, ``q < nblk``.

    ``K`` (ne, nblk + 2 n2 + 4) per element: the ``nblk`` pair entries, the
    ``(n2, 2)`` coupling of the kept DOFs with the two bubble DOFs, the
    bubble's own ``2 x 2`` block (inverted in closed form); ``r``, ``c``
    (nblk,): local DOF row and column of each pair entry. Returns (ne, nblk).
    """
    out = np.empty((len(K), int(nblk)))
    _blocks.condense(np.ascontiguousarray(K, float), int(nblk), int(n2), np.ascontiguousarray(r, np.int64),
                     np.ascontiguousarray(c, np.int64), out)
    return out


def pattern(red: np.ndarray, nb: int):
    """Block pattern of the upper triangle of the elements ``red`` (ne, nloc): reduced node of each local
    node (-1: removed), ``nb`` reduced nodes. Returns ``(indptr int64, indices int32)``: block row ``a``
    holds every node ``b >= a`` sharing an element with ``a``, sorted (so led by ``a`` itself)."""
    return _blocks.pattern(np.ascontiguousarray(red, np.int32), int(nb))


def accumulate(red, B, iu, ju, indptr, indices, data):
    """Add the element pair blocks ``B`` (ne, npair, 4) into ``data`` (nblk, 4) of the pattern ``indptr``
    (int64), ``indices``.

    ``red`` (ne, nloc): reduced nodes (-1: removed, the pair dropped); pair
    ``c`` joins local nodes ``iu[c] <= ju[c]``; its block goes to row
    ``min``, column ``max`` of the two reduced nodes, transposed (``01`` and
    ``10`` swapped: element matrices are symmetric) where the pair is stored
    as ``(b, a)``. The block is found by binary search in its row. Returns
    ``(-1, -1)``, or the element and pair of the first pair outside the
    pattern (the sum then stops there).
    """
    return _blocks.accumulate(np.ascontiguousarray(red, np.int32), np.ascontiguousarray(B, float),
                              np.ascontiguousarray(iu, np.int64), np.ascontiguousarray(ju, np.int64),
                              indptr, indices, data)


def merged_sum(pa, ia, da, pb, ib, db, c: float):
    """``A + c B`` of two block upper triangles on the union of their patterns: ``(indptr, indices, data)``.

    ``pa``, ``ia``, ``pb``, ``ib`` int32; ``da``, ``db`` (nblk, 2, 2). A
    block of one only is copied (``c`` times for ``B``), one of both is
    ``a + c b``: the operations of SciPy's BSR sum of ``A`` and ``c B``, so
    the same bits (blocks that come out exactly zero are kept: they are
    structural entries of the sum).
    """
    pa, ia, pb, ib = (np.ascontiguousarray(v, np.int32) for v in (pa, ia, pb, ib))
    indptr = _blocks.merged_rows(pa, ia, pb, ib)
    nblk = int(indptr[-1])
    indices = np.empty(nblk, np.int32)
    data = np.empty((nblk, 2, 2))
    _blocks.merge_fill(pa, ia, np.ascontiguousarray(da, float).reshape(-1, 4), pb, ib,
                       np.ascontiguousarray(db, float).reshape(-1, 4), float(c), indptr, indices,
                       data.reshape(-1, 4))
    return indptr, indices, data


def symmetric_product(indptr, indices, data, x: np.ndarray) -> np.ndarray:
    """``A @ x`` of the whole symmetric matrix whose block upper triangle is given; ``x`` real or complex."""
    dt = complex if np.iscomplexobj(x) else float
    x = np.ascontiguousarray(x, dt)
    y = np.zeros(len(x), dt)
    _blocks.symv(np.ascontiguousarray(indptr, np.int32), np.ascontiguousarray(indices, np.int32),
                 np.ascontiguousarray(data, float).reshape(-1, 4), x, y)
    return y
