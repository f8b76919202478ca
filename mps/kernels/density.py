"""Number density (seed eq. (5)) and, for the mixed PPE source, the velocity divergence in the same sweep."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .weights import _PAIR_SUMS, _R_FLOOR, floored_sqrt, pair_offset, weight_r2


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def number_density(pos, pairs, n_rows, re, out):
    """Seed eq. (5): n_i = sum_{j != i} w(|r_ij|), over every neighbour (fluid, wall, dummy)."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        s = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            s += weight_r2(dx * dx + dy * dy, re)
        out[i] = s


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def number_density_divergence(pos, vel, pairs, n_rows, n_solve, re, coeff, out, div):
    """``number_density`` and the velocity divergence (same radius, same positions) in one sweep
    of the neighbours, for the mixed PPE source: out_i = sum w (seed eq. (5)) and
    <div u>_i = coeff sum (u_j - u_i) . r_ij w / r^2 (coeff = d/n0) over fluid and wall neighbours
    (walls at rest; dummies count in n only).  Branch-free over the pairs (``weight_r2``)."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    r2_floor = (_R_FLOOR * re) ** 2
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        ui = vel[i, 0]
        vi = vel[i, 1]
        s = 0.0
        d = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = max(dx * dx + dy * dy, r2_floor)
            w = weight_r2(r2, re)
            s += w
            moving = 1.0 if j < np.uint32(n_solve) else 0.0  # a select, not a branch
            d += moving * ((vel[j, 0] - ui) * dx + (vel[j, 1] - vi) * dy) * w / r2
        out[i] = s
        div[i] = coeff * d


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def number_density_rate(pos, vel, pairs, n_rows, re, out, rate):
    """``number_density`` and its rate of change in one sweep, for the higher-order sources (Khayyer &
    Gotoh 2009): out_i = sum w and Dn/Dt_i = sum (dw/dr)(r_ij . u_ij)/r = -sum (re/r^3) r_ij . u_ij,
    u_ij = u_j - u_i, over every neighbour within re (walls and dummies at rest)."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    r2_floor = (_R_FLOOR * re) ** 2
    re2 = re * re
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        ui = vel[i, 0]
        vi = vel[i, 1]
        s = 0.0
        d = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = max(dx * dx + dy * dy, r2_floor)
            s += weight_r2(r2, re)
            inside = 1.0 if r2 < re2 else 0.0  # a select, not a branch
            d += inside * ((vel[j, 0] - ui) * dx + (vel[j, 1] - vi) * dy) * re / (r2 * floored_sqrt(r2, 0.0))
        out[i] = s
        rate[i] = -d
