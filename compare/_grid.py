"""Particles and cells on one common grid.

Interpolation: at every grid node the samples (particles or cell centres) within a radius r are
fitted by weighted linear least squares, u(x) ~ a + b (x - x_n) + c (y - y_n), weights
w = 1 - d/r, and the node gets a; a node with fewer than ``MIN_SAMPLES`` samples, or whose samples
do not surround it well enough to fix a plane, is dry in that snapshot.  The fit reproduces a
linear field exactly, whatever the sample layout (tested), so the particle lattice and the cell
grid are treated alike.  The grid spacing is 2 d0 of the scene (0.02 m for the shipped scenes) and
r = 1.5 spacing, about 20 particles or cells at d0 = dx = 0.01 m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

MIN_SAMPLES = 4


@dataclass(frozen=True)
class Grid:
    """Nodes x0 + (i + 1/2) h, y0 + (j + 1/2) h over the box [x0, x1] x [y0, y1]."""

    x0: float
    x1: float
    y0: float
    y1: float
    h: float

    @property
    def shape(self) -> tuple[int, int]:
        return (int(round((self.x1 - self.x0) / self.h)), int(round((self.y1 - self.y0) / self.h)))

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        nx, ny = self.shape
        return self.x0 + (np.arange(nx) + 0.5) * self.h, self.y0 + (np.arange(ny) + 0.5) * self.h

    @property
    def nodes(self) -> np.ndarray:
        xc, yc = self.axes
        X, Y = np.meshgrid(xc, yc, indexing="ij")
        return np.column_stack([X.ravel(), Y.ravel()])

    @classmethod
    def of_fishway(cls, fw, d0: float) -> "Grid":
        """The pool from the upstream cut to the crest section, from the floor to the top."""
        h = 2.0 * d0
        top = h * np.ceil(fw.top / h)
        return cls(0.0, fw.pool_length, 0.0, float(top), h)


def interpolate(points: np.ndarray, values: np.ndarray, nodes: np.ndarray, radius: float) -> np.ndarray:
    """Linear least-squares values at ``nodes`` ((m, 2)) of samples ``values`` ((n,) or (n, k)) at
    ``points`` ((n, 2)); NaN where a node has too few samples around it."""
    values = np.asarray(values, float)
    one = values.ndim == 1
    vals = values[:, None] if one else values
    out = np.full((len(nodes), vals.shape[1]), np.nan)
    if len(points) < MIN_SAMPLES:
        return out[:, 0] if one else out
    tree = cKDTree(points)
    for k, idx in enumerate(tree.query_ball_point(nodes, radius)):
        if len(idx) < MIN_SAMPLES:
            continue
        d = points[idx] - nodes[k]
        w = np.clip(1.0 - np.hypot(d[:, 0], d[:, 1]) / radius, 0.0, None)
        A = np.column_stack([np.ones(len(idx)), d]) * w[:, None]
        M = A.T @ A
        # A plane needs samples on more than a line around the node (its moment matrix well posed).
        if np.linalg.cond(M) > 1e8:
            continue
        out[k] = np.linalg.solve(M, A.T @ (vals[idx] * w[:, None]))[0]
    return out[:, 0] if one else out


@dataclass
class TimeMeanOnGrid:
    """Time-mean velocity, RMS fluctuation and wet fraction of snapshots on a grid."""

    grid: Grid
    radius: float

    def __post_init__(self):
        m = len(self.grid.nodes)
        self.su = np.zeros((m, 2))
        self.suu = np.zeros((m, 2))
        self.count = np.zeros(m)
        self.frames = 0
        self.times: list[float] = []

    def add(self, snap) -> np.ndarray:
        """Add one snapshot; returns its (m, 2) gridded velocity (NaN where dry)."""
        u = interpolate(snap.pos, snap.vel, self.grid.nodes, self.radius)
        wet = np.isfinite(u[:, 0])
        self.su[wet] += u[wet]
        self.suu[wet] += u[wet] ** 2
        self.count += wet
        self.frames += 1
        self.times.append(snap.t)
        return u

    @property
    def wet_fraction(self) -> np.ndarray:
        return self.count / max(self.frames, 1)

    def mean(self, min_wet: float = 0.5) -> np.ndarray:
        """(m, 2) time-mean velocity over the snapshots in which a node was wet; NaN at nodes wet in
        fewer than ``min_wet`` of them."""
        with np.errstate(invalid="ignore", divide="ignore"):
            u = self.su / self.count[:, None]
        u[self.wet_fraction < min_wet] = np.nan
        return u

    def fluctuation(self, min_wet: float = 0.5) -> np.ndarray:
        """(m,) RMS of the velocity fluctuation |u'| = sqrt(<u'^2> + <v'^2>)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            var = self.suu / self.count[:, None] - (self.su / self.count[:, None]) ** 2
        rms = np.sqrt(np.clip(var.sum(axis=1), 0.0, None))
        rms[self.wet_fraction < min_wet] = np.nan
        return rms
