"""An initial state taken from another solver's water field instead of the scene's water at rest.

Why: a periodic pool's regime can depend on where it starts (hysteresis).  Starting MPS from the
interFoam reference's developed flow asks whether MPS keeps that flow or returns to its own, which
tells a start-up effect from the regime a solver sustains.

The water samples (cell centres of alpha >= 0.5 with their velocity, or any points) are mapped onto
the scene's particle lattice: a lattice site in the tank and outside every solid becomes a fluid
particle where the nearest sample lies within 0.6 of the coarser of the two spacings (so a field
on the same grid maps one to one), and takes that sample's velocity.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from ._geometry import Particles, inside_solid
from ._scene import Scene, SceneError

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


GEOMETRY_KEYS = ("slope", "pool_length", "weir_height", "weir_thickness", "top")
"""The [fishway] keys that make the pool an initial state must come from (its water may differ)."""


def geometry_mismatch(scene: Scene, other: Scene) -> str | None:
    """Why ``other``'s water cannot start ``scene`` (another pool or tank), or None."""
    if (scene.fishway is None) != (other.fishway is None):
        return "one is a fishway pool, the other a tank"
    if scene.fishway is not None:
        for key in GEOMETRY_KEYS:
            a, b = getattr(scene.fishway, key), getattr(other.fishway, key)
            if not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12):
                return f"fishway.{key} = {b:g} there, {a:g} here"
        return None
    ga, gb = scene.geometry, other.geometry
    if (ga.tank, ga.solid) != (gb.tank, gb.solid):
        return "geometry.tank or geometry.solid differ"
    return None


def vof_water(case: str | Path, time: float, scene: Scene | None = None) -> tuple[float, np.ndarray, np.ndarray, float]:
    """(t, points, velocity, dx) of an interFoam case's water cells at its first written time >= time;
    with ``scene``, the case must be of the same pool (``geometry_mismatch``)."""
    from openfoam_cases import read_case_info
    from openfoam_cases._results import water_snapshots

    from ._scene import load_scene

    case = Path(case)
    if not (case / "case.json").exists():
        raise FileNotFoundError(f"{case}: not an interFoam case of this project (no case.json)")
    if scene is not None:
        why = geometry_mismatch(scene, load_scene(case / "scene.toml"))
        if why is not None:
            raise SceneError(f"--initial-vof {case}: a case of another geometry ({why})")
    dx = float(read_case_info(case)["dx"])
    for t, snap in water_snapshots(case, time):
        return t, snap.pos, snap.vel, dx
    raise FileNotFoundError(f"{case}: no time folder at or after t = {time:g} s")
