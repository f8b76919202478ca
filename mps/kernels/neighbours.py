"""Neighbour search: cell lists, the Verlet list with a skin and periodic images, its sub-list of a shorter radius."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True)
def _cell_of(x, y, xmin, ymin, inv_cell, nx, ny):
    cx = int(np.floor((x - xmin) * inv_cell))
    cy = int(np.floor((y - ymin) * inv_cell))
    # Clamping is 1-Lipschitz in cell units, so pairs within one cell width stay in adjacent cells.
    cx = min(max(cx, 0), nx - 1)
    cy = min(max(cy, 0), ny - 1)
    return cx, cy


@njit(cache=True)
def build_cells(entry_pos, xmin, ymin, cell, nx, ny):
    """Counting sort of entries (particles and their periodic images) into square cells."""
    m = entry_pos.shape[0]
    inv_cell = 1.0 / cell
    cell_id = np.empty(m, np.int64)
    counts = np.zeros(nx * ny + 1, np.int64)
    for e in range(m):
        cx, cy = _cell_of(entry_pos[e, 0], entry_pos[e, 1], xmin, ymin, inv_cell, nx, ny)
        c = cy * nx + cx
        cell_id[e] = c
        counts[c + 1] += 1
    cell_start = np.cumsum(counts)
    fill = cell_start[:-1].copy()
    order = np.empty(m, np.int64)
    for e in range(m):
        c = cell_id[e]
        order[fill[c]] = e
        fill[c] += 1
    return cell_start, order


@njit(cache=True, parallel=True)
def verlet_list(pos, n_rows, entry_pos, entry_idx, entry_img, cell_start, order, grid, rc, capacity,
                rc_near, near_capacity):
    """Neighbours within rc of each row particle i < n_rows: CSR (start, nbr, img), from the entries
    in the cells of ``grid`` = (xmin, ymin, cell, nx, ny) (``build_cells``); and in the same pass
    those within ``rc_near`` (< rc; 0: none) as a CSR list of their own in the same order
    (near_start, near_nbr, near_img), for the loops with the short radius.

    The cells are rc / 2 wide (a 5 x 5 stencil holds every pair within rc: 6.25 rc^2 of candidates
    instead of 9 rc^2 with rc-wide cells), and the entries are copied in cell order first, so each
    cell's candidates are read contiguously.  One pass writes each row into ``capacity`` slots of
    its own (``near_capacity`` for the near list), then the rows are packed.  If a row needs more
    slots, ``start[-1]`` (or ``near_start[-1]``) is -1 and the caller retries with more.  A pair
    is written only once it is one (a branch): 1.4x faster at 1e5 particles than writing every
    candidate to the next slot (measured; the distance test alone is half the pass)."""
    xmin = grid[0]
    ymin = grid[1]
    cell = grid[2]
    nx = grid[3]
    ny = grid[4]
    m = order.shape[0]
    sx = np.empty(m)
    sy = np.empty(m)
    sidx = np.empty(m, np.uint32)
    simg = np.empty(m, np.uint8)
    for s in prange(m):
        e = order[s]
        sx[s] = entry_pos[e, 0]
        sy[s] = entry_pos[e, 1]
        sidx[s] = entry_idx[e]
        simg[s] = entry_img[e]
    inv_cell = 1.0 / cell
    rc2 = rc * rc
    near2 = rc_near * rc_near
    near_rows = n_rows if rc_near > 0.0 else 0
    slot_nbr = np.empty(n_rows * capacity, np.uint32)
    slot_img = np.empty(n_rows * capacity, np.uint8)
    near_nbr_slot = np.empty(near_rows * near_capacity, np.uint32)
    near_img_slot = np.empty(near_rows * near_capacity, np.uint8)
    counts = np.zeros(n_rows + 1, np.int64)
    near_counts = np.zeros(near_rows + 1, np.int64)
    overflow = 0
    near_overflow = 0
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        cx, cy = _cell_of(xi, yi, xmin, ymin, inv_cell, nx, ny)
        base = i * capacity
        near_base = i * near_capacity
        c = 0
        cn = 0
        for gy in range(max(cy - 2, 0), min(cy + 3, ny)):
            row = gy * nx
            for s in range(cell_start[row + max(cx - 2, 0)], cell_start[row + min(cx + 3, nx)]):
                dx = sx[s] - xi
                dy = sy[s] - yi
                r2 = dx * dx + dy * dy
                j = sidx[s]
                if r2 < rc2 and (j != i or simg[s] != 0):
                    if c < capacity:
                        slot_nbr[base + c] = j
                        slot_img[base + c] = simg[s]
                    c += 1
                    if r2 < near2:
                        if cn < near_capacity:
                            near_nbr_slot[near_base + cn] = j
                            near_img_slot[near_base + cn] = simg[s]
                        cn += 1
        if c > capacity:
            overflow += 1
        if cn > near_capacity:
            near_overflow += 1
        counts[i + 1] = c
        if near_rows > 0:
            near_counts[i + 1] = cn
    start = np.cumsum(counts)
    near_start = np.cumsum(near_counts)
    if overflow > 0 or near_overflow > 0:
        if overflow > 0:
            start[-1] = -1
        if near_overflow > 0:
            near_start[-1] = -1
        return start, slot_nbr[:0], slot_img[:0], near_start, near_nbr_slot[:0], near_img_slot[:0]
    nbr = _packed(slot_nbr, start, capacity)
    img = _packed(slot_img, start, capacity)
    near_nbr = _packed(near_nbr_slot, near_start, near_capacity)
    near_img = _packed(near_img_slot, near_start, near_capacity)
    return start, nbr, img, near_start, near_nbr, near_img


@njit(cache=True, parallel=True)
def _packed(slots, start, capacity):
    """Rows of ``capacity`` slots each, their first start[i+1] - start[i] packed into one CSR array."""
    out = np.empty(start[-1], slots.dtype)
    for i in prange(start.shape[0] - 1):
        base = i * capacity
        q = start[i]
        for c in range(start[i + 1] - start[i]):
            out[q + c] = slots[base + c]
    return out


@njit(cache=True, parallel=True)
def shift_pair_images(start, nbr, img, n_rows, sigma):
    """Keep a Verlet list valid across a periodic wrap: particle j moved by sigma_j xi
    (sigma in {-1, 0, 1}), so a pair's image multiple m (img 0, 1, 2: 0, +1, -1) becomes
    m + sigma_i - sigma_j and r_j + m xi - r_i is unchanged.  Returns how many pairs would need
    a multiple outside {-1, 0, 1} (then the list must be rebuilt)."""
    bad = 0
    for i in prange(n_rows):
        si = sigma[i]
        for k in range(start[i], start[i + 1]):
            sj = sigma[nbr[k]]
            if si == sj:
                continue
            c = img[k]
            m = 0 if c == 0 else (1 if c == 1 else -1)
            m += si - sj
            if m == 0:
                img[k] = 0
            elif m == 1:
                img[k] = 1
            elif m == -1:
                img[k] = 2
            else:
                bad += 1
    return bad


@njit(cache=True)
def max_displacement(pos, ref, n):
    """Largest |pos - ref| over the first n particles (the moving ones)."""
    m = 0.0
    for i in range(n):
        dx = pos[i, 0] - ref[i, 0]
        dy = pos[i, 1] - ref[i, 1]
        d = dx * dx + dy * dy
        if d > m:
            m = d
    return np.sqrt(m)
