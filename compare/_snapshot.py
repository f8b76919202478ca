"""One snapshot type for both solvers, in pool-relative coordinates.

x runs along the pool from the upstream weir's downstream face (the periodic cut's upstream end),
y is the height above the pool floor; the flow runs in +x.  Both solvers already use these
coordinates (the MPS scene and the interFoam case are generated from the same ``[fishway]``
table), so loading is a change of container, not of frame.

A snapshot holds the water only: MPS fluid particles (detached spray, n < 0.5 n0, is dropped so that
it does not count as water in the field), interFoam cells with alpha >= 0.5 (cell centres).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np


@dataclass(frozen=True)
class Snapshot:
    t: float
    """Time (s)."""
    points: np.ndarray
    """(n, 2) positions of the water samples (m): particle centres or cell centres."""
    velocity: np.ndarray
    """(n, 2) velocity (m/s)."""
    solver: str
    """'mps' or 'interFoam'."""
    pressure: np.ndarray | None = None
    """(n,) pressure (Pa) where the solver wrote it."""
    meta: dict = field(default_factory=dict)
    """Sample spacing ('spacing', m) and whatever else the loader knows."""


def mps_snapshots(run_dir: str | Path, t_min: float = -math.inf) -> Iterator[Snapshot]:
    """The water particles of an MPS run at its frame times >= t_min."""
    from mps._fishway import read_frames
    from mps._scene import load_scene
    from mps._simulation import Constants

    run_dir = Path(run_dir)
    scene = load_scene(run_dir / "scene.toml")
    n0 = Constants.of(scene).n0_nd
    for s in read_frames(run_dir, t_min):
        keep = s.n >= 0.5 * n0
        yield Snapshot(t=s.t, points=s.pos[keep], velocity=s.vel[keep], solver="mps",
                       meta={"spacing": scene.geometry.d0})


def vof_snapshots(case_dir: str | Path, t_min: float = -math.inf) -> Iterator[Snapshot]:
    """The water cells (alpha >= 0.5) of an interFoam case at its written times >= t_min."""
    from openfoam_cases import read_case_info
    from openfoam_cases._results import water_snapshots

    dx = read_case_info(Path(case_dir))["dx"]
    for t, s in water_snapshots(Path(case_dir), t_min):
        yield Snapshot(t=t, points=s.pos, velocity=s.vel, solver="interFoam", meta={"spacing": dx})
