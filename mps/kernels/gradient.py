"""The pressure gradient (seed eq. (3)) in its registered forms: min-pressure, the seed's, GC-corrected
(Khayyer & Gotoh 2011) and the corrected first shell; and the gradient of a scalar."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .weights import _PAIR_SUMS, _R_FLOOR, floored_sqrt, pair_offset, weight, weight_r2


@njit(cache=True, inline="always")
def _correction_matrix(mxx, mxy, myy, n0):
    """GC (Khayyer & Gotoh 2011): C = [(1/n0) sum w r (x) r / r^2]^-1 from the raw sums (symmetric:
    xx, xy, yy).  A full lattice gives det = 1/d^2; below a tenth of that the inverse is not
    trusted and d I (the uncorrected form) is kept."""
    dim = 2.0
    mxx /= n0
    mxy /= n0
    myy /= n0
    det = mxx * myy - mxy * mxy
    if det > 0.1 / (dim * dim):
        return myy / det, -mxy / det, mxx / det
    return dim, 0.0, dim


_KEY_MAX = np.int64(0x7FFFFFFFFFFFFFFF)


@njit(cache=True, inline="always")
def _order_key(bits):
    """An integer that orders as the float64 whose bits (int64) it is given: the bits themselves
    for a positive float, all but the sign bit flipped for a negative one (-0.0 orders just below
    +0.0).  The map is its own inverse."""
    return bits ^ ((bits >> 63) & _KEY_MAX)


@njit(cache=True, inline="always")
def _key_within(bits, within):
    """The order key of a neighbour's pressure (its bits) where it lies ``within`` the radius, else the
    largest key: a sum of products, not a select, which the pair loops then vectorise (a select
    between the key and a constant kept them scalar: 2x the time of the plunging pool's gradient,
    measured)."""
    inside = np.int64(within)
    return inside * _order_key(bits) + (1 - inside) * _KEY_MAX


def pressure_gradient(pos, pairs, n_fluid, n_solve, p, re, n0, min_form, corrected, out):
    """Seed eq. (3) with the d/n0 the text names (``_pressure_gradient``), compiled for each form:
    the forms' flags as constants let LLVM drop the unused sums and vectorise the pair loop, 2x
    faster than one kernel testing them per pair (measured at 16k particles)."""
    _GRADIENT_FORMS[bool(min_form), bool(corrected)](pos, pairs, n_fluid, n_solve, p, re, n0, out)


@njit(inline="always")
def _pressure_gradient(pos, pairs, n_fluid, n_solve, p, re, n0, min_form, corrected, out):
    """Seed eq. (3) with the d/n0 the text names: <grad p>_i = (d/n0) sum (p_j - p_hat_i) r_ij w / r^2.

    ``min_form``: p_hat_i = min(p_i, p_j over neighbours within re) (Koshizuka, always repulsive);
    otherwise p_hat_i = p_i (the seed's p_j - p_i).  Neighbours are fluid and wall particles.
    ``corrected`` (GC, Khayyer & Gotoh 2011): d/n0 becomes C_i/n0 with
    C_i = [(1/n0) sum w r_ij (x) r_ij / r^2]^-1, exact for linear fields on truncated supports (free
    surface, walls); where that matrix is near-singular (a few neighbours on a line) d I is kept.

    One pass over the pairs: sum (p_j - p_hat) v_ij = sum p_j v_ij - p_hat sum v_ij (v_ij =
    r_ij w / r^2), so p_hat can come last.  Its minimum is taken over the pressures' order keys
    (``_order_key``: integers, which the vectorised loop reduces; a floating-point minimum kept
    the loop scalar at twice the time), and a second, per-particle pass subtracts it.
    """
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    dim = 2.0
    r2_floor = (_R_FLOOR * re) ** 2
    p_key = p.view(np.int64)
    sums = np.empty((n_fluid, 7))  # sum p_j v, sum v (x, y), then C (xx, xy, yy)
    hat_bits = np.empty(n_fluid, np.int64)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        key_hat = _order_key(p_key[i])
        gx = 0.0
        gy = 0.0
        sx = 0.0
        sy = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        for k in range(start[i], start[i + 1]):
            # Branch-free over the pairs (``weight_r2``): w = 0 beyond re and for dummies.
            j = nbr[k]
            jj = min(j, np.uint32(n_solve - 1))  # a dummy's pressure is never used: its weight is zeroed
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = max(dx * dx + dy * dy, r2_floor)
            w = weight_r2(r2, re) * (1.0 if j < np.uint32(n_solve) else 0.0)
            pj = p[jj]
            if min_form:
                key_hat = min(key_hat, _key_within(p_key[jj], w > 0.0))
            f = w / r2
            gx += pj * f * dx
            gy += pj * f * dy
            sx += f * dx
            sy += f * dy
            if corrected:
                mxx += f * dx * dx
                mxy += f * dx * dy
                myy += f * dy * dy
        cxx, cxy, cyy = dim, 0.0, dim
        if corrected:
            cxx, cxy, cyy = _correction_matrix(mxx, mxy, myy, n0)
        hat_bits[i] = _order_key(key_hat)  # the key map is its own inverse: p_hat's bits
        sums[i, 0] = gx
        sums[i, 1] = gy
        sums[i, 2] = sx
        sums[i, 3] = sy
        sums[i, 4] = cxx
        sums[i, 5] = cxy
        sums[i, 6] = cyy
    p_hat = hat_bits.view(np.float64)
    for i in prange(n_fluid):
        gx = sums[i, 0] - p_hat[i] * sums[i, 2]
        gy = sums[i, 1] - p_hat[i] * sums[i, 3]
        out[i, 0] = (sums[i, 4] * gx + sums[i, 5] * gy) / n0
        out[i, 1] = (sums[i, 5] * gx + sums[i, 6] * gy) / n0


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def _gradient_min(pos, pairs, n_fluid, n_solve, p, re, n0, out):
    _pressure_gradient(pos, pairs, n_fluid, n_solve, p, re, n0, True, False, out)


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def _gradient_min_corrected(pos, pairs, n_fluid, n_solve, p, re, n0, out):
    _pressure_gradient(pos, pairs, n_fluid, n_solve, p, re, n0, True, True, out)


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def _gradient_seed(pos, pairs, n_fluid, n_solve, p, re, n0, out):
    _pressure_gradient(pos, pairs, n_fluid, n_solve, p, re, n0, False, False, out)


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def _gradient_seed_corrected(pos, pairs, n_fluid, n_solve, p, re, n0, out):
    _pressure_gradient(pos, pairs, n_fluid, n_solve, p, re, n0, False, True, out)


_GRADIENT_FORMS = {(True, False): _gradient_min, (True, True): _gradient_min_corrected,
                   (False, False): _gradient_seed, (False, True): _gradient_seed_corrected}
"""(min_form, corrected) -> the compiled form of ``_pressure_gradient``."""


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def pressure_gradient_shell(pos, pairs, n_fluid, n_solve, p, re, n0, r_shell, n0_shell, out):
    """Corrected gradient plus a first-shell repulsion (this project; docs/notes/2026-12-mps-numerics-measurements.md):

        <grad p>_i = C_i (1/n0) sum_{r < re} (p_j - p_i) r_ij w / r^2
                     + (d/n0_s) sum_{r < r_s} tau_ij r_ij w_s / r^2,

    C_i the GC matrix of Khayyer & Gotoh (2011) (d I where it is near-singular), w_s = r_s/r - 1,
    the pre-stress tau_i = p_i - p_hat_i with p_hat_i = min(p_i, p_j within r_s), and for a pair
    tau_ij = (tau_i + tau_j)/2 between fluid particles, tau_i against a wall.  The first term is
    exact for linear fields on any support; the second is Koshizuka's always-repulsive term,
    restricted to the first neighbour shell (r_s = 1.5 d0).  Why the shell: the repulsive term
    is a pre-stress of size p_i - p_hat_i (about k rho g d0 in still water, k the rows within its
    radius), and a pre-stressed square lattice is unstable to its rows sliding past each other
    when the transverse sum S = sum_{odd columns} d/dy (y w_s / r^2) is positive: S = +0.72 at
    2.1 d0 (growth sqrt(0.88 g/d0), measured by ``python -m mps stability``) but -0.06 at 1.5 d0,
    where the repulsion holds the lattice instead.  A particle at zero pressure (the free
    surface's Dirichlet rows; a clipped negative pressure) would get no repulsion in the standard
    form (p_hat_i = p_i = 0), and a free-surface row with none pairs up: it takes as its
    pre-stress the pressure at its centre interpolated from its shell, sum w_s p_j / sum w_s
    (about 0.4 rho g d0 on a still surface, whose particles sit d0/2 under it; zero in a jet whose
    neighbours are all at zero pressure).

    Why the pair pre-stress: with each particle's own tau_i the pair forces are not equal and
    opposite where tau changes (the surface row), a circulatory stiffness that does work on a
    gravity wave; with tau_ij the pair forces between fluid particles cancel (momentum).
    Measured: docs/notes/2026-12-docstring-measurements.md.

    Two passes over the pairs: the first takes p_hat_i and the interpolated pressure (so tau_i),
    the GC sums and the shell's sums per unit pre-stress; the second adds sum tau_j v_ij over the
    fluid shell (255 us a call on the plunging pool at 10 mm, 2 threads, against 164 us for the one
    pass of the particle's own pre-stress).  Branch-free in the pairs, as ``pressure_gradient``: the
    weights are zero beyond their radius and for dummies, sum (p_j - p_i) v_ij = sum p_j v_ij -
    p_i sum v_ij, and p_hat is reduced over the pressures' order keys.
    """
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    dim = 2.0
    r2_floor = (_R_FLOOR * re) ** 2
    p_key = p.view(np.int64)
    # Per particle: sum p_j v, sum v (x, y) with v = r_ij w / r^2; the GC sums (xx, xy, yy); the
    # shell's sums of r_ij w_s / r^2 (x, y) over every solved neighbour and over fluid ones.
    sums = np.empty((n_fluid, 13))
    hat_bits = np.empty(n_fluid, np.int64)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        key_hat = _order_key(p_key[i])
        gx = 0.0
        gy = 0.0
        vx = 0.0
        vy = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        sx = 0.0
        sy = 0.0
        fx = 0.0
        fy = 0.0
        pw = 0.0
        ws = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            jj = min(j, np.uint32(n_solve - 1))  # a dummy's pressure is never used: its weights are zeroed
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = max(dx * dx + dy * dy, r2_floor)
            solved = 1.0 if j < np.uint32(n_solve) else 0.0
            fluid = 1.0 if j < np.uint32(n_fluid) else 0.0
            r = floored_sqrt(r2, 0.0)
            w = max(re / r - 1.0, 0.0) * solved  # zero beyond re
            w_s = max(r_shell / r - 1.0, 0.0) * solved  # zero beyond the shell
            pj = p[jj]
            key_hat = min(key_hat, _key_within(p_key[jj], w_s > 0.0))
            f = w / r2
            gx += pj * f * dx
            gy += pj * f * dy
            vx += f * dx
            vy += f * dy
            mxx += f * dx * dx
            mxy += f * dx * dy
            myy += f * dy * dy
            fs = w_s / r2
            sx += fs * dx
            sy += fs * dy
            fx += fluid * fs * dx
            fy += fluid * fs * dy
            pw += w_s * pj
            ws += w_s
        hat_bits[i] = _order_key(key_hat)  # the key map is its own inverse: p_hat's bits
        sums[i, 0] = gx
        sums[i, 1] = gy
        sums[i, 2] = vx
        sums[i, 3] = vy
        sums[i, 4] = mxx
        sums[i, 5] = mxy
        sums[i, 6] = myy
        sums[i, 7] = sx
        sums[i, 8] = sy
        sums[i, 9] = fx
        sums[i, 10] = fy
        sums[i, 11] = pw
        sums[i, 12] = ws
    p_hat = hat_bits.view(np.float64)
    tau = np.empty(n_fluid)
    for i in prange(n_fluid):
        bias = p[i] - p_hat[i]
        if p[i] == 0.0 and sums[i, 12] > 0.0:
            # Zero pressure (a free-surface row, or a clipped one): the pre-stress of the pressure
            # at the particle's centre, interpolated from its shell, which keeps the row from
            # pairing up; in a jet whose neighbours are all at zero pressure it is zero.
            bias = sums[i, 11] / sums[i, 12]
        tau[i] = max(bias, 0.0)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        tx = 0.0
        ty = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            jf = min(j, n_fluid - 1)
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = max(dx * dx + dy * dy, r2_floor)
            fluid = 1.0 if j < np.uint32(n_fluid) else 0.0
            fs = tau[jf] * fluid * max(r_shell / floored_sqrt(r2, 0.0) - 1.0, 0.0) / r2
            tx += fs * dx
            ty += fs * dy
        pi = p[i]
        gx = sums[i, 0] - pi * sums[i, 2]
        gy = sums[i, 1] - pi * sums[i, 3]
        t = tau[i]
        # sum tau_ij v_ij = tau_i (sum over all - sum over fluid / 2) + (sum tau_j v over fluid) / 2
        shx = t * (sums[i, 7] - 0.5 * sums[i, 9]) + 0.5 * tx
        shy = t * (sums[i, 8] - 0.5 * sums[i, 10]) + 0.5 * ty
        cxx, cxy, cyy = _correction_matrix(sums[i, 4], sums[i, 5], sums[i, 6], n0)
        out[i, 0] = (cxx * gx + cxy * gy) / n0 + dim * shx / n0_shell
        out[i, 1] = (cxy * gx + cyy * gy) / n0 + dim * shy / n0_shell


@njit(cache=True, parallel=True)
def scalar_gradient(pos, pairs, n_rows, n_solve, phi, re, coeff, out):
    """<grad phi>_i = (d/n0) sum (phi_j - phi_i) r_ij w / r^2 over fluid and wall neighbours."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        gx = 0.0
        gy = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if j >= np.uint32(n_solve):
                continue
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = dx * dx + dy * dy
            if r2 < re * re:
                f = (phi[j] - phi[i]) * weight(floored_sqrt(r2, 0.0), re) / max(r2, (_R_FLOOR * re) ** 2)
                gx += f * dx
                gy += f * dy
        out[i, 0] = coeff * gx
        out[i, 1] = coeff * gy


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def pressure_gradient_cmps(pos, pairs, n_fluid, n_solve, p, re, n0, corrected, p_hat, out):
    """CMPS (Khayyer & Gotoh 2008): <grad p>_i = (d/n0) sum [(p_i + p_j) - (p_hat_i + p_hat_j)] r_ij w / r^2
    over fluid and wall neighbours, p_hat_i = min(p_i, p_j within re), written into p_hat (n_solve) on the
    way.  ``corrected``: GC's C_i (Khayyer & Gotoh 2011) in place of d, as ``pressure_gradient``."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    dim = 2.0
    re2 = re * re
    r2_floor = (_R_FLOOR * re) ** 2
    for i in prange(n_solve):
        xi = pos[i, 0]
        yi = pos[i, 1]
        m = p[i]
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if j < np.uint32(n_solve):
                dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
                if dx * dx + dy * dy < re2:
                    m = min(m, p[j])
        p_hat[i] = m
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        base = p[i] - p_hat[i]
        gx = 0.0
        gy = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            jj = min(j, np.uint32(n_solve - 1))  # a dummy's pressure is never used: its weight is zeroed
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = max(dx * dx + dy * dy, r2_floor)
            w = weight_r2(r2, re) * (1.0 if j < np.uint32(n_solve) else 0.0)
            f = w / r2
            dp = base + p[jj] - p_hat[jj]
            gx += dp * f * dx
            gy += dp * f * dy
            if corrected:
                mxx += f * dx * dx
                mxy += f * dx * dy
                myy += f * dy * dy
        cxx, cxy, cyy = dim, 0.0, dim
        if corrected:
            cxx, cxy, cyy = _correction_matrix(mxx, mxy, myy, n0)
        out[i, 0] = (cxx * gx + cxy * gy) / n0
        out[i, 1] = (cxy * gx + cyy * gy) / n0
