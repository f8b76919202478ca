"""The collision step: pairs closer than a distance that approach exchange momentum along their line
(Koshizuka's practice)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .weights import pair_image, pair_offset

_COLLISION_SLOTS = 8


@njit(cache=True, parallel=True)
def _collision_candidates(pos, pairs, n_fluid, n_solve, scan2, slots):
    """The list entries k of the pairs (each once, as ``collide`` visits them) closer than
    sqrt(scan2), up to ``_COLLISION_SLOTS`` per row in rows of ``_COLLISION_SLOTS`` + 1 slots
    (the last one scratch); returns each row's count (a parallel scan).

    Branch-free: every entry is written to the row's next slot, which only advances for a
    candidate.  A branch on the pair's order (j > i, half the fluid pairs in no predictable order)
    made this scan cost as much as a number-density sweep."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    width = _COLLISION_SLOTS + 1
    counts = np.zeros(n_fluid, np.int64)
    solved = np.uint32(n_solve)
    fluid = np.uint32(n_fluid)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        c = 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            slots[i * width + min(c, _COLLISION_SLOTS)] = k
            # The rare close pair first: the order test after it is then seldom evaluated.
            close = dx * dx + dy * dy < scan2
            c += 1 if close and (j < solved) and ((j >= fluid) or (j > i) or (pair_image(img, k) != 0)) else 0
        counts[i] = c
    return counts


@njit(cache=True)
def _collide_pair(pos, vel, images, i, j, im, n_fluid, d2, d2_wall, restitution, dt):
    """One pair of ``collide``; True if it collided."""
    dx = pos[j, 0] + images[im, 0] - pos[i, 0]
    dy = pos[j, 1] + images[im, 1] - pos[i, 1]
    r2 = dx * dx + dy * dy
    if r2 >= (d2 if j < np.uint32(n_fluid) else d2_wall) or r2 == 0.0:
        return False
    r = np.sqrt(r2)
    nx = dx / r
    ny = dy / r
    vn = (vel[i, 0] - vel[j, 0]) * nx + (vel[i, 1] - vel[j, 1]) * ny
    if vn <= 0.0:
        return False
    if j < np.uint32(n_fluid):
        jmp = 0.5 * (1.0 + restitution) * vn
        vel[i, 0] -= jmp * nx
        vel[i, 1] -= jmp * ny
        vel[j, 0] += jmp * nx
        vel[j, 1] += jmp * ny
        pos[i, 0] -= dt * jmp * nx
        pos[i, 1] -= dt * jmp * ny
        pos[j, 0] += dt * jmp * nx
        pos[j, 1] += dt * jmp * ny
    else:
        jmp = (1.0 + restitution) * vn
        vel[i, 0] -= jmp * nx
        vel[i, 1] -= jmp * ny
        pos[i, 0] -= dt * jmp * nx
        pos[i, 1] -= dt * jmp * ny
    return True


@njit(cache=True)
def collide(pos, vel, pairs, n_fluid, n_solve, distance, wall_distance, restitution, dt):
    """Collision step: a fluid pair closer than ``distance`` (a fluid-wall pair closer than
    ``wall_distance``) that approaches
    loses its approach speed along the pair line, with restitution e (equal masses: each particle
    takes half the impulse; a wall is immovable).  Positions move with the velocity change.
    Sequential over pairs, each pair once (j > i for fluid pairs), so momentum is conserved exactly
    in fluid-fluid collisions.  Returns the number of collisions.

    A parallel scan first picks the pairs closer than 1.5 ``distance``; the sequential pass then
    visits only those, in the same order as a pass over every pair.  A pair outside could only
    join by earlier collisions of the same pass moving its particles 0.5 ``distance`` towards
    each other (each moves by dt |du|, a few percent of d0 at the Courant dt in these flows);
    it would then collide at the next step.  A row with more candidates than slots falls back
    to the pass over every pair."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    d2 = distance * distance
    d2_wall = wall_distance * wall_distance
    slots = np.empty(n_fluid * (_COLLISION_SLOTS + 1), np.int64)
    counts = _collision_candidates(pos, pairs, n_fluid, n_solve, 2.25 * max(d2, d2_wall), slots)
    count = 0
    if n_fluid > 0 and counts.max() > _COLLISION_SLOTS:
        for i in range(n_fluid):
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if j >= np.uint32(n_solve) or (j < np.uint32(n_fluid) and j <= i and pair_image(img, k) == 0):
                    continue
                if _collide_pair(pos, vel, images, i, j, pair_image(img, k), n_fluid, d2, d2_wall, restitution, dt):
                    count += 1
        return count
    for i in range(n_fluid):
        for c in range(counts[i]):
            k = slots[i * (_COLLISION_SLOTS + 1) + c]
            if _collide_pair(pos, vel, images, i, nbr[k], pair_image(img, k), n_fluid, d2, d2_wall, restitution, dt):
                count += 1
    return count
