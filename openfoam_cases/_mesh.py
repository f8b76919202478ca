"""The periodic pool as an orthogonal blockMesh, and the split of gravity across the periodic cut.

Coordinates are the MPS scene's: the pool floor is y = 0 on 0 <= x <= Lp - t_w, the downstream weir
is [Lp - t_w, Lp] x [0, P], the flow runs in +x and the translation from the upstream cut (x = 0)
to the downstream one (x = Lp) is T = (Lp, -Delta) (seed eqs. (16)-(17)).  The upstream weir is the
image of the downstream one, so the wall x = 0 runs from the floor up to its crest, P + Delta.

Blocks (all cells dx square; every length must be a whole number of dx, since interFoam was
measured to blow up on non-orthogonal cells, ../shared/notes/openfoam-v1912.md).  blockMesh matches
a cyclic pair block face by block face, so above the crest both columns are cut into bands of
height Delta and the top is T = P + k Delta (the scene's top rounded up to that)::

      y = T        +--------------+
                   |  band k      |  atmosphere: top of band k, its right face, top of the weir column
      y = T - D    +--------------+-----+
                   |  ...         | ... |
      y = P + D    +--------------+-----+  <- upstream cyclic: left faces of bands 2..k
                   |  band 1      |  1  |  <- downstream cyclic: right faces of weir bands 1..k-1
      y = P        +--------------+-----+
                   |  below crest | weir|
      y = 0        +--------------+     +
                  x = 0     x = Lp - t_w   x = Lp

Both cyclic halves have k - 1 block faces of Delta/dx cells, listed bottom to top, so they match
face for face under the translation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PATCHES = ("walls", "atmosphere", "upstream", "downstream", "frontAndBack")
"""Patch names; the template fields in openfoam_cases/template/0 use exactly these."""


class CaseError(ValueError):
    """A scene or option that cannot be made into an interFoam case (the message names the key)."""


def _cells(value: float, dx: float, key: str) -> int:
    n = round(value / dx)
    if n < 1 or abs(n * dx - value) > 1e-9 * max(1.0, abs(value)):
        raise CaseError(f"{key}: {value:g} m is not a whole number of cells of dx = {dx:g} m (choose dx to divide it)")
    return int(n)


@dataclass(frozen=True)
class PoolMesh:
    """The block structure of one periodic pool at cell size ``dx`` (m)."""

    pool_length: float
    weir_thickness: float
    weir_height: float
    drop: float
    top: float
    """Height of the atmosphere over the pool: P + k Delta, the scene's top rounded up (m)."""
    dx: float

    @classmethod
    def of(cls, fw, dx: float) -> "PoolMesh":
        """Check that every length of the ``[fishway]`` table is a whole number of ``dx``."""
        if not (isinstance(dx, (int, float)) and math.isfinite(dx) and dx > 0):
            raise CaseError(f"--dx: the cell size must be a positive number of metres, got {dx!r}")
        _cells(fw.pool_length - fw.weir_thickness, dx, "fishway.pool_length - fishway.weir_thickness")
        _cells(fw.weir_thickness, dx, "fishway.weir_thickness")
        _cells(fw.weir_height, dx, "fishway.weir_height")
        _cells(fw.drop, dx, "fishway.slope (the drop slope * pool_length)")
        _cells(fw.top, dx, "fishway.top")
        bands = max(2, math.ceil((fw.top - fw.weir_height) / fw.drop - 1e-9))
        return cls(fw.pool_length, fw.weir_thickness, fw.weir_height, fw.drop, fw.weir_height + bands * fw.drop,
                   float(dx))

    @property
    def x_levels(self) -> tuple[float, float, float]:
        return (0.0, self.pool_length - self.weir_thickness, self.pool_length)

    @property
    def bands(self) -> int:
        return round((self.top - self.weir_height) / self.drop)

    @property
    def y_levels(self) -> tuple[float, ...]:
        """0, P, P + D, ..., P + k D = T."""
        P, D = self.weir_height, self.drop
        return (0.0,) + tuple(P + j * D for j in range(self.bands + 1))

    def n(self, length: float) -> int:
        return _cells(length, self.dx, "dx")

    @property
    def separation(self) -> tuple[float, float]:
        """The translation T = (Lp, -Delta) from the upstream cut to the downstream one (m)."""
        return (self.pool_length, -self.drop)

    @property
    def n_cells(self) -> int:
        X, Y = self.x_levels, self.y_levels
        pool = self.n(X[1]) * self.n(Y[-1])
        weir = self.n(X[2] - X[1]) * self.n(Y[-2] - Y[1])
        return pool + weir

    def block_mesh_dict(self) -> dict:
        """The blockMeshDict entries (for foamlib): vertices, blocks and patches."""
        X, Y = self.x_levels, self.y_levels
        dz = self.dx  # one cell in z, cubic cells; q per unit width divides by dz
        index: dict[tuple[int, int, int], int] = {}
        vertices: list[list[float]] = []

        def v(i: int, j: int, k: int) -> int:
            if (i, j, k) not in index:
                index[(i, j, k)] = len(vertices)
                vertices.append([X[i], Y[j], k * dz])
            return index[(i, j, k)]

        def hexa(i: int, j: int) -> list[int]:
            return [v(i, j, 0), v(i + 1, j, 0), v(i + 1, j + 1, 0), v(i, j + 1, 0),
                    v(i, j, 1), v(i + 1, j, 1), v(i + 1, j + 1, 1), v(i, j + 1, 1)]

        def left(i: int, j: int) -> list[int]:  # the x = X[i] face of block (i, j)
            return [v(i, j, 0), v(i, j, 1), v(i, j + 1, 1), v(i, j + 1, 0)]

        def bottom(i: int, j: int) -> list[int]:  # the y = Y[j] face of block (i, j)
            return [v(i, j, 0), v(i + 1, j, 0), v(i + 1, j, 1), v(i, j, 1)]

        k = self.bands
        blocks = [(0, j) for j in range(k + 1)] + [(1, j) for j in range(1, k)]
        entries: list = []
        for i, j in blocks:
            nx, ny = self.n(X[i + 1] - X[i]), self.n(Y[j + 1] - Y[j])
            entries += ["hex", hexa(i, j), [nx, ny, 1], "simpleGrading", [1, 1, 1]]
        front_back = []
        for i, j in blocks:
            h = hexa(i, j)
            front_back += [[h[0], h[3], h[2], h[1]], [h[4], h[5], h[6], h[7]]]
        sx, sy = self.separation
        boundary = [
            ("walls", {"type": "wall", "faces": [
                bottom(0, 0),              # pool floor
                left(0, 0), left(0, 1),    # downstream face of the upstream weir, floor to its crest
                left(1, 0),                # upstream face of the downstream weir
                bottom(1, 1),              # its crest
            ]}),
            ("atmosphere", {"type": "patch", "faces": [bottom(0, k + 1), left(1, k), bottom(1, k)]}),
            ("upstream", {"type": "cyclic", "neighbourPatch": "downstream", "transform": "translational",
                          "separationVector": [sx, sy, 0.0], "faces": [left(0, j) for j in range(2, k + 1)]}),
            ("downstream", {"type": "cyclic", "neighbourPatch": "upstream", "transform": "translational",
                            "separationVector": [-sx, -sy, 0.0], "faces": [left(2, j) for j in range(1, k)]}),
            ("frontAndBack", {"type": "empty", "faces": front_back}),
        ]
        return {"scale": 1, "vertices": vertices, "blocks": entries, "edges": [], "boundary": boundary,
                "mergePatchPairs": []}


def split_gravity(g: tuple[float, float], separation: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """(g_perp, g_par): gravity split into its parts normal and parallel to the translation T.

    interFoam solves for p_rgh = p - rho g.x; across the cut p is periodic, so p_rgh is periodic
    exactly when g.T = 0.  The solver therefore gets g_perp (g_perp.T = 0) and g_par = (g.t)t,
    t = T/|T|, enters as a rho-weighted body force (../shared/notes/openfoam-v1912.md).
    """
    gv = np.asarray(g, float)
    t = np.asarray(separation, float)
    t = t / np.linalg.norm(t)
    g_par = (gv @ t) * t
    return gv - g_par, g_par


def initial_alpha(centres: np.ndarray, fill_depth: float, dx: float) -> np.ndarray:
    """Water fraction of each cell for still water up to y = fill_depth: the part of the cell
    [yc - dx/2, yc + dx/2] below the level, so the water area equals the MPS scene's exactly."""
    yb = centres[:, 1] - 0.5 * dx
    return np.clip((fill_depth - yb) / dx, 0.0, 1.0)
