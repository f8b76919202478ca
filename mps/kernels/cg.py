"""Conjugate gradients for the PPE: Jacobi-preconditioned, and with the two-level preconditioner (Jacobi and a
coarse LU solve) in one call."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def csr_matvec(indptr, indices, data, x, out):
    for r in prange(out.shape[0]):
        s = 0.0
        for q in range(indptr[r], indptr[r + 1]):
            s += data[q] * x[indices[q]]
        out[r] = s


@njit(cache=True, parallel=True)
def dot(a, b):
    s = 0.0
    for i in prange(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(cache=True, parallel=True)
def _pcg_update(x, r, p, ap, z, inv_diag, alpha):
    """x += alpha p; r -= alpha Ap; z = M^-1 r; returns (r.z, r.r)."""
    rz = 0.0
    rr = 0.0
    for i in prange(x.shape[0]):
        x[i] += alpha * p[i]
        ri = r[i] - alpha * ap[i]
        r[i] = ri
        zi = inv_diag[i] * ri
        z[i] = zi
        rz += ri * zi
        rr += ri * ri
    return rz, rr


@njit(cache=True, parallel=True)
def cg_direction(p, z, beta):
    """p = z + beta p."""
    for i in prange(p.shape[0]):
        p[i] = z[i] + beta * p[i]


@njit(cache=True)
def pcg_jacobi(indptr, indices, data, b, x, rtol, max_iterations):
    """Jacobi-preconditioned conjugate gradients from the initial guess x (warm start), in place.

    Stops when ||b - A x|| <= rtol ||b||.  Returns (iterations, relative residual of the recurrence).
    """
    n = b.shape[0]
    nb = np.sqrt(dot(b, b))
    if nb == 0.0:
        x[:] = 0.0
        return 0, 0.0
    inv_diag = np.empty(n)
    for r in range(n):
        d = 0.0
        for q in range(indptr[r], indptr[r + 1]):
            if indices[q] == r:
                d = data[q]
        inv_diag[r] = 1.0 / d if d > 0.0 else 1.0
    ap = np.empty(n)
    csr_matvec(indptr, indices, data, x, ap)
    r = b - ap
    z = inv_diag * r
    p = z.copy()
    rz = dot(r, z)
    rr = dot(r, r)
    tol2 = (rtol * nb) ** 2
    it = 0
    while rr > tol2 and it < max_iterations:
        csr_matvec(indptr, indices, data, p, ap)
        pap = dot(p, ap)
        if pap <= 0.0:
            break
        alpha = rz / pap
        rz_new, rr = _pcg_update(x, r, p, ap, z, inv_diag, alpha)
        cg_direction(p, z, rz_new / rz)
        rz = rz_new
        it += 1
    return it, np.sqrt(rr) / nb


@njit(cache=True)
def lu_solve_csc(lu, b, work, x):
    """x = A^-1 b from Pr A Pc = L U (scipy's SuperLU factors, CSC with sorted row indices;
    L unit lower, U upper triangular): L U y = Pr b, x = Pc y.  ``lu`` = (l_ptr, l_idx, l_val,
    u_ptr, u_idx, u_val, perm_r, perm_c)."""
    l_ptr = lu[0]
    l_idx = lu[1]
    l_val = lu[2]
    u_ptr = lu[3]
    u_idx = lu[4]
    u_val = lu[5]
    perm_r = lu[6]
    perm_c = lu[7]
    n = b.shape[0]
    for i in range(n):
        work[perm_r[i]] = b[i]
    for j in range(n):  # forward: L y = w (unit diagonal stored first in each column)
        yj = work[j]
        for q in range(l_ptr[j], l_ptr[j + 1]):
            i = l_idx[q]
            if i > j:
                work[i] -= l_val[q] * yj
    for j in range(n - 1, -1, -1):  # backward: U y = w (diagonal last in each column)
        d = u_val[u_ptr[j + 1] - 1]
        yj = work[j] / d
        work[j] = yj
        for q in range(u_ptr[j], u_ptr[j + 1] - 1):
            work[u_idx[q]] -= u_val[q] * yj
    for i in range(n):
        x[i] = work[perm_c[i]]


@njit(cache=True)
def coarse_matrix(indptr, indices, data, agg, n_agg):
    """A_c = P^T A P in CSR (sorted columns) for the piecewise-constant aggregation P (row i in
    aggregate agg[i], -1: in none): (A_c)_IJ = sum of a_ij over i in I, j in J.  O(nnz) with a
    dense marker per coarse row; A_c is symmetric when A is, so the arrays also read as its CSC."""
    n = indptr.shape[0] - 1
    count = np.zeros(n_agg + 1, np.int64)
    for i in range(n):
        if agg[i] >= 0:
            count[agg[i] + 1] += 1
    first = np.cumsum(count)
    members = np.empty(first[-1], np.int64)
    fill = first[:-1].copy()
    for i in range(n):
        if agg[i] >= 0:
            members[fill[agg[i]]] = i
            fill[agg[i]] += 1
    marker = np.full(n_agg, -1, np.int64)
    acc = np.zeros(n_agg)
    cols = np.empty(n_agg, np.int64)
    c_ptr = np.zeros(n_agg + 1, np.int64)
    c_idx = np.empty(max(indptr[-1], 1), np.int64)
    c_val = np.empty(max(indptr[-1], 1))
    nnz = 0
    for big in range(n_agg):
        m = 0
        for t in range(first[big], first[big + 1]):
            i = members[t]
            for q in range(indptr[i], indptr[i + 1]):
                col = agg[indices[q]]
                if col < 0:
                    continue
                if marker[col] != big:
                    marker[col] = big
                    acc[col] = 0.0
                    cols[m] = col
                    m += 1
                acc[col] += data[q]
        for t in range(1, m):  # insertion sort: a coarse row has ~10 columns
            v = cols[t]
            u = t - 1
            while u >= 0 and cols[u] > v:
                cols[u + 1] = cols[u]
                u -= 1
            cols[u + 1] = v
        for t in range(m):
            c_idx[nnz] = cols[t]
            c_val[nnz] = acc[cols[t]]
            nnz += 1
        c_ptr[big + 1] = nnz
    return c_ptr, c_idx[:nnz].copy(), c_val[:nnz].copy()


@njit(cache=True)
def _upper_product(upper, v, out):
    """out = A v from ``upper`` = (u_ptr, u_idx, u_val, diag, partial) (``symmetric_matvec_dot``)."""
    symmetric_matvec_dot(upper[0], upper[1], upper[2], upper[3], v, out, upper[4])


@njit(cache=True, parallel=True)
def _smooth(upper, r, z, inv_diag, omega, first):
    """One damped-Jacobi sweep on A z = r in place: z += omega D^-1 (r - A z) (z = 0 when ``first``)."""
    n = r.shape[0]
    if first:
        for i in prange(n):
            z[i] = omega * inv_diag[i] * r[i]
        return
    t = np.empty(n)
    _upper_product(upper, z, t)
    for i in prange(n):
        z[i] += omega * inv_diag[i] * (r[i] - t[i])


@njit(cache=True, parallel=True)
def _coarse_correct(upper, agg, r, coarse, lu, z, z_is_zero):
    """z += P A_c^-1 P^T (r - A z): the exact coarse correction of the current residual.
    ``upper`` as ``_upper_product``'s; ``coarse`` = (rc, zc, work), the coarse vectors;
    ``lu`` the coarse factors (``lu_solve_csc``)."""
    rc = coarse[0]
    zc = coarse[1]
    work = coarse[2]
    n = r.shape[0]
    if z_is_zero:
        t = r  # the residual itself: no product, no copy
    else:
        t = np.empty(n)
        _upper_product(upper, z, t)
        for i in prange(n):
            t[i] = r[i] - t[i]
    rc[:] = 0.0
    for i in range(n):  # scatter onto the aggregates: sequential (a race otherwise)
        if agg[i] >= 0:
            rc[agg[i]] += t[i]
    lu_solve_csc(lu, rc, work, zc)
    for i in prange(n):
        if agg[i] >= 0:
            z[i] += zc[agg[i]]


@njit(cache=True)
def _two_level_precondition(upper, agg, inv_diag, omega, r, coarse, lu, z):
    """z = M^-1 r.  omega = 0: the additive cycle M^-1 = D^-1 + P B P^T (B = A_c^-1 from the LU
    factors).  omega > 0: the symmetric cycle, Jacobi pre-sweep, exact coarse correction, Jacobi
    post-sweep.  M^-1 = W(2W^-1 - A)W + (I - WA) P B P^T (I - AW) with W = omega D^-1: SPD for
    any SPD coarse inverse B (a stale one included) when 2W^-1 - A is, i.e. omega < 2 / lambda_max(D^-1 A);
    the PPE matrix is weakly diagonally dominant (lambda_max <= 2), so omega < 1 suffices.
    Arguments as ``_coarse_correct``'s."""
    rc = coarse[0]
    if omega == 0.0:
        z[:] = 0.0
        if rc.shape[0] > 0:
            _coarse_correct(upper, agg, r, coarse, lu, z, True)
        for i in range(r.shape[0]):
            z[i] += inv_diag[i] * r[i]
        return
    _smooth(upper, r, z, inv_diag, omega, True)
    if rc.shape[0] > 0:
        _coarse_correct(upper, agg, r, coarse, lu, z, False)
    _smooth(upper, r, z, inv_diag, omega, False)


@njit(cache=True)
def pcg_two_level(upper, b, x, inv_diag, agg, n_agg, lu, omega, rtol, max_iterations):
    """CG on A x = b (in place on x) preconditioned by ``_two_level_precondition`` (additive cycle
    for omega = 0, symmetric smoothed cycle for 0 < omega < 1); returns the iterations.
    Stops when ||b - A x|| <= rtol ||b|| (recurrence residual).  A is given by its upper triangle:
    ``upper`` = (u_ptr, u_idx, u_val, diag, partial) (``symmetric_matvec_dot``, partial one row of
    n per thread); ``lu``: the coarse factors (``lu_solve_csc``)."""
    n = b.shape[0]
    nb2 = dot(b, b)
    if nb2 == 0.0:
        x[:] = 0.0
        return 0
    ap = np.empty(n)
    _upper_product(upper, x, ap)
    r = b - ap
    rc = np.empty(n_agg)
    zc = np.empty(n_agg)
    work = np.empty(n_agg)
    coarse = (rc, zc, work)
    z = np.empty(n)
    _two_level_precondition(upper, agg, inv_diag, omega, r, coarse, lu, z)
    p = z.copy()
    rz = dot(r, z)
    rr = dot(r, r)
    tol2 = rtol * rtol * nb2
    it = 0
    while rr > tol2 and it < max_iterations:
        pap = symmetric_matvec_dot(upper[0], upper[1], upper[2], upper[3], p, ap, upper[4])
        if pap <= 0.0:
            break
        alpha = rz / pap
        if omega == 0.0 and n < SERIAL_VECTOR_ROWS:
            # Small system: the vector sweeps run on one thread, the update and the coarse
            # residual fused (a parallel region costs more than such a sweep).
            rr = _cg_step_coarse_residual(x, r, p, ap, alpha, agg, rc)
            rz_new = _additive_finish_serial(agg, inv_diag, r, coarse, lu, z)
        elif omega == 0.0:
            rr = _cg_step(x, r, p, ap, alpha)
            # The additive cycle fused: coarse residual, coarse solve, then z and r.z in one sweep.
            rz_new = _additive_precondition_dot(agg, inv_diag, r, coarse, lu, z)
        else:
            rr = _cg_step(x, r, p, ap, alpha)
            _two_level_precondition(upper, agg, inv_diag, omega, r, coarse, lu, z)
            rz_new = dot(r, z)
        if n < SERIAL_VECTOR_ROWS:
            _cg_direction_serial(p, z, rz_new / rz)
        else:
            cg_direction(p, z, rz_new / rz)
        rz = rz_new
        it += 1
    return it


@njit(cache=True)
def _cg_direction_serial(p, z, beta):
    """p = z + beta p on one thread (``SERIAL_VECTOR_ROWS``)."""
    for i in range(p.shape[0]):
        p[i] = z[i] + beta * p[i]


@njit(cache=True, parallel=True)
def csr_upper(indptr, indices, data):
    """The strict upper triangle (columns j > i) of a symmetric CSR matrix, in CSR, and its diagonal:
    half the bytes for ``symmetric_matvec_dot`` to stream."""
    n = indptr.shape[0] - 1
    counts = np.zeros(n + 1, np.int64)
    diag = np.zeros(n)
    for i in prange(n):
        c = 0
        d = 0.0
        for q in range(indptr[i], indptr[i + 1]):
            j = indices[q]
            if j > i:
                c += 1
            elif j == i:
                d += data[q]
        counts[i + 1] = c
        diag[i] = d
    u_ptr = np.cumsum(counts)
    u_idx = np.empty(u_ptr[-1], np.uint32)
    u_val = np.empty(u_ptr[-1], np.float64)
    for i in prange(n):
        c = u_ptr[i]
        for q in range(indptr[i], indptr[i + 1]):
            if indices[q] > i:
                u_idx[c] = indices[q]
                u_val[c] = data[q]
                c += 1
    return u_ptr, u_idx, u_val, diag


@njit(cache=True)
def _block_first_row(u_ptr, t, blocks):
    """The first row of block t of ``blocks``: the blocks hold equal shares of rows plus entries
    (a wall row has few upper entries, a fluid row many: equal rows left one thread idle)."""
    n = u_ptr.shape[0] - 1
    if t == 0:
        return 0
    if t >= blocks:
        return n
    target = t * (u_ptr[n] + n) // blocks
    lo = 0
    hi = n
    while lo < hi:  # the first row whose entries and rows before it reach the target
        mid = (lo + hi) // 2
        if u_ptr[mid] + mid < target:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True, parallel=True)
def symmetric_matvec_dot(u_ptr, u_idx, u_val, diag, p, ap, partial):
    """ap = A p from A's strict upper triangle and diagonal (``csr_upper``); returns p.ap.

    Each of the partial.shape[0] blocks of rows adds a_ij p_j to its row i and a_ij p_i to row j
    in its own partial sum (rows j of another block would race), then the partials are added:
    the matrix is read once, at half the bytes of a product by the full CSR."""
    n = p.shape[0]
    blocks = partial.shape[0]
    first = np.empty(blocks + 1, np.int64)
    for t in range(blocks + 1):
        first[t] = _block_first_row(u_ptr, t, blocks)
    for t in prange(blocks):
        acc = partial[t]
        lo = first[t]
        acc[lo:] = 0.0  # a block's rows couple only to columns after them
        for i in range(lo, first[t + 1]):
            pi = p[i]
            s = diag[i] * pi
            for q in range(u_ptr[i], u_ptr[i + 1]):
                j = u_idx[q]
                a = u_val[q]
                s += a * p[j]
                acc[j] += a * pi
            acc[i] += s
    total = 0.0
    if blocks == 1:
        acc = partial[0]
        for i in range(n):
            ap[i] = acc[i]
            total += p[i] * acc[i]
        return total
    for t in prange(blocks):  # each block of ap: the partials of the blocks at or before it
        for i in range(first[t], first[t + 1]):
            v = 0.0
            for u in range(t + 1):
                v += partial[u, i]
            ap[i] = v
    for i in prange(n):
        total += p[i] * ap[i]
    return total


@njit(cache=True, parallel=True)
def _additive_precondition_dot(agg, inv_diag, r, coarse, lu, z):
    """z = (D^-1 + P A_c^-1 P^T) r (the additive cycle of ``_two_level_precondition``); returns r.z."""
    rc = coarse[0]
    zc = coarse[1]
    work = coarse[2]
    n = r.shape[0]
    if rc.shape[0] > 0:
        rc[:] = 0.0
        for i in range(n):  # scatter onto the aggregates: sequential (a race otherwise)
            if agg[i] >= 0:
                rc[agg[i]] += r[i]
        lu_solve_csc(lu, rc, work, zc)
    s = 0.0
    for i in prange(n):
        zi = inv_diag[i] * r[i]
        if agg[i] >= 0 and rc.shape[0] > 0:
            zi += zc[agg[i]]
        z[i] = zi
        s += r[i] * zi
    return s


SERIAL_VECTOR_ROWS = 16384
"""Below this many rows the CG vector sweeps (axpy, dot, coarse scatter) run on one thread: at the
plunging pool's 1212 rows the parallel ones cost 10 us more per iteration than the sweeps
themselves (measured on 2 cores; the matrix product stays parallel, it halves there)."""


@njit(cache=True)
def _cg_step_coarse_residual(x, r, p, ap, alpha, agg, rc):
    """x += alpha p; r -= alpha Ap; rc = P^T r (the coarse residual, when rc is not empty); returns
    r.r.  One sequential sweep (``SERIAL_VECTOR_ROWS``)."""
    coarse = rc.shape[0] > 0
    if coarse:
        rc[:] = 0.0
    rr = 0.0
    for i in range(x.shape[0]):
        x[i] += alpha * p[i]
        ri = r[i] - alpha * ap[i]
        r[i] = ri
        rr += ri * ri
        if coarse and agg[i] >= 0:
            rc[agg[i]] += ri
    return rr


@njit(cache=True)
def _additive_finish_serial(agg, inv_diag, r, coarse, lu, z):
    """The rest of ``_additive_precondition_dot`` once rc = P^T r is formed: the coarse solve, then
    z = D^-1 r + P zc and r.z, on one thread."""
    rc = coarse[0]
    zc = coarse[1]
    work = coarse[2]
    coarse = rc.shape[0] > 0
    if coarse:
        lu_solve_csc(lu, rc, work, zc)
    s = 0.0
    for i in range(r.shape[0]):
        zi = inv_diag[i] * r[i]
        if coarse and agg[i] >= 0:
            zi += zc[agg[i]]
        z[i] = zi
        s += r[i] * zi
    return s


@njit(cache=True, parallel=True)
def _cg_step(x, r, p, ap, alpha):
    """x += alpha p; r -= alpha Ap; returns r.r."""
    rr = 0.0
    for i in prange(x.shape[0]):
        x[i] += alpha * p[i]
        ri = r[i] - alpha * ap[i]
        r[i] = ri
        rr += ri * ri
    return rr


@njit(cache=True, parallel=True)
def upper_rows(u_ptr, u_idx, diag, agg, inv_diag, unknown, agg_now):
    """Per row of a system given by its upper triangle (``assemble_ppe``): 1/diagonal, whether it
    is an unknown (an identity row, off the system, has diagonal 1 and no coupling either way),
    and its aggregate (-1 once off the system)."""
    n = diag.shape[0]
    coupled = np.zeros(n, np.bool_)
    for i in range(n):  # a row's lower couplings are the other rows' upper ones: a scatter
        if u_ptr[i + 1] > u_ptr[i]:
            coupled[i] = True
            for q in range(u_ptr[i], u_ptr[i + 1]):
                coupled[u_idx[q]] = True
    for row in prange(n):
        inv_diag[row] = 1.0 / diag[row]
        u = coupled[row] or diag[row] != 1.0
        unknown[row] = u
        agg_now[row] = agg[row] if u and row < agg.shape[0] else -1


@njit(cache=True)
def csr_from_upper(u_ptr, u_idx, u_val, diag):
    """The full CSR (float64) of the symmetric matrix whose strict upper triangle and diagonal these
    are: each row its diagonal first, then its lower couplings (by column), then its upper ones (in
    the given order); for the solvers and set-ups that take the whole matrix."""
    n = diag.shape[0]
    counts = np.ones(n + 1, np.int64)
    counts[0] = 0
    for i in range(n):
        counts[i + 1] += u_ptr[i + 1] - u_ptr[i]
        for q in range(u_ptr[i], u_ptr[i + 1]):
            counts[u_idx[q] + 1] += 1
    indptr = np.cumsum(counts)
    indices = np.empty(indptr[-1], np.uint32)
    data = np.empty(indptr[-1], np.float64)
    fill = indptr[:-1].copy()
    for i in range(n):
        indices[fill[i]] = i
        data[fill[i]] = diag[i]
        fill[i] += 1
    for i in range(n):  # rows in order: each column j's lower entries arrive sorted by i
        for q in range(u_ptr[i], u_ptr[i + 1]):
            j = u_idx[q]
            indices[fill[j]] = i
            data[fill[j]] = u_val[q]
            fill[j] += 1
    for i in range(n):
        for q in range(u_ptr[i], u_ptr[i + 1]):
            indices[fill[i]] = u_idx[q]
            data[fill[i]] = u_val[q]
            fill[i] += 1
    return indptr, indices, data


@njit(cache=True)
def upper_relative_residual(u_ptr, u_idx, u_val, diag, partial, b, x):
    """||b - A x|| / ||b|| for A given by its upper triangle (``symmetric_matvec_dot``'s arguments):
    1 where ||b|| = 0 and x != 0, 0 where both vanish."""
    ax = np.empty(b.shape[0])
    symmetric_matvec_dot(u_ptr, u_idx, u_val, diag, x, ax, partial)
    nb2 = 0.0
    nr2 = 0.0
    for i in range(b.shape[0]):
        r = b[i] - ax[i]
        nr2 += r * r
        nb2 += b[i] * b[i]
    nb = np.sqrt(nb2)
    nr = np.sqrt(nr2)
    if nb == 0.0:
        return 0.0 if nr == 0.0 else 1.0
    return nr / nb
