"""A water state one solver hands another as the start of a run (``water.npz``): the water's sample
points and velocity at one time, with the scene it came from, so that the receiving run can check
that it is of the same pool or tank.

Why: a periodic pool's regime can depend on where it starts (hysteresis).  Starting MPS from the
interFoam reference's developed flow asks whether MPS keeps that flow or returns to its own, which
tells a start-up effect from the regime a solver sustains.  ``python -m openfoam_cases water``
writes the file, ``python -m mps run --initial-water`` starts from it.
"""

from __future__ import annotations

import io
import math
import tomllib
from pathlib import Path

import numpy as np

from ._files import RunFileError, atomic_write, read_npz, require_finite
from ._scene import Scene, SceneError, dump_toml, scene_file_tree, scene_from_tree
from ._snapshot import Snapshot

GEOMETRY_KEYS = ("slope", "pool_length", "weir_height", "weir_thickness", "top")
"""The [fishway] keys that make the pool (the water in it may differ)."""


def write_water(path: str | Path, snap: Snapshot, scene: Scene, origin: str, force: bool = False) -> Path:
    """Write ``snap``'s water, its ``scene`` and where it came from (``origin``) to ``path``; an
    existing file is kept unless ``force``."""
    path = Path(path)
    if path.exists() and not force:
        raise RunFileError(f"{path}: exists; choose another --out, or --force to replace it")
    buf = io.BytesIO()
    np.savez(buf, points=np.asarray(snap.pos, float), velocity=np.asarray(snap.vel, float),
             t=np.array(float(snap.t)), spacing=np.array(float(snap.spacing)),
             scene=np.array(dump_toml(scene_file_tree(scene))), origin=np.array(origin))
    atomic_write(path, buf.getvalue())
    return path


def read_water(path: str | Path) -> tuple[Snapshot, Scene, str]:
    """(the water, the scene it came from, where from) of a water file, checked."""
    path = Path(path)
    what = "a water state written by python -m openfoam_cases water"
    z = read_npz(path, what, keys=("points", "velocity", "t", "spacing", "scene", "origin"))
    pts, vel = z["points"], z["velocity"]
    if pts.ndim != 2 or pts.shape[1:] != (2,) or vel.shape != pts.shape or not len(pts):
        raise RunFileError(f"{path}: points and velocity must be (n, 2) arrays of one n > 0 ({what})")
    require_finite(path, {"points": pts, "velocity": vel, "t": z["t"], "spacing": z["spacing"]}, what)
    try:
        scene = scene_from_tree(tomllib.loads(str(z["scene"])), f"{path} (its scene)")
    except tomllib.TOMLDecodeError as e:
        raise RunFileError(f"{path}: its scene is not valid TOML ({e})") from None
    snap = Snapshot(float(z["t"]), pts, vel, "water", spacing=float(z["spacing"]))
    return snap, scene, str(z["origin"])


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


def check_same_geometry(scene: Scene, other: Scene, where: str) -> None:
    why = geometry_mismatch(scene, other)
    if why is not None:
        raise SceneError(f"{where}: water of another geometry ({why})")
