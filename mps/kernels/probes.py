"""Readings at fixed points: the pressure that a wall transducer sees."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .weights import pair_offset, weight_r2


@njit(cache=True, parallel=True)
def face_pressure(pos, p, n_solve, points, point_weight, sensor_of, n_sensors, re, out):
    """out[s] = sum_q a_q p(x_q) / sum_q a_q over the points q of sensor s (a_q = point_weight, the
    face's chord there), p(x_q) = sum_j w_j p_j / sum_j w_j over fluid and wall particles within re of
    x_q (Shepard; 0 where none is).  One pass over all particles a point: a handful of points."""
    n_points = points.shape[0]
    reading = np.zeros(n_points)
    for q in prange(n_points):
        xq = points[q, 0]
        yq = points[q, 1]
        sw = 0.0
        swp = 0.0
        for j in range(n_solve):
            dx = pos[j, 0] - xq
            dy = pos[j, 1] - yq
            w = weight_r2(dx * dx + dy * dy, re)
            sw += w
            swp += w * p[j]
        reading[q] = swp / sw if sw > 0.0 else 0.0
    num = np.zeros(n_sensors)
    den = np.zeros(n_sensors)
    for q in range(n_points):
        num[sensor_of[q]] += point_weight[q] * reading[q]
        den[sensor_of[q]] += point_weight[q]
    for s in range(n_sensors):
        out[s] = num[s] / den[s]


@njit(cache=True, parallel=True)
def pressure_deviation(pos, p, pairs, n_fluid, n_solve, status, unknown, re, out):
    """out_i = p_i - sum_j w p_j / sum_j w (fluid and wall neighbours j within re, j != i) for fluid
    particles in the PPE (status ``unknown``), 0 elsewhere: a particle's departure from its
    neighbourhood's pressure, the particle-scale noise that ``pressure_noise`` measures."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    for i in prange(n_fluid):
        if status[i] != unknown:
            out[i] = 0.0
            continue
        xi = pos[i, 0]
        yi = pos[i, 1]
        sw = 0.0
        swp = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if j < np.uint32(n_solve):
                dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
                w = weight_r2(dx * dx + dy * dy, re)
                sw += w
                swp += w * p[j]
        out[i] = p[i] - swp / sw if sw > 0.0 else 0.0
