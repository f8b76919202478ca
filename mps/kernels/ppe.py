"""The pressure Poisson equation (seed eq. (13)): each row's status (free surface, seed eq. (15)) and the
assembly of its matrix and source."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .weights import _PAIR_SUMS, floored_sqrt, pair_offset, weight_r2

# PPE row status.
UNKNOWN = 0


DIRICHLET = 1  # free surface: p = 0 (seed eq. (15))


INACTIVE = 2  # wall particle with no fluid within the Laplacian radius: left out of the PPE


@njit(cache=True, parallel=True)
def ppe_status(pos, pairs, n_fluid, n_solve, n_star, beta_n0, re_nd, min_count, re_lap, status):
    """Free surface n*_i < beta n0 -> DIRICHLET; wall particles out of the fluid's reach -> INACTIVE.

    With ``min_count`` > 0 the surface needs a second sign too: fewer than ``min_count`` neighbours
    within re_nd (a particle beside a small void keeps its count and stays in the PPE).
    """
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    re2 = re_lap * re_lap
    rn2 = re_nd * re_nd
    for i in prange(n_solve):
        xi = pos[i, 0]
        yi = pos[i, 1]
        if n_star[i] < beta_n0:
            surface = True
            if min_count > 0:
                c = 0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
                    if dx * dx + dy * dy < rn2:
                        c += 1
                surface = c < min_count
            if surface:
                status[i] = DIRICHLET
                continue
        st = UNKNOWN
        if i >= n_fluid:
            st = INACTIVE
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if j < np.uint32(n_fluid):
                    dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
                    if dx * dx + dy * dy < re2:
                        st = UNKNOWN
                        break
        status[i] = st


@njit(cache=True, inline="always")
def _higher_order_weight(r2, re):
    """HL's pair weight (Khayyer & Gotoh 2010, 2D): 3 re / r^3 within re, 0 beyond; the distance floored
    at a tenth of re so that two nearly coincident particles do not decouple the rest of the row."""
    r = floored_sqrt(r2, (0.1 * re) ** 2)
    return 3.0 * re / (r * r * r) if r2 < re * re else 0.0


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def assemble_ppe(pos, pairs, n_solve, status, source, re_lap, rhs_coeff, diag_shift, laplacian=0):
    """The pressure Poisson equation as a symmetric positive definite CSR system A p = b.

    Koshizuka & Oka's PPE <lap p>_i = -(rho/dt^2) s_i (the seed's eq. (13) with the sign the method
    needs, see notes; s_i = (n*_i - n0)/n0 for the density source) with the Laplacian model
    (2d/(lambda n0_lap)) sum (p_j - p_i) w, multiplied by -lambda n0_lap/(2d):
    sum_j w_ij (p_i - p_j) = rhs_coeff s_i, rhs_coeff = lambda n0_lap rho / (2 d dt^2).
    Dirichlet neighbours (p = 0) add to the diagonal only; inactive walls and dummies are left out.
    ``diag_shift`` adds artificial compressibility: lambda n0_lap rho kappa / (2 d dt^2).
    One row per fluid and wall particle, so the size never changes: a particle that is not UNKNOWN
    has the row p_i = 0 (identity, decoupled), which lets a preconditioner outlive one step.
    ``laplacian`` 1 takes HL's pair weight 3 re/r^3 within re (Khayyer & Gotoh 2010) for w; the
    caller scales rhs_coeff and diag_shift by its lattice sum (``mps.stages.laplacians``).

    Returns ((u_ptr, u_idx, u_val, diag), b): A's strict upper triangle in CSR (columns j > i, in the
    neighbour list's order) and its diagonal, the whole of a symmetric matrix (``csr_from_upper``
    gives its full CSR).  Each pair weight is rounded to single precision (a relative 6e-8, far
    below the model's own error), so u_val holds A's couplings exactly in float32: a third of the
    bytes of a full float64 CSR to stream per product.
    """
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    # Two passes: each pair's weight into a slot of its own (no dependence between pairs: the
    # square roots and divisions pipeline), then the upper couplings packed.  One pass writing the
    # couplings compactly chained every pair on the one before it: 3x slower (measured at 16k).
    coupling = np.empty(start[n_solve], np.float32)
    diagonal = np.empty(n_solve, np.float64)
    counts = np.zeros(n_solve + 1, np.int64)
    b = np.zeros(n_solve, np.float64)
    last = np.uint32(n_solve - 1)
    solved = np.uint32(n_solve)
    for i in prange(n_solve):
        if status[i] != UNKNOWN:
            diagonal[i] = 1.0
            continue
        xi = pos[i, 0]
        yi = pos[i, 1]
        row = np.uint32(i)
        diag = 0.0
        c = 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            st = status[min(j, last)]  # a dummy's status is never read: its weight is zeroed
            r2 = dx * dx + dy * dy
            if laplacian == 0:
                w = weight_r2(r2, re_lap)
            else:
                w = _higher_order_weight(r2, re_lap)
            w *= 1.0 if (j < solved) & (st != INACTIVE) else 0.0
            w32 = np.float32(w)
            diag += np.float64(w32)
            # Kept: a coupling to an unknown after this row (the lower ones are the other rows' upper).
            w32 = w32 if (st == UNKNOWN) & (j > row) else np.float32(0.0)
            coupling[k] = w32
            c += 1 if w32 > 0.0 else 0
        diagonal[i] = diag + diag_shift
        counts[i + 1] = c
        b[i] = rhs_coeff * source[i]
    u_ptr = np.cumsum(counts)
    u_idx = np.empty(u_ptr[-1], np.uint32)
    u_val = np.empty(u_ptr[-1], np.float32)
    for i in prange(n_solve):
        if status[i] != UNKNOWN:
            continue  # an identity row: its pairs' slots were never written
        u = u_ptr[i]
        for k in range(start[i], start[i + 1]):
            w32 = coupling[k]
            if w32 > 0.0:
                u_idx[u] = nbr[k]
                u_val[u] = -w32
                u += 1
    return (u_ptr, u_idx, u_val, diagonal), b
