"""One snapshot type for both solvers: the water of a run at one output time.

Coordinates are the scene's (for a fishway: x along the pool from the upstream weir's face, y above
the pool floor, the flow in +x); both solvers are generated from the same scene, so loading is a
change of container, not of frame.  MPS snapshots hold fluid particles (with their number density,
which tells spray from water), interFoam snapshots the centres of cells with alpha >= 0.5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Snapshot:
    t: float
    """Time (s)."""
    pos: np.ndarray
    """(n, 2) positions of the water samples (m): particle centres or cell centres."""
    vel: np.ndarray
    """(n, 2) velocity (m/s)."""
    solver: str = "mps"
    """'mps' or 'interFoam'."""
    n: np.ndarray | None = None
    """(n,) number density of each particle (MPS); None for cells, all water."""
    spacing: float = 0.0
    """Sample spacing (m): d0 or dx."""

    def water(self, n0: float) -> "Snapshot":
        """The samples that are water: particles with n >= 0.5 n0 (detached spray is not)."""
        if self.n is None:
            return self
        keep = self.n >= 0.5 * n0
        return Snapshot(self.t, self.pos[keep], self.vel[keep], self.solver, self.n[keep], self.spacing)
