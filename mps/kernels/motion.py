"""Moving the particles: the predictor and the pressure correction (seed eqs. (8)-(10)), the periodic wrap
(seed eqs. (16)-(17)), and checks of the state."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def advance(pos, vel, acc, dt, n):
    """Seed eq. (8)-(9), the explicit stage: u* = u + dt a, r* = r + dt u*, for rows < n."""
    for i in range(n):
        for c in range(2):
            vel[i, c] += dt * acc[i, c]
            pos[i, c] += dt * vel[i, c]


@njit(cache=True)
def apply_pressure_correction(pos, vel, grad, coeff, dt, n):
    """Seed eqs. (10)-(11): u' = coeff grad p (coeff = -dt/rho), u += u', r += dt u', rows < n."""
    for i in range(n):
        for c in range(2):
            du = coeff * grad[i, c]
            vel[i, c] += du
            pos[i, c] += dt * du


@njit(cache=True)
def max_speed2(vel, n):
    """max |u|^2 over rows < n (NaN if any component is NaN: the step size check sees it)."""
    m = 0.0
    for i in range(n):
        s = vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1]
        if s != s:
            return s
        m = max(m, s)
    return m


@njit(cache=True)
def all_finite(a, b, n):
    """Whether rows < n of both (n, 2) arrays are finite."""
    for i in range(n):
        for c in range(2):
            if not (np.isfinite(a[i, c]) and np.isfinite(b[i, c])):
                return False
    return True


@njit(cache=True)
def periodic_wrap(pos, n, x0, length, tx, ty, passes, moved):
    """Seed eqs. (16)-(17): a particle past x0 + L moves by -xi = (-L, +Delta), one before x0 by +xi
    (xi = (tx, ty) = (L, -Delta)); ``passes`` counts net downstream crossings, ``moved`` gets -1 / +1 / 0.
    Returns how many moved."""
    count = 0
    x1 = x0 + length
    for i in range(n):
        x = pos[i, 0]
        if x >= x1:
            pos[i, 0] -= tx
            pos[i, 1] -= ty
            passes[i] += 1
            moved[i] = -1
            count += 1
        elif x < x0:
            pos[i, 0] += tx
            pos[i, 1] += ty
            passes[i] -= 1
            moved[i] = 1
            count += 1
        else:
            moved[i] = 0
    return count
