"""Particle regularisation after the pressure correction: dynamic stabilisation (after Tsuruta, Khayyer &
Gotoh 2013) and Fickian particle shifting (Lind et al. 2012; Skillen et al. 2013); the equations as
implemented are in ``mps.stages.dynamic_stabilisation`` and ``mps.stages.shifting``."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .weights import _R_FLOOR, floored_sqrt, pair_offset, weight_r2


@njit(cache=True, parallel=True)
def dynamic_stabilisation(pos, vel, pairs, n_fluid, n_solve, r_ds, dt, dv):
    """du_i = -sum_{r_ij < r_ds} s_ij (r_ds - r_ij)/dt r_ij/r_ij (s = 1/2 to a fluid j, 1 to a wall or
    dummy j), all pairs from the same positions; then u += du, r += du dt.  Returns the fluid particles
    corrected."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    r2_ds = r_ds * r_ds
    r_floor = _R_FLOOR * r_ds
    touched = np.zeros(n_fluid, np.int64)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        ax = 0.0
        ay = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = dx * dx + dy * dy
            if r2 < r2_ds:
                r = max(floored_sqrt(r2, 0.0), r_floor)
                share = 0.5 if j < np.uint32(n_fluid) else 1.0
                f = share * (r_ds - r) / (dt * r)
                ax -= f * dx
                ay -= f * dy
                touched[i] = 1
        dv[i, 0] = ax
        dv[i, 1] = ay
    for i in prange(n_fluid):
        vel[i, 0] += dv[i, 0]
        vel[i, 1] += dv[i, 1]
        pos[i, 0] += dv[i, 0] * dt
        pos[i, 1] += dv[i, 1] * dt
    return touched.sum()


@njit(cache=True, parallel=True)
def shift_particles(pos, vel, pairs, n_fluid, n_solve, re, re_wide, n0, surface_n_wide, coeff, limit, shift):
    """Fickian shifting: dr_i = -coeff |u_i| <grad C>_i, <grad C>_i = (2/n0) sum r_ij w / r^2 within re
    (every neighbour, dummies included), coeff = A d0 dt, |dr_i| <= limit.  Where the number density
    over re_wide is below ``surface_n_wide`` (the free-surface region) the part along the wide-radius
    concentration gradient (the surface normal) is removed.  Velocities take the Taylor term
    (dr . grad) u, grad u by the MPS gradient of u_j - u_i over fluid neighbours (walls at rest).
    Returns the fluid particles shifted."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    r2_floor = (_R_FLOOR * re) ** 2
    du = np.zeros((n_fluid, 2))
    moved = np.zeros(n_fluid, np.int64)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        ui = vel[i, 0]
        vi = vel[i, 1]
        gx = 0.0
        gy = 0.0
        wx = 0.0
        wy = 0.0
        n_wide = 0.0
        uxx = 0.0
        uxy = 0.0
        uyx = 0.0
        uyy = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = max(dx * dx + dy * dy, r2_floor)
            w = weight_r2(r2, re)
            ww = weight_r2(r2, re_wide)
            gx += w * dx / r2
            gy += w * dy / r2
            wx += ww * dx / r2
            wy += ww * dy / r2
            n_wide += ww
            if j < np.uint32(n_solve):
                f = w / r2
                a = vel[j, 0] - ui
                b = vel[j, 1] - vi
                uxx += a * dx * f
                uxy += a * dy * f
                uyx += b * dx * f
                uyy += b * dy * f
        speed = np.sqrt(ui * ui + vi * vi)
        sx = -coeff * speed * 2.0 * gx / n0
        sy = -coeff * speed * 2.0 * gy / n0
        if n_wide < surface_n_wide:
            norm = np.sqrt(wx * wx + wy * wy)
            if norm > 0.0:
                nx = wx / norm
                ny = wy / norm
                along = sx * nx + sy * ny
                sx -= along * nx
                sy -= along * ny
        mag = np.sqrt(sx * sx + sy * sy)
        if mag > limit:
            sx *= limit / mag
            sy *= limit / mag
        shift[i, 0] = sx
        shift[i, 1] = sy
        du[i, 0] = 2.0 * (uxx * sx + uxy * sy) / n0
        du[i, 1] = 2.0 * (uyx * sx + uyy * sy) / n0
        if mag > 0.0:
            moved[i] = 1
    for i in prange(n_fluid):
        pos[i, 0] += shift[i, 0]
        pos[i, 1] += shift[i, 1]
        vel[i, 0] += du[i, 0]
        vel[i, 1] += du[i, 1]
    return moved.sum()
