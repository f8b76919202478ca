"""Particles of a scene: fluid, wall and dummy particles on the lattice ((i + 1/2) d0, (j + 1/2) d0).

Solid regions (the tank's floor and side walls, extra blocks) are filled with lattice points; a
point within ``wall_layers`` layers of open space is a *wall* particle (in the PPE, velocity zero),
one deeper but within the number-density radius is a *dummy* (number density only, seed 2.(3)),
and deeper ones are not made.  Depth is the chessboard distance on the lattice, so convex corners
of weirs get wall particles too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from fishway import Scene, SceneError

FLUID, WALL, DUMMY = 0, 1, 2


@dataclass(frozen=True)
class Box:
    """A solid box in m (tank walls are boxes too)."""

    x0: float
    x1: float
    y0: float
    y1: float


@dataclass
class Particles:
    pos: np.ndarray
    """(n, 2) positions, m: fluid first, then wall, then dummy."""
    n_fluid: int
    n_wall: int
    n_dummy: int
    solids: tuple[Box, ...]
    """Solid regions (tank walls and blocks) after snapping to the lattice."""
    interior: Box
    """The tank interior (open at the top; with periodic ends, fluid above the tank height counts
    as escaped through the open top)."""

    @property
    def n(self) -> int:
        return self.pos.shape[0]

    def with_fluid(self, fluid_pos: np.ndarray) -> "Particles":
        """The same walls and dummies around other fluid particles."""
        fluid_pos = np.asarray(fluid_pos, float).reshape(-1, 2)
        if len(fluid_pos) == 0:
            raise SceneError("initial state: zero fluid particles")
        return Particles(np.ascontiguousarray(np.vstack([fluid_pos, self.pos[self.n_fluid:]])), len(fluid_pos),
                         self.n_wall, self.n_dummy, self.solids, self.interior)

    @property
    def n_solve(self) -> int:
        return self.n_fluid + self.n_wall

    @property
    def kind(self) -> np.ndarray:
        return np.repeat(
            np.array([FLUID, WALL, DUMMY], np.int8), [self.n_fluid, self.n_wall, self.n_dummy]
        )


def _snap(value: float, d0: float) -> int:
    """A length in m as a whole number of lattice spacings: geometry edges sit on lattice faces
    (an off-lattice edge moves by at most d0/2; the summary records the snapped geometry)."""
    return int(round(value / d0))


def dummy_layers(scene: Scene) -> int:
    """Layers behind the wall needed so that every wall particle has a full number density."""
    return int(math.floor(scene.numerics.re_number_density + 1e-9))


def build_particles(scene: Scene) -> Particles:
    g = scene.geometry
    d0 = g.d0
    nl_wall = g.wall_layers
    nl = nl_wall + dummy_layers(scene)
    n_len = _snap(g.tank.length, d0)
    n_hgt = _snap(g.tank.height, d0)
    # Lattice index range (cell i covers [i d0, (i+1) d0]); a margin of open space above the walls.
    # With periodic ends the lattice spans exactly the periodic length and wraps around; a drop
    # Delta = s d0 in the translation deepens the floor by s layers, so that the face of a weir at
    # the downstream cut is walled down to the next pool's floor at y = -Delta.
    periodic = not g.tank.side_walls
    shift = 0
    if periodic and scene.effects.periodic is not None:
        shift = int(round(scene.effects.periodic.drop / d0))
        if abs(shift * d0 - scene.effects.periodic.drop) > 1e-6 * d0:
            raise SceneError(
                f"effects.periodic.drop: {scene.effects.periodic.drop} m is not a whole number of d0 = {d0} m"
            )
    i0, i1 = (0, n_len) if periodic else (-nl, n_len + nl)
    j0, j1 = -nl - abs(shift), n_hgt + nl + 1
    nx, ny = i1 - i0, j1 - j0
    solid = np.zeros((nx, ny), bool)
    solid[:, : -j0] = True  # floor
    boxes = [Box(i0 * d0, i1 * d0, j0 * d0, 0.0)]
    if not periodic:
        solid[: -i0, : n_hgt - j0] = True  # left wall, up to the tank height
        solid[n_len - i0 :, : n_hgt - j0] = True  # right wall
        boxes += [Box(i0 * d0, 0.0, j0 * d0, n_hgt * d0), Box(n_len * d0, i1 * d0, j0 * d0, n_hgt * d0)]
    for k, r in enumerate(g.solid):
        a0, a1 = _snap(r.x[0], d0), _snap(r.x[1], d0)
        b0, b1 = _snap(r.y[0], d0), _snap(r.y[1], d0)
        if a1 <= a0 or b1 <= b0:
            raise SceneError(f"geometry.solid[{k}]: thinner than one particle spacing d0 = {d0} m")
        solid[max(a0 - i0, 0) : max(a1 - i0, 0), max(b0 - j0, 0) : max(b1 - j0, 0)] = True
        boxes.append(Box(a0 * d0, a1 * d0, b0 * d0, b1 * d0))
    depth = _solid_depth(solid, nl + 1, periodic, shift)
    fluid = np.zeros_like(solid)
    for k, r in enumerate(g.fluid):
        a0, a1 = _snap(r.x[0], d0), _snap(r.x[1], d0)
        b0, b1 = _snap(r.y[0], d0), _snap(r.y[1], d0)
        if a1 <= a0 or b1 <= b0:
            raise SceneError(f"geometry.fluid[{k}]: thinner than one particle spacing d0 = {d0} m")
        fluid[a0 - i0 : a1 - i0, b0 - j0 : b1 - j0] = True
    fluid &= ~solid
    if not fluid.any():
        raise SceneError("geometry.fluid: the fluid regions hold zero particles (inside solids?)")
    wall = solid & (depth >= 1) & (depth <= nl_wall)
    dummy = solid & (depth > nl_wall) & (depth <= nl)

    def centres(mask: np.ndarray) -> np.ndarray:
        ii, jj = np.nonzero(mask)
        return np.column_stack([(ii + i0 + 0.5) * d0, (jj + j0 + 0.5) * d0])

    pf, pw, pd = centres(fluid), centres(wall), centres(dummy)
    return Particles(
        pos=np.ascontiguousarray(np.vstack([pf, pw, pd])),
        n_fluid=len(pf),
        n_wall=len(pw),
        n_dummy=len(pd),
        solids=tuple(boxes),
        interior=Box(0.0, n_len * d0, 0.0, n_hgt * d0 if periodic else math.inf),
    )


def _solid_depth(solid: np.ndarray, pad: int, periodic: bool, shift: int) -> np.ndarray:
    """Chessboard depth of each solid lattice cell below open space.

    Below the lattice (and beside a walled tank) it is solid, so outer faces get no particles.  A
    periodic lattice continues across the cut through the translation xi = (L, -s d0): upstream of
    x = 0 lies the last columns raised by s rows, downstream of x = L the first columns lowered by s.
    """
    nx, ny = solid.shape
    base = np.pad(solid, ((0, 0), (pad, 0)), constant_values=True)
    if periodic:
        nyp = base.shape[1]
        left = np.ones((pad, nyp), bool)  # column i - nx seen at x < 0: row r holds row r - shift
        right = np.zeros((pad, nyp), bool)  # column i + nx seen at x > L: row r holds row r + shift
        for r in range(nyp):
            if 0 <= r - shift < nyp:
                left[:, r] = base[nx - pad :, r - shift]
            if 0 <= r + shift < nyp:
                right[:, r] = base[:pad, r + shift]
            elif r + shift < 0:
                right[:, r] = True
        padded = np.vstack([left, base, right])
    else:
        padded = np.pad(base, ((pad, pad), (0, 0)), constant_values=True)
    return ndimage.distance_transform_cdt(padded, metric="chessboard")[pad : pad + nx, pad:]


def inside_solid(pos: np.ndarray, solids: tuple[Box, ...], margin: float = 0.0) -> np.ndarray:
    """True where a point lies inside a solid region by more than ``margin`` (m).

    A wall penetration is a fluid particle behind the centres of the first wall layer, i.e. deeper
    than d0/2 into the solid (``margin = d0/2``): at a convex corner (a weir's crest) a particle
    grazing the rounded particle representation may sit a fraction of d0 inside the nominal box.
    """
    out = np.zeros(len(pos), bool)
    x, y = pos[:, 0], pos[:, 1]
    m = margin
    for b in solids:
        out |= (x > b.x0 + m) & (x < b.x1 - m) & (y > b.y0 + m) & (y < b.y1 - m)
    return out
