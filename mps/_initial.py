"""An initial state taken from another solver's water (``fishway.read_water``) instead of the
scene's water at rest.

The water samples (cell centres of alpha >= 0.5 with their velocity, or any points) are mapped onto
the scene's particle lattice: a lattice site in the tank and outside every solid becomes a fluid
particle where the nearest sample lies within 0.6 of the coarser of the two spacings (so a field
on the same grid maps one to one), and takes that sample's velocity.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from fishway import Scene, SceneError

from ._geometry import Particles, inside_solid

REACH = 0.6
"""A site is wet where a water sample lies within REACH x max(sample spacing, d0)."""


def sample_water(scene: Scene, particles: Particles, points: np.ndarray, velocity: np.ndarray,
                 spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Fluid positions and velocities on the scene's lattice ((i + 1/2) d0, (j + 1/2) d0) from
    water samples ``points`` (n, 2) with ``velocity`` (n, 2) at sample spacing ``spacing`` (m)."""
    d0 = scene.geometry.d0
    points = np.asarray(points, float)
    velocity = np.asarray(velocity, float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) == 0 or velocity.shape != points.shape:
        raise SceneError("initial state: needs (n, 2) water points and velocities, n > 0")
    if not np.isfinite(velocity).all():
        raise SceneError("initial state: the water velocity holds non-finite values")
    box = particles.interior
    y_top = box.y1 if math.isfinite(box.y1) else points[:, 1].max() + d0
    y_bottom = min(b.y0 for b in particles.solids)
    i = np.arange(int(math.floor(box.x0 / d0)), int(math.ceil(box.x1 / d0)))
    j = np.arange(int(math.floor(y_bottom / d0)), int(math.ceil(y_top / d0)))
    sites = np.column_stack([g.ravel() for g in np.meshgrid((i + 0.5) * d0, (j + 0.5) * d0, indexing="ij")])
    inside = (sites[:, 0] > box.x0) & (sites[:, 0] < box.x1) & ~inside_solid(sites, particles.solids)
    sites = sites[inside]
    dist, nearest = cKDTree(points).query(sites)
    wet = dist < REACH * max(spacing, d0)
    if not wet.any():
        raise SceneError("initial state: no water sample lies on the scene's lattice (another geometry?)")
    return sites[wet], velocity[nearest[wet]]
