# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled loops of :mod:`pfcmc.fem.linalg.node_blocks` (see there for what and why); called only through it."""
import numpy as np

ctypedef fused scalar:
    double
    double complex


def pattern(const int[:, ::1] red, Py_ssize_t nb):
    cdef Py_ssize_t ne = red.shape[0], nloc = red.shape[1], e, i, k, a, p, n, lo, hi
    cdef int r, b
    start_a = np.zeros(nb + 1, np.int64)
    cdef long long[::1] start = start_a
    with nogil:
        for e in range(ne):
            for i in range(nloc):
                r = red[e, i]
                if r >= 0:
                    start[r + 1] += 1
        for a in range(nb):
            start[a + 1] += start[a]
    fill_a = start_a[:-1].copy()
    cdef long long[::1] fill = fill_a
    inc_a = np.empty(start_a[nb], np.int32)
    cdef int[::1] inc = inc_a
    mark_a = np.full(nb, -1, np.int64)
    cdef long long[::1] mark = mark_a
    indptr_a = np.zeros(nb + 1, np.int64)
    cdef long long[::1] indptr = indptr_a
    with nogil:
        for e in range(ne):
            for i in range(nloc):
                r = red[e, i]
                if r >= 0:
                    inc[fill[r]] = <int>e
                    fill[r] += 1
        for a in range(nb):  # count the distinct neighbours b >= a
            n = 0
            for k in range(start[a], start[a + 1]):
                e = inc[k]
                for i in range(nloc):
                    b = red[e, i]
                    if b >= a and mark[b] != a:
                        mark[b] = a
                        n += 1
            indptr[a + 1] = indptr[a] + n
    indices_a = np.empty(indptr_a[nb], np.int32)
    cdef int[::1] indices = indices_a
    cdef int tmp
    with nogil:
        for a in range(nb):
            mark[a] = -1
        for a in range(nb):
            p = indptr[a]
            for k in range(start[a], start[a + 1]):
                e = inc[k]
                for i in range(nloc):
                    b = red[e, i]
                    if b >= a and mark[b] != a:
                        mark[b] = a
                        indices[p] = b
                        p += 1
            lo = indptr[a]  # insertion sort of the row (a few tens of entries)
            hi = indptr[a + 1]
            for k in range(lo + 1, hi):
                tmp = indices[k]
                p = k - 1
                while p >= lo and indices[p] > tmp:
                    indices[p + 1] = indices[p]
                    p -= 1
                indices[p + 1] = tmp
    return indptr_a, indices_a


def accumulate(const int[:, ::1] red, const double[:, :, ::1] B, const long long[::1] iu,
               const long long[::1] ju, const long long[::1] indptr, const int[::1] indices,
               double[:, ::1] data):
    cdef Py_ssize_t ne = B.shape[0], npair = B.shape[1], e, c, left, right, mid
    cdef Py_ssize_t bad_e = -1, bad_c = -1
    cdef int a, b, lo, hi
    cdef bint flip
    with nogil:
        for e in range(ne):
            if bad_e >= 0:
                break
            for c in range(npair):
                a = red[e, iu[c]]
                b = red[e, ju[c]]
                if a < 0 or b < 0:
                    continue
                flip = a > b
                if flip:
                    lo, hi = b, a
                else:
                    lo, hi = a, b
                left, right = indptr[lo], indptr[lo + 1]
                while left < right:
                    mid = (left + right) >> 1
                    if indices[mid] < hi:
                        left = mid + 1
                    else:
                        right = mid
                if left == indptr[lo + 1] or indices[left] != hi:
                    bad_e, bad_c = e, c
                    break
                data[left, 0] += B[e, c, 0]
                data[left, 3] += B[e, c, 3]
                if flip:
                    data[left, 1] += B[e, c, 2]
                    data[left, 2] += B[e, c, 1]
                else:
                    data[left, 1] += B[e, c, 1]
                    data[left, 2] += B[e, c, 2]
    return bad_e, bad_c


def merged_rows(const int[::1] pa, const int[::1] ia, const int[::1] pb, const int[::1] ib):
    cdef Py_ssize_t nb = pa.shape[0] - 1, r, i, ie, j, je, n
    indptr_a = np.zeros(nb + 1, np.int64)
    cdef long long[::1] indptr = indptr_a
    with nogil:
        for r in range(nb):
            i, ie, j, je = pa[r], pa[r + 1], pb[r], pb[r + 1]
            n = 0
            while i < ie and j < je:
                if ia[i] < ib[j]:
                    i += 1
                elif ia[i] > ib[j]:
                    j += 1
                else:
                    i += 1
                    j += 1
                n += 1
            indptr[r + 1] = indptr[r] + n + (ie - i) + (je - j)
    return indptr_a


def merge_fill(const int[::1] pa, const int[::1] ia, const double[:, ::1] da, const int[::1] pb,
               const int[::1] ib, const double[:, ::1] db, double c, const long long[::1] indptr,
               int[::1] indices, double[:, ::1] data):
    cdef Py_ssize_t nb = pa.shape[0] - 1, r, i, ie, j, je, k, q
    with nogil:
        for r in range(nb):
            i, ie, j, je = pa[r], pa[r + 1], pb[r], pb[r + 1]
            k = indptr[r]
            while i < ie or j < je:
                if j == je or (i < ie and ia[i] < ib[j]):
                    indices[k] = ia[i]
                    for q in range(4):
                        data[k, q] = da[i, q]
                    i += 1
                elif i == ie or ia[i] > ib[j]:
                    indices[k] = ib[j]
                    for q in range(4):
                        data[k, q] = c * db[j, q]
                    j += 1
                else:
                    indices[k] = ia[i]
                    for q in range(4):
                        data[k, q] = da[i, q] + c * db[j, q]
                    i += 1
                    j += 1
                k += 1


def symv(const int[::1] indptr, const int[::1] indices, const double[:, ::1] data, const scalar[::1] x,
         scalar[::1] y):
    cdef Py_ssize_t nb = indptr.shape[0] - 1, i, j, k
    cdef double a, b, c, d
    cdef scalar x0, x1, z0, z1, s0, s1
    with nogil:
        for i in range(nb):
            x0 = x[2 * i]
            x1 = x[2 * i + 1]
            s0 = 0
            s1 = 0
            for k in range(indptr[i], indptr[i + 1]):
                j = indices[k]
                a = data[k, 0]
                b = data[k, 1]
                c = data[k, 2]
                d = data[k, 3]
                z0 = x[2 * j]
                z1 = x[2 * j + 1]
                s0 = s0 + a * z0 + b * z1
                s1 = s1 + c * z0 + d * z1
                if j != i:
                    y[2 * j] = y[2 * j] + a * x0 + c * x1
                    y[2 * j + 1] = y[2 * j + 1] + b * x0 + d * x1
            y[2 * i] = y[2 * i] + s0
            y[2 * i + 1] = y[2 * i + 1] + s1


def condense(const double[:, ::1] K, Py_ssize_t nblk, Py_ssize_t n2, const long long[::1] r,
             const long long[::1] c, double[:, ::1] out):
    cdef Py_ssize_t ne = K.shape[0], e, m, q, o = nblk + 2 * n2
    cdef double b00, b01, b10, b11, det, i00, i01, i10, i11, k0, k1
    cdef double T0[64]
    cdef double T1[64]
    if n2 > 64:
        raise ValueError(f"condense: {n2} coupled DOFs, at most 64")
    with nogil:
        for e in range(ne):
            b00 = K[e, o]
            b01 = K[e, o + 1]
            b10 = K[e, o + 2]
            b11 = K[e, o + 3]
            det = b00 * b11 - b01 * b10
            i00 = b11 / det
            i01 = -b01 / det
            i10 = -b10 / det
            i11 = b00 / det
            for m in range(n2):
                k0 = K[e, nblk + 2 * m]
                k1 = K[e, nblk + 2 * m + 1]
                T0[m] = k0 * i00 + k1 * i10
                T1[m] = k0 * i01 + k1 * i11
            for q in range(nblk):
                out[e, q] = K[e, q] - (T0[r[q]] * K[e, nblk + 2 * c[q]] + T1[r[q]] * K[e, nblk + 2 * c[q] + 1])
