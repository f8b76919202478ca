"""The Laplacian model (seed eqs. (6)-(7)): the laminar viscous acceleration and the Laplacian of a scalar."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .weights import _PAIR_SUMS, floored_sqrt, pair_offset, weight, weight_r2


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def viscous_acceleration(pos, vel, pairs, n_fluid, n_solve, re, coeff, acc):
    """Seed eq. (6): nu <lap u>_i = (2 d nu / (n0 lambda)) sum (u_j - u_i) w, added to acc.

    ``coeff`` = 2 d nu / (n0 lambda) with n0, lambda of the Laplacian radius.  Neighbours are fluid
    and wall particles (wall velocity zero: approximate no-slip); dummies hold no velocity.
    Branch-free over the pairs (``weight_r2``).
    """
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        ui = vel[i, 0]
        vi = vel[i, 1]
        ax = 0.0
        ay = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            w = weight_r2(dx * dx + dy * dy, re) * (1.0 if j < np.uint32(n_solve) else 0.0)  # dummies: none
            ax += (vel[j, 0] - ui) * w
            ay += (vel[j, 1] - vi) * w
        acc[i, 0] += coeff * ax
        acc[i, 1] += coeff * ay


@njit(cache=True, parallel=True)
def scalar_laplacian(pos, pairs, n_rows, n_solve, phi, re, coeff, out):
    """<lap phi>_i = (2d/(lambda n0)) sum (phi_j - phi_i) w over fluid and wall neighbours."""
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
            if j >= np.uint32(n_solve):
                continue
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            s += (phi[j] - phi[i]) * weight(floored_sqrt(dx * dx + dy * dy, 0.0), re)
        out[i] = coeff * s
